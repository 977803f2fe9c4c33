#pragma once
// Internal to the library: the `parameters` and `limits` maps of a YAML node (a model file, or
// the model section of a controller config). `where` prefixes field names in errors ("model.").

#include <yaml-cpp/yaml.h>

#include <string>

#include "brachio/model/parameters.h"

namespace brachio::model {

Parameters ParametersFromYaml(const YAML::Node& node, const std::string& source, const std::string& where);
Limits LimitsFromYaml(const YAML::Node& node, const std::string& source, const std::string& where);

}  // namespace brachio::model
