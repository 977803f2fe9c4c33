#pragma once
/// @file The controller config: the artefact a design writes and the runtime executes.
///
/// A versioned YAML file (schema `brachio.controller-config`, version 1) that records
///  - the controller's model: every parameter and limit with its unit;
///  - the law: `law.kind` names the law the config adds to the ladder rungs. `ladder`: every
///    swing is a rung. A swing-up law (`swingup`, eq. 9): it swings the robot up from hanging,
///    after the kick it was designed with, to the bar ahead (+x); its fields are in
///    `law.<kind>` (config/law_config.h describes each law's fields once);
///  - the ladder geometry: one or more rungs, each a spacing with its designed ω (an irregular
///    ladder lists several; at most 10000);
///  - timing: the control rate (500 Hz), the gripper-open lead (0.08 s, sec. 4.1.1) and the
///    sensor watchdog (0.05 s; optional in files, for those written before it existed);
///  - the capture tolerance;
///  - provenance: tool version, git revision, date, the command, solver status and residual,
///    the shooting condition, and the design problem file and its SHA-256 when there was one.
/// Loading rejects unknown keys, missing fields, wrong units, values out of range and a newer
/// schema version, naming the field. Saving is atomic; save → load gives an identical config.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "brachio/config/law_config.h"
#include "brachio/model/parameters.h"

namespace brachio::config {

inline constexpr const char* kSchemaName = "brachio.controller-config";
inline constexpr int kSchemaVersion = 1;

/// Most rungs a config may list.
inline constexpr std::size_t kMaxRungs = 10000;

/// One rung of the ladder ahead: the spacing to the next bar and the ω designed for it (the
/// ladder law's one field).
struct Rung {
  double spacing = 0.0;  ///< m
  double omega = 0.0;    ///< rad/s
  LadderLawConfig Law() const noexcept { return LadderLawConfig{omega}; }
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Quantity("spacing", self.spacing, Unit::kMeter, Bounds::Positive(), ReferenceOnly("distance to the next bar"));
    v.Quantity("omega", self.omega, Unit::kRadianPerSecond, Bounds::PositiveUpTo(kMaxOmega),
               ReferenceOnly("the ladder omega designed for it"));
  }
  bool operator==(const Rung& o) const noexcept { return spacing == o.spacing && omega == o.omega; }
};

struct Provenance {
  std::string tool;           ///< "brachio 0.1.0"
  std::string git_revision;
  std::string created;        ///< UTC, ISO 8601
  std::string command;        ///< the command line that wrote the file
  std::string solver_status;  ///< design::SolverStatusName of the design
  double residual = 0.0;      ///< the design's final residual
  std::string condition;      ///< the shooting condition ("symmetric", ...)
  std::string problem;        ///< the design problem file, when the design came from one
  std::string problem_sha256; ///< SHA-256 of that file's bytes (as `sha256sum` prints it)
  /// A robust design (study/robust.h): the robot's own nominal model (the config's model is
  /// the one the law compensates), the uncertainty file it was designed for and its SHA-256,
  /// and its verified success probability, as text ("p = 0.99, 95 % interval [...], ...").
  std::string nominal_robot;
  std::string uncertainty;
  std::string uncertainty_sha256;
  std::string verified;
  /// A swing-up design: the limit margin it was designed with and its peaks against the limits,
  /// as text ("margin 0.9: peak |v_r| 3.1 V of 4 V, peak |theta2_dot| 11.3 rad/s of 12.6 rad/s").
  std::string limits;
  template <class Self, class V>
  static void VisitFields(Self& p, V& v) {
    v.Text("tool", p.tool, ReferenceOnly("the tool and version that wrote the file"));
    v.Text("git_revision", p.git_revision, ReferenceOnly("the tool's source revision"));
    v.Text("created", p.created, ReferenceOnly("when, UTC"));
    v.Text("command", p.command, ReferenceOnly("the command line that wrote the file"));
    v.Text("solver_status", p.solver_status, ReferenceOnly("the design's solver status"));
    v.Quantity("residual", p.residual, Unit::kDimensionless, Bounds::Any(), ReferenceOnly("the design's final residual"));
    v.Text("condition", p.condition, ReferenceOnly("the shooting condition"), /*optional=*/true);
    v.Text("problem", p.problem, "the design problem file", /*optional=*/true);
    v.Text("problem_sha256", p.problem_sha256, "SHA-256 of its bytes", /*optional=*/true);
    v.Text("nominal_robot", p.nominal_robot, "a robust design: the robot's own model", /*optional=*/true);
    v.Text("uncertainty", p.uncertainty, "a robust design: the uncertainty file", /*optional=*/true);
    v.Text("uncertainty_sha256", p.uncertainty_sha256, "SHA-256 of its bytes", /*optional=*/true);
    v.Text("verified", p.verified, "a robust design: its verified success probability", /*optional=*/true);
    v.Text("limits", p.limits, "a swing-up design: its limit margin and peaks", /*optional=*/true);
  }
  bool operator==(const Provenance& o) const noexcept {
    return tool == o.tool && git_revision == o.git_revision && created == o.created && command == o.command &&
           solver_status == o.solver_status && residual == o.residual && condition == o.condition &&
           problem == o.problem && problem_sha256 == o.problem_sha256 && nominal_robot == o.nominal_robot &&
           uncertainty == o.uncertainty && uncertainty_sha256 == o.uncertainty_sha256 && verified == o.verified &&
           limits == o.limits;
  }
};

