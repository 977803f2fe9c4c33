#pragma once
/// @file The controller config: the artefact a design writes and the runtime executes.
///
/// A versioned YAML file (schema `brachio.controller-config`, version 1) that records
///  - the controller's model: every parameter and limit with its unit;
///  - the law: `ladder` with ω, or `swingup` with ω, K_e, the energy ratio R (Ē* = R·Ē*_nom),
///    the pumping form and the kick pulse it was designed with (the bar ahead, +x, is the
///    target), plus the ladder ω to continue with after capture;
///  - the ladder geometry: one or more rungs, each a spacing with its designed ω (an irregular
///    ladder lists several);
///  - timing: the control rate (500 Hz), the gripper-open lead (0.08 s, sec. 4.1.1) and the
///    sensor watchdog (0.05 s; optional in files, for those written before it existed);
///  - the capture tolerance;
///  - provenance: tool version, git revision, date, the command, solver status and residual.
/// Loading rejects unknown keys, missing fields, wrong units, values out of range and a newer
/// schema version, naming the field. Saving is atomic; save → load gives an identical config.

#include <string>
#include <vector>

#include "brachio/control/target_dynamics.h"
#include "brachio/model/parameters.h"

namespace brachio::config {

inline constexpr const char* kSchemaName = "brachio.controller-config";
inline constexpr int kSchemaVersion = 1;

enum class LawKind { kLadder, kSwingUp };
const char* LawKindName(LawKind law) noexcept;

/// One rung of the ladder ahead: the spacing to the next bar and the ω designed for it.
struct Rung {
  double spacing = 0.0;  ///< m
  double omega = 0.0;    ///< rad/s
  bool operator==(const Rung& o) const noexcept { return spacing == o.spacing && omega == o.omega; }
};

struct SwingUpGains {
  double omega = 0.0;         ///< ω of the swing-up target, rad/s
  double ke = 0.0;            ///< K_e
  double energy_ratio = 1.1;  ///< R, Ē* = R·½ω²(π/2)²
  control::EnergyPumping pumping = control::EnergyPumping::kVelocity;
  double kick_voltage = 3.0;   ///< V, the pulse before the law starts (what the design used)
  double kick_duration = 0.1;  ///< s
  bool operator==(const SwingUpGains& o) const noexcept {
    return omega == o.omega && ke == o.ke && energy_ratio == o.energy_ratio && pumping == o.pumping &&
           kick_voltage == o.kick_voltage && kick_duration == o.kick_duration;
  }
};

struct Provenance {
  std::string tool;           ///< "brachio 0.1.0"
  std::string git_revision;
  std::string created;        ///< UTC, ISO 8601
  std::string command;        ///< the command line that wrote the file
  std::string solver_status;  ///< design::SolverStatusName of the design
  double residual = 0.0;      ///< the design's final residual
  std::string condition;      ///< the shooting condition ("symmetric", ...)
  bool operator==(const Provenance& o) const noexcept {
    return tool == o.tool && git_revision == o.git_revision && created == o.created && command == o.command &&
           solver_status == o.solver_status && residual == o.residual && condition == o.condition;
  }
};

struct ControllerConfig {
  int schema_version = kSchemaVersion;
  model::RobotModel model;     ///< the controller's model (what the law cancels) with its limits
  LawKind law = LawKind::kLadder;
  SwingUpGains swingup;        ///< used when law == kSwingUp
  std::vector<Rung> rungs;     ///< at least one
  double control_rate = 500.0;       ///< Hz
  double gripper_open_lead = 0.08;   ///< s, open command before the law starts
  double watchdog = 0.05;            ///< s without a fresh sensor reading before a safe stop
  double capture_tolerance = 0.02;   ///< m
  Provenance provenance;

  /// The ladder target for rung i.
  control::TargetDynamics LadderTarget(std::size_t rung) const;
  bool operator==(const ControllerConfig& o) const noexcept;
};

/// Checks ranges and consistency; throws InputError naming `source` and the field.
void Validate(const ControllerConfig& config, const std::string& source);

/// Parses YAML text; `source` names it in errors. Throws InputError.
ControllerConfig ParseConfig(const std::string& yaml_text, const std::string& source);
/// Reads a config file. Throws InputError.
ControllerConfig LoadConfig(const std::string& path);
/// The YAML text of a config (every number with its unit, full precision).
std::string ConfigToYaml(const ControllerConfig& config);
/// Validates, then writes atomically.
void SaveConfig(const std::string& path, const ControllerConfig& config);

/// A provenance record for now: tool version, git revision, UTC time and the command line.
Provenance MakeProvenance(const std::string& command);

/// One paragraph saying what the config would run (for `brachio config check`).
std::string Describe(const ControllerConfig& config);

}  // namespace brachio::config
