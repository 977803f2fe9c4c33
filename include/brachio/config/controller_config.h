#pragma once
/// @file The controller config: the artefact a design writes and the runtime executes.
///
/// A versioned YAML file (schema `brachio.controller-config`, version 2) that records
///  - the controller's model: every parameter and limit with its unit;
///  - the law: `law.kind` names the law the config adds to the ladder rungs. `ladder`: every
///    swing is a rung. A swing-up law (`swingup`, eq. 9): it swings the robot up from hanging,
///    after the kick it was designed with, from bar 0 to bar 1; its fields are in `law.<kind>`
///    (config/law_config.h describes each law's fields once);
///  - the ladder it was designed for (`ladder`: world/ladder.h, its frame and forms): a regular
///    ladder (one spacing, unbounded) or its bars, listed as points;
///  - the rungs: the ω designed for each ladder swing, rung k from bars k, k + 1 to bar k + 2. A
///    listed ladder has one rung per swing; a regular one a single rung, or one per arm (`arm`:
///    A, B) for a robot whose arms differ. The ladder law's centre θc comes from the bars;
///  - timing: the control rate (500 Hz), the gripper-open lead (0.08 s, sec. 4.1.1) and the
///    sensor watchdog (0.05 s);
///  - capture: the tolerance and the fastest arrival the gripper catches (`max_speed`);
///  - optional: the robot description it was designed for (`robot`), how the link to the robot
///    authenticates (`link`), and the success probability measured on fresh samples
///    (`validation`);
///  - provenance: tool version, git revision, date, the command, solver status and residual,
///    the shooting condition, and the design problem file and its SHA-256 when there was one.
/// Loading rejects unknown keys, missing fields, wrong units, values out of range and a newer
/// schema version, naming the field. Version 1 files (rungs with a spacing each, no `ladder`)
/// still load: their rungs become the ladder's spacing list (docs/formats.md, "Version 1").
/// Saving is atomic and always writes version 2; save → load gives an identical config.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "brachio/config/law_config.h"
#include "brachio/model/parameters.h"
#include "brachio/world/ladder.h"

namespace brachio::config {

inline constexpr const char* kSchemaName = "brachio.controller-config";
inline constexpr int kSchemaVersion = 2;

/// Most rungs a config may list.
inline constexpr std::size_t kMaxRungs = 10000;

/// Which arm a rung is for: the arm that pivots (hangs from the bar) during the swing.
enum class RungArm { kEither, kA, kB };
inline constexpr ChoiceName<RungArm> kRungArmNames[] = {
    {"either", RungArm::kEither}, {"A", RungArm::kA}, {"B", RungArm::kB}};
constexpr NameList<RungArm> Names(RungArm) noexcept { return kRungArmNames; }

/// One ladder swing's design: the ω of the ladder law (its one field; the centre comes from the
/// bars) and the arm it was designed for.
struct Rung {
  double omega = 0.0;                 ///< rad/s
  RungArm arm = RungArm::kEither;
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Quantity("omega", self.omega, Unit::kRadianPerSecond, Bounds::PositiveUpTo(kMaxOmega),
               ReferenceOnly("the ladder omega designed for the swing"));
    v.Choice("arm", self.arm, kRungArmNames, "the arm that pivots in this swing (either: the same model for both)",
             /*optional=*/true);
  }
  bool operator==(const Rung& o) const noexcept { return omega == o.omega && arm == o.arm; }
};

/// The robot description a config was designed for (a file of its own: arms, drive, sensors);
/// the robot's handshake compares its SHA-256.
struct RobotReference {
  std::string description;         ///< the file, as given to the design
  std::string description_sha256;  ///< SHA-256 of its bytes
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Text("description", self.description, "the robot description file");
    v.Text("description_sha256", self.description_sha256, "SHA-256 of its bytes");
  }
  bool operator==(const RobotReference& o) const noexcept {
    return description == o.description && description_sha256 == o.description_sha256;
  }
};

/// How the link to a robot authenticates its datagrams. The key itself is never in a config.
enum class LinkAuthentication { kNone, kSharedKey };
inline constexpr ChoiceName<LinkAuthentication> kLinkAuthenticationNames[] = {
    {"none", LinkAuthentication::kNone}, {"shared-key", LinkAuthentication::kSharedKey}};