struct ControllerConfig {
  int schema_version = kSchemaVersion;
  model::RobotModel model;     ///< the controller's model (what the law cancels) with its limits
  /// The swing-up stage: its law (a LawRole::kSwingUp law, law.kind in the file), run from
  /// hanging after its kick, before the rungs. Empty for law kind `ladder`.
  std::optional<LawConfig> swingup;
  std::vector<Rung> rungs;     ///< at least one
  double control_rate = 500.0;       ///< Hz
  double gripper_open_lead = 0.08;   ///< s, open command before the law starts
  double watchdog = 0.05;            ///< s without a fresh sensor reading before a safe stop
  double capture_tolerance = 0.02;   ///< m
  Provenance provenance;

  /// The file's law.kind: the swing-up law's kind, or "ladder".
  const char* LawKind() const noexcept;
  /// The law of rung i: the ladder law with that rung's ω.
  LawConfig RungLaw(std::size_t rung) const { return rungs.at(rung).Law(); }
  bool operator==(const ControllerConfig& o) const noexcept;
};

/// Checks ranges and consistency; throws InputError naming `source` and the field.
void Validate(const ControllerConfig& config, const std::string& source);

/// Parses YAML text; `source` names it in errors. Throws InputError.
ControllerConfig ParseConfig(const std::string& yaml_text, const std::string& source);
/// Reads a config file (a regular file only). Throws InputError. `sha256`, when given, receives
/// the SHA-256 of the file's bytes (what `sha256sum` prints), for the run manifest.
ControllerConfig LoadConfig(const std::string& path, std::string* sha256 = nullptr);
/// The YAML text of a config (every number with its unit, full precision).
std::string ConfigToYaml(const ControllerConfig& config);

/// The whole config as JSON, the file's structure with numbers in SI units (from the same
/// description as the file).
nlohmann::json ConfigToJson(const ControllerConfig& config);

/// The controller config format as a Markdown table, from its one description (docs/formats.md).
std::string ConfigFormatReference();
/// Validates, then writes atomically.
void SaveConfig(const std::string& path, const ControllerConfig& config);

/// A provenance record for now: tool version, git revision, UTC time and the command line.
Provenance MakeProvenance(const std::string& command);

/// One paragraph saying what the config would run (for `brachio config check`).
std::string Describe(const ControllerConfig& config);

}  // namespace brachio::config
