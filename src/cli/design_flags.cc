// The flags of the design commands and how they override a design problem's fields.
#include "design_flags.h"

#include <fmt/format.h>

#include "brachio/common/error.h"

namespace brachio::cli {
namespace {

// --spacing D | D1,D2,... | A:B:N.
design::Spacings ParseSpacings(const std::string& text) {
  if (text.find(':') != std::string::npos) {
    const std::vector<double> grid = ParseGrid(text, "--spacing", 10000, Unit::kMeter);
    design::Spacings s = design::Spacings::Family(grid.front(), grid.back(), static_cast<int>(grid.size()));
    s.values = grid;
    return s;
  }
  design::Spacings s;
  s.values = ParseQuantityList(text, ',', "--spacing", {Unit::kMeter},
                               "D, D1,D2,... (an irregular ladder) or A:B:N (N spacings from A to B), in m");
  s.form = s.values.size() == 1 ? design::Spacings::Form::kOne : design::Spacings::Form::kList;
  return s;
}

}  // namespace

std::vector<double> ParseBounds(const std::string& text, const std::string& flag, Unit unit) {
  const std::vector<double> parts = ParseQuantityList(text, ':', flag, {unit}, "A:B with 0 < A < B");
  if (parts.size() != 2 || !(parts[0] > 0.0) || !(parts[1] > parts[0])) {
    throw InputError(flag, "", fmt::format("'{}': expected A:B with 0 < A < B", text));
  }
  return parts;
}

design::DesignProblem ApplyFlags(design::DesignProblem p, const DesignFlags& f, FieldFlags& flags) {
  const std::string section = design::ProblemKindName(p.kind);
  const auto set = [&](auto& field, const auto& value, const std::string& name, const char* flag) {
    field = value;
    flags.Map(name, flag);
  };
  if (f.spacing) {
    if (p.kind == design::ProblemKind::kLadder) {
      set(p.spacings, ParseSpacings(*f.spacing), section + ".spacing", "--spacing");
    } else {
      const std::vector<double> d = ParseQuantityList(*f.spacing, ',', "--spacing", {Unit::kMeter}, "the distance to the target bar, m");
      if (d.size() != 1) throw InputError("--spacing", "", "a swing-up aims at one bar: give one spacing in m");
      p.spacings = design::Spacings{};
      set(p.spacings.values, d, section + ".spacing", "--spacing");
    }
  }
  if (f.model) set(p.plant, *f.model, "models.plant", "--model");
  if (f.controller_model) set(p.controller, *f.controller_model, "models.controller", "--controller-model");
  if (f.tolerance) set(p.capture_tolerance, *f.tolerance, "capture.tolerance", "--tolerance");
  if (f.rtol) set(p.rtol, *f.rtol, "integrator.rtol", "--rtol");
  if (f.condition) set(p.condition, design::ParseLadderCondition(*f.condition, "--condition"), "ladder.condition", "--condition");
  if (f.omega) set(p.omega, f.omega, "swingup.omega", "--omega");
  if (f.kick_speed && (f.kick_voltage || f.kick_duration)) {
    throw InputError("--kick-speed", "", "give either --kick-speed or --kick-voltage/--kick-duration");
  }
  if (f.kick_speed) {
    p.kick = design::Kick{};
    set(p.kick.speed, *f.kick_speed, "swingup.kick.speed", "--kick-speed");
  }
  if (f.kick_voltage || f.kick_duration) {
    if (!f.kick_voltage || !f.kick_duration) {
      throw InputError(f.kick_voltage ? "--kick-duration" : "--kick-voltage", "",
                       "missing: a pulse needs both --kick-voltage V and --kick-duration T");
    }
    if (!(*f.kick_duration > 0.0)) throw InputError("--kick-duration", "", "must be > 0 s");
    set(p.kick.voltage, *f.kick_voltage, "swingup.kick.voltage", "--kick-voltage");
    set(p.kick.duration, *f.kick_duration, "swingup.kick.duration", "--kick-duration");
  }
  if (f.search && (f.ke || f.energy_ratio)) throw InputError("--search", "", "give either --search or --ke/--energy-ratio");
  if (f.search) p.search = true;
  if (f.ke || f.energy_ratio) p.search = false;
  if (f.ke) set(p.ke, *f.ke, "swingup.gains.ke", "--ke");
  if (f.energy_ratio) set(p.energy_ratio, *f.energy_ratio, "swingup.gains.energy_ratio", "--energy-ratio");
  if (f.objective) {
    set(p.box.objective, design::ParseSwingUpObjective(*f.objective, "--objective"), "swingup.search.objective", "--objective");
  }
  if (f.ke_range) {
    const auto b = ParseBounds(*f.ke_range, "--ke-range", Unit::kSecondPerRadian2);
    p.box.ke_min = b[0], p.box.ke_max = b[1];
    flags.Map("swingup.search.ke", "--ke-range");
  }
  if (f.ratio_range) {
    const auto b = ParseBounds(*f.ratio_range, "--ratio-range", Unit::kDimensionless);
    p.box.ratio_min = b[0], p.box.ratio_max = b[1];
    flags.Map("swingup.search.energy_ratio", "--ratio-range");
  }
  if (f.seed) set(p.box.seed, static_cast<double>(*f.seed), "swingup.search.seed", "--seed");
  if (f.horizon) set(p.horizon, *f.horizon, "swingup.horizon", "--horizon");
  if (f.side) set(p.side, design::ParseCaptureSide(*f.side, "--side"), "swingup.side", "--side");
  if (f.limit_margin) set(p.limit_margin, *f.limit_margin, "swingup.limit_margin", "--limit-margin");
  return p;
}

void AddCommonFlags(CLI::App* cmd, DesignFlags& f) {
  cmd->add_option("--model", f.model, "plant model: preset name or YAML path (default table1)");
  cmd->add_option("--controller-model", f.controller_model, "model the law cancels (default: the plant's)");
  AddQuantityOption(cmd, "--tolerance", f.tolerance, Unit::kMeter, "capture tolerance, m (default 0.02)");
  cmd->add_option("--rtol", f.rtol,
                  "tolerance of the integrator, dopri5 by default (relative and absolute; default 1e-9)");
  cmd->add_option("-o,--output", f.output, "write the controller config (YAML) here");
  cmd->add_flag("--json", f.json, "print JSON");
  cmd->add_option("--robust", f.robust, "uncertainty file: design for the probability of completing the task over it");
  cmd->add_option("--robust-samples", f.robust_samples, "robust design: sampled robots per candidate")->capture_default_str();
  cmd->add_option("-j,--threads", f.threads, "robust design: worker threads")->capture_default_str();
}

void AddLadderFlags(CLI::App* cmd, DesignFlags& f) {
  cmd->add_option("--condition", f.condition, "symmetric | reach | capture (default symmetric)");
  cmd->add_flag("--all-roots", f.all_roots, "scan the whole range and report every root");
  cmd->add_option("--table", f.table, "family: write the omega(d) table (CSV) here");
  cmd->add_option("--plot", f.plot, "family: write the omega(d) figure (.svg or .png) here");
}

void AddSwingUpFlags(CLI::App* cmd, DesignFlags& f, bool gains) {
  AddQuantityOption(cmd, "--omega", f.omega, Unit::kRadianPerSecond, "target frequency, rad/s (default: the ladder design for this spacing)");
  AddQuantityOption(cmd, "--kick-speed", f.kick_speed, Unit::kRadianPerSecond, "ideal elbow impulse leaving theta_dot = S rad/s (default 0.5)");
  AddQuantityOption(cmd, "--kick-voltage", f.kick_voltage, Unit::kVolt, "voltage pulse V before the law starts");
  AddQuantityOption(cmd, "--kick-duration", f.kick_duration, Unit::kSecond, "length of the pulse, s");
  AddQuantityOption(cmd, "--horizon", f.horizon, Unit::kSecond, "longest swing-up simulated, s (default 15)");
  cmd->add_option("--side", f.side, "either | front | rear bar counts for capture (default either)");
  cmd->add_option("--limit-margin", f.limit_margin, "fraction of the voltage and elbow-speed limits a design may use, in (0, 1] (default 0.9)");
  if (!gains) return;
  AddQuantityOption(cmd, "--ke", f.ke, Unit::kSecondPerRadian2, "energy-pumping gain K_e, s/rad^2");
  cmd->add_option("--energy-ratio", f.energy_ratio, "R, E* = R * E*_nom (default 1.1)");
  cmd->add_flag("--search", f.search, "search (K_e, R): NLopt global + local, then Ipopt exact capture");
  cmd->add_option("--objective", f.objective, "time | margin (default time)");
  cmd->add_option("--ke-range", f.ke_range, "search bounds A:B on K_e (default 0.01:1.5)");
  cmd->add_option("--ratio-range", f.ratio_range, "search bounds A:B on R (default 0.9:1.3)");
  cmd->add_option("--seed", f.seed, "seed of the search (default 1)");
}

}  // namespace brachio::cli