constexpr NameList<LinkAuthentication> Names(LinkAuthentication) noexcept { return kLinkAuthenticationNames; }
struct LinkSettings {
  LinkAuthentication authentication = LinkAuthentication::kNone;
  std::string key_id;  ///< which shared key the robot and the controller hold (not the key)
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Choice("authentication", self.authentication, kLinkAuthenticationNames, "none | shared-key");
    v.Text("key_id", self.key_id, "the name of the shared key both ends hold (never the key)", /*optional=*/true);
  }
  bool operator==(const LinkSettings& o) const noexcept {
    return authentication == o.authentication && key_id == o.key_id;
  }
};

/// The success probability of the config measured on samples it was not designed on.
struct Validation {
  double success = 0.0;   ///< the fraction of samples that completed the task
  double lower = 0.0;     ///< its 95 % interval
  double upper = 0.0;
  double samples = 0.0;   ///< how many (an integer)
  double seed = 0.0;      ///< the first sample's seed (an integer)
  std::string mode;       ///< how the samples ran ("lock-step, sampled uncertainty")
  std::string uncertainty;         ///< the uncertainty file
  std::string uncertainty_sha256;  ///< SHA-256 of its bytes
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Quantity("success", self.success, Unit::kDimensionless, Bounds::Between(0.0, 1.0), "success probability");
    v.Quantity("lower", self.lower, Unit::kDimensionless, Bounds::Between(0.0, 1.0), "95 % interval, lower end");
    v.Quantity("upper", self.upper, Unit::kDimensionless, Bounds::Between(0.0, 1.0), "95 % interval, upper end");
    v.Quantity("samples", self.samples, Unit::kDimensionless, Bounds::Between(1.0, 1e9), "fresh samples run");
    v.Quantity("seed", self.seed, Unit::kDimensionless, Bounds::Between(0.0, 18446744073709551615.0), "first sample's seed");
    v.Text("mode", self.mode, "how they ran (lock-step or real time; nominal or sampled)");
    v.Text("uncertainty", self.uncertainty, "the uncertainty file the samples came from");
    v.Text("uncertainty_sha256", self.uncertainty_sha256, "SHA-256 of its bytes");
  }
  bool operator==(const Validation& o) const noexcept {
    return success == o.success && lower == o.lower && upper == o.upper && samples == o.samples && seed == o.seed &&
           mode == o.mode && uncertainty == o.uncertainty && uncertainty_sha256 == o.uncertainty_sha256;
  }
};

/// The default fastest arrival the gripper catches, m/s: a gripper that closes in t_c = 0.03 s
/// holds a bar that stays within its grab radius R = 0.03 m of it while it closes, and a bar
/// sweeping past crosses that zone (2R wide) in 2R/v, so v ≤ 2R/t_c = 2 m/s
/// (docs/conventions.md, "The capture speed").
inline constexpr double kDefaultCaptureMaxSpeed = 2.0;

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
  world::Ladder ladder;        ///< the bars it was designed for
  std::vector<Rung> rungs;     ///< at least one: one per swing of a listed ladder
  double control_rate = 500.0;       ///< Hz
  double gripper_open_lead = 0.08;   ///< s, open command before the law starts
  double watchdog = 0.05;            ///< s without a fresh sensor reading before a safe stop
  double capture_tolerance = 0.02;   ///< m
  double capture_max_speed = kDefaultCaptureMaxSpeed;  ///< m/s: a faster arrival is not caught
  std::optional<RobotReference> robot;
  std::optional<LinkSettings> link;
  std::optional<Validation> validation;
  Provenance provenance;

  /// The file's law.kind: the swing-up law's kind, or "ladder".
  const char* LawKind() const noexcept;
  /// Ladder swings the config can fly: the ladder's (kUnbounded for a regular one).
  std::size_t SwingCount() const noexcept { return ladder.rungs(); }
  /// The config rung that drives swing `swing` (0-based over the task's ladder swings) when
  /// `pivot_arm` (0 = A, 1 = B) pivots: a listed ladder's rung of that swing; a regular
  /// ladder's single rung, or the one for that arm.
  std::size_t RungFor(std::size_t swing, int pivot_arm) const noexcept;
  /// The law of ladder swing `swing`: its rung's ω, the centre from its bars.
  LawConfig RungLaw(std::size_t swing, int pivot_arm = 0) const;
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
