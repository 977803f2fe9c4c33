#pragma once
// Small helpers shared by the subcommands: argument checks that name the flag.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "brachio/model/parameters.h"

namespace brachio::cli {

/// Loads a model for a flag; an unknown preset is reported against the flag
/// ("error: --model: nosuch: unknown preset ..."), a bad file against the file.
model::RobotModel LoadModelFor(const std::string& flag, const std::string& name_or_path);

/// Adds a flag that takes a quantity of `unit`: a bare number in that unit or a number with a
/// unit of its dimension ("0.6", "0.6m", "60 cm"); anything else, a unit of another dimension
/// included, is refused naming the flag (common/quantity.h). The help shows the unit, and a
/// plain double's value as the default.
CLI::Option* AddQuantityOption(CLI::App* cmd, const std::string& name, double& target, Unit unit,
                               const std::string& description);
CLI::Option* AddQuantityOption(CLI::App* cmd, const std::string& name, std::optional<double>& target, Unit unit,
                               const std::string& description);

/// The help's name for a flag's value: "LENGTH [m]".
std::string QuantityTypeName(Unit unit);

/// Splits `text` at `separator` into quantities, element i in units[min(i, size - 1)] (a bare
/// number in that unit, or with a unit of its dimension); a unit of another dimension throws
/// InputError(flag) saying so, anything else InputError(flag, "'<text>': expected <expected>").
std::vector<double> ParseQuantityList(const std::string& text, char separator, const std::string& flag,
                                      const std::vector<Unit>& units, const std::string& expected);

/// The units of a state theta1,theta2,theta1_dot,theta2_dot for ParseQuantityList.
inline const std::vector<Unit> kStateUnits = {Unit::kRadian, Unit::kRadian, Unit::kRadianPerSecond};

/// Splits `text` at `separator` into finite numbers; anything else throws
/// InputError(flag, "'<text>': expected <expected>").
std::vector<double> ParseNumberList(const std::string& text, char separator, const std::string& flag,
                                    const std::string& expected);

/// A:B:N → N evenly spaced values from A to B (A < B in `unit`, integer 2 <= N <= max_count).
std::vector<double> ParseGrid(const std::string& text, const std::string& flag, int max_count,
                              Unit unit = Unit::kDimensionless);

/// CLI11's parse error as the project's one-line message without "error: " (the option before
/// its value, "did you mean" for an unknown option, what a required option expects).
std::string DescribeParseError(const CLI::App& app, const CLI::ParseError& e);

/// Throws InputError(flag) unless the directory an output path goes into exists (checked
/// before any work, so that a run never ends in an unwritable output).
void RequireOutputDirectory(const std::string& path, const std::string& flag);

/// `text` with control bytes and DEL written as \xNN, so that a message quoting a binary file or
/// argument stays one readable line.
std::string Printable(const std::string& text);

/// A progress bar on stderr when it is a terminal (nothing in logs and CI): "[####....] 12/40 label".
/// `every` skips redraws between multiples of it (the last is always drawn).
void DrawProgress(long done, long total, const std::string& label = "", long every = 1);

/// Which flag set which field of a structure the library checks, so that an error it raises
/// about a field (InputError(origin, field)) names the flag the user typed instead. Errors about
/// fields no flag set (they came from a file, or a default) pass through unchanged.
class FieldFlags {
 public:
  explicit FieldFlags(std::string origin) : origin_(std::move(origin)) {}
  /// `field` ("ladder.spacing") was set by `flag` ("--spacing"); its sub-fields too.
  void Map(const std::string& field, const std::string& flag) { map_.emplace_back(field, flag); }
  /// The error as the user should see it.
  InputError Rename(const InputError& e) const;
  /// Runs f, renaming any InputError it throws.
  template <class F>
  auto Translate(F&& f) -> decltype(f()) {
    try {
      return f();
    } catch (const InputError& e) {
      throw Rename(e);
    }
  }

 private:
  std::string origin_;
  std::vector<std::pair<std::string, std::string>> map_;
};

}  // namespace brachio::cli
