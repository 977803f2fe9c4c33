#pragma once
// Small helpers shared by the subcommands: argument checks that name the flag.

#include <string>

#include "brachio/model/parameters.h"

namespace brachio::cli {

/// Loads a model for a flag; an unknown preset is reported against the flag
/// ("error: --model: nosuch: unknown preset ..."), a bad file against the file.
model::RobotModel LoadModelFor(const std::string& flag, const std::string& name_or_path);

/// Throws InputError(flag) unless the directory an output path goes into exists (checked
/// before any work, so that a run never ends in an unwritable output).
void RequireOutputDirectory(const std::string& path, const std::string& flag);

}  // namespace brachio::cli
