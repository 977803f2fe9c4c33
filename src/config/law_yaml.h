#pragma once
// Internal to the library: reading a law config from YAML.

#include <yaml-cpp/yaml.h>

#include <string>

#include "brachio/config/law_config.h"

namespace brachio::config {

/// Reads the law of kind `kind` from the map `section` (its fields, each with its unit).
/// Throws InputError naming `where` + the field; an unknown kind names `where`.
LawConfig ReadLaw(const std::string& kind, const YAML::Node& section, const std::string& source,
                  const std::string& where);

}  // namespace brachio::config
