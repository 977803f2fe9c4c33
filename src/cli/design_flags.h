#pragma once
// The flags of `brachio design` (FILE, ladder, swingup) and `brachio map swingup`, and how they
// override a design problem's fields.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "brachio/design/problem.h"
#include "cli_util.h"

namespace brachio::cli {

/// Every flag of the design commands; empty when not given.
struct DesignFlags {
  std::string problem;  // the FILE of `brachio design FILE`
  std::optional<std::string> spacing, model, controller_model, condition, side, objective, ke_range, ratio_range;
  std::optional<double> tolerance, rtol, omega, ke, energy_ratio, kick_speed, kick_voltage, kick_duration, horizon,
      limit_margin;
  std::optional<unsigned> seed;
  bool search = false;
  std::string robust;                  // design ladder --robust U.yaml
  int robust_samples = 200;
  int threads = 2;
  bool all_roots = false;
  bool json = false;
  std::string output, table, plot;
  std::string command_line;
};

/// A:B bounds with 0 < A < B, each in `unit` (a bare number or with a unit of its dimension);
/// throws InputError(flag) otherwise.
std::vector<double> ParseBounds(const std::string& text, const std::string& flag, Unit unit);

/// The flags applied to a problem: each flag overrides the field of the same meaning, and
/// `flags` records which flag set which field (errors about that field then name the flag).
design::DesignProblem ApplyFlags(design::DesignProblem problem, const DesignFlags& flags_given, FieldFlags& flags);

/// Registers the flags every design command has, the ladder's and the swing-up's.
void AddCommonFlags(CLI::App* cmd, DesignFlags& f);
void AddLadderFlags(CLI::App* cmd, DesignFlags& f);
/// The swing-up's problem flags (spacing excluded); `gains` adds --ke, --energy-ratio and the search flags.
void AddSwingUpFlags(CLI::App* cmd, DesignFlags& f, bool gains = true);

}  // namespace brachio::cli
