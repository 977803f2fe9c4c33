#pragma once
// Small helpers shared by the subcommands: argument checks that name the flag.

#include <string>
#include <vector>

#include "brachio/model/parameters.h"

namespace brachio::cli {

/// Loads a model for a flag; an unknown preset is reported against the flag
/// ("error: --model: nosuch: unknown preset ..."), a bad file against the file.
model::RobotModel LoadModelFor(const std::string& flag, const std::string& name_or_path);

/// Splits `text` at `separator` into finite numbers; anything else throws
/// InputError(flag, "'<text>': expected <expected>").
std::vector<double> ParseNumberList(const std::string& text, char separator, const std::string& flag,
                                    const std::string& expected);

/// A:B:N → N evenly spaced values from A to B (A < B, integer 2 <= N <= max_count).
std::vector<double> ParseGrid(const std::string& text, const std::string& flag, int max_count);

/// Throws InputError(flag) unless the directory an output path goes into exists (checked
/// before any work, so that a run never ends in an unwritable output).
void RequireOutputDirectory(const std::string& path, const std::string& flag);

}  // namespace brachio::cli
