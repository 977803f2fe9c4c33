#pragma once
/// @file Design problems as data: what `brachio design FILE.yaml` solves (problems/*.yaml).
///
///     problem: paper-ladder-0.6
///     description: "..."
///     kind: ladder                      # or swingup
///     models:
///       plant: table1                   # a preset or a model file (relative to this file)
///       controller: table1              # optional: the plant's model
///     ladder:                           # kind ladder
///       spacing: 0.6 m                  # one; [0.5 m, 0.6 m] an irregular ladder;
///                                       # {from: 0.3 m, to: 0.95 m, count: 66} a family
///       bars: [{x: 0 m, y: 0 m}, ...]   # or the bars as points (world/ladder.h), instead
///       condition: symmetric            # symmetric | reach | capture
///     swingup:                          # kind swingup
///       spacing: 0.6 m
///       omega: 3.36 rad/s               # optional: the ladder design's ω for this spacing
///       kick: {voltage: 3 V, duration: 0.1 s}   # or {speed: 0.5 rad/s}
///       gains: {ke: 0.47 s/rad^2, energy_ratio: 1.1}     # evaluate these, or
///       search:                                          # search them
///         ke: {from: 0.01 s/rad^2, to: 1.5 s/rad^2}
///         energy_ratio: {from: 0.9, to: 1.3}
///         objective: time               # time | margin
///         seed: 1
///       horizon: 15 s
///       side: front                     # either | front | rear
///       limit_margin: 0.9               # peaks must stay within this fraction of the limits
///     capture:
///       tolerance: 0.02 m
///       max_speed: 2 m/s                # the fastest arrival the gripper catches
///     integrator:
///       rtol: 1e-9
///
/// Every number carries its unit; unknown and repeated keys are rejected with the field named,
/// as in model files. Only `problem`, `kind`, `models.plant` and the kind's spacing are
/// required; the rest has the defaults shown (the same as the command-line flags').
///
/// SolveLadder / SolveSwingUp run a problem and ToControllerConfig turns the result into the
/// controller config the runtime executes, its provenance naming the problem file and its
/// SHA-256. The flag-only `brachio design ladder|swingup` builds the same DesignProblem.

#include <optional>
#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/swingup.h"

namespace brachio::design {

enum class ProblemKind { kLadder, kSwingUp };
inline constexpr ChoiceName<ProblemKind> kProblemKindNames[] = {{"ladder", ProblemKind::kLadder},
                                                                {"swingup", ProblemKind::kSwingUp}};
constexpr NameList<ProblemKind> Names(ProblemKind) noexcept { return kProblemKindNames; }
/// The file's `kind` and the section it names: "ladder" or "swingup".
inline const char* ProblemKindName(ProblemKind kind) noexcept { return NameOf(kind, "swingup"); }

/// The bars of a ladder problem: one spacing (a regular ladder), a spacing list (bars at one
/// height, world/ladder.h), a family of spacings (one independent design each) or bars as points.
struct Spacings {
  enum class Form { kOne, kList, kFamily, kBars };
  Form form = Form::kOne;
  std::vector<double> values = {0.6};  ///< m, in order (a family's N evenly spaced values; empty for kBars)
  std::vector<world::Point> bars;      ///< kBars: the bars, in the order of travel
  /// The ladder of a form other than a family.
  world::Ladder Ladder() const;
  /// The spacings `from` to `to`, `count` evenly spaced (a family); the first is `from` and the
  /// last `to`, exactly.
  static Spacings Family(double from, double to, int count);
};

/// The (K_e, R) box a swing-up search explores, and how.
struct SearchSpec {
  double ke_min = 0.01, ke_max = 1.5;       ///< s/rad²
  double ratio_min = 0.9, ratio_max = 1.3;  ///< R
  SwingUpObjective objective = SwingUpObjective::kTime;
  double seed = 1;                          ///< an integer ≥ 0 (NLopt's seed)
};

struct DesignProblem {
  ProblemKind kind = ProblemKind::kLadder;
  std::string name;         ///< the problem's name (the file's `problem`)
  std::string description;
  /// Where it was read from: the file's path; "" when it was built from flags. Errors name it.
  std::string source;
  std::string sha256;       ///< SHA-256 of the file's bytes ("" without a file)

  std::string plant = "table1";  ///< model: a preset name or a file path (resolved against the problem's folder)
  std::string controller;        ///< "": the plant's model

  // kind ladder
  Spacings spacings;
  LadderCondition condition = LadderCondition::kSymmetric;

  // kind swingup (the spacing is spacings.values[0], a single spacing)
  std::optional<double> omega;   ///< rad/s; empty: the ladder design's ω for the spacing and models
  Kick kick;                     ///< default: an ideal impulse to θ̇ = 0.5 rad/s
  bool search = false;           ///< search (K_e, R) in `box`; false: evaluate (ke, energy_ratio)
  double ke = 0.47;              ///< s/rad²
  double energy_ratio = 1.1;
  SearchSpec box;
  double horizon = 15.0;         ///< s
  CaptureSide side = CaptureSide::kEither;
  double limit_margin = 0.9;     ///< fraction of the voltage and elbow-speed limits a design may use

  double capture_tolerance = 0.02;  ///< m
  double capture_max_speed = config::kDefaultCaptureMaxSpeed;  ///< m/s
  double rtol = 1e-9;               ///< tolerances (relative and absolute) of the design's integrator, dopri5

  /// The name errors give the problem: its file, or "design problem" for one built from flags.
  std::string Origin() const { return source.empty() ? kFlagsOrigin : source; }
  static constexpr const char* kFlagsOrigin = "design problem";
};

/// Reads a problem file (a regular file). Throws InputError naming the file and the field.
DesignProblem LoadProblem(const std::string& path);
/// Parses problem text; `source` names it in errors (and resolves relative model paths).
DesignProblem ParseProblem(const std::string& yaml_text, const std::string& source);
/// The problem as a file of the form above (parses back to the same problem).
std::string ProblemToYaml(const DesignProblem& problem);

/// The design problem format as a Markdown table, from its sections' descriptions (docs/formats.md).
std::string ProblemFormatReference();

/// Checks every field's range and the combinations (a swing-up takes one spacing; the symmetric
/// condition a regular ladder); throws InputError(problem.Origin(), field). The field names are
/// the file's ("ladder.spacing", "swingup.gains.ke").
void Validate(const DesignProblem& problem);

/// The problem's models, loaded: the plant and the controller's (the plant's unless named).
/// Spacings are checked against the plant's reach. Throws InputError naming the field.
struct ProblemModels {
  model::RobotModel plant;
  model::RobotModel controller;
};
ProblemModels LoadModels(const DesignProblem& problem);

/// The rungs of a ladder, each designed from the pose the robot has there: rung k starts with its
/// hands on bars k and k + 1 (world/ladder.h) and aims at bar k + 2. Where the rear bar does not
/// mirror the one ahead the symmetric orbit does not exist and the rung is designed for `reach`
/// instead. Each solve is warm-started from the previous rung's ω. The design stops at the first
/// rung with no physical root (`stopped` says which bar and why, and what would reach it).
struct LadderRungs {
  world::Ladder ladder;                      ///< the bars designed for
  std::vector<double> spacings;              ///< each rung's distance to its bar (a family: the spacings)
  std::vector<LadderProblem> problems;       ///< each rung's problem (its bars)
  std::vector<LadderDesign> designs;
  std::vector<LadderCondition> conditions;   ///< what each rung was designed for
  /// The arm each rung was designed for (either: one model for both pivots).
  std::vector<config::RungArm> arms;
  std::string stopped;                       ///< why the design stopped early ("" when it did not)
  bool converged() const noexcept;
};
LadderRungs DesignLadderRungs(const LadderProblem& base, const world::Ladder& ladder, LadderOptions options);
/// The same for the problem's models, each rung designed for the arm that pivots in it: rung k
/// with the plant's and the controller's parameters of arm RungPivotArm(k) on the pivot
/// (RobotModel::ForPivot), and a regular ladder one rung per arm (A, then B). With both models
/// sharing one pivot model, exactly the one-model design above (rungs for either arm).
LadderRungs DesignLadderRungs(const LadderProblem& base, const world::Ladder& ladder, LadderOptions options,
                              const ProblemModels& models);
/// The arm (0 = A, 1 = B) that pivots in ladder swing `rung` of a ladder flown from the ceiling:
/// arm A first (runtime::PivotArmOf(kCeiling, rung)).
inline int RungPivotArm(std::size_t rung) noexcept { return static_cast<int>(rung % 2); }
/// True when the plant or the controller describes its arms by two different pivot models.
inline bool ArmsDiffer(const ProblemModels& models) noexcept {
  return !models.plant.SharesOnePivotModel() || !models.controller.SharesOnePivotModel();
}

/// Why a swing has no one-swing design, in words, with what would reach the bar: the roots'
/// verdicts (too fast to catch, beyond the drive's limits, ...) for a design that did not converge.
std::string UnreachableReason(const LadderProblem& problem, const LadderDesign& design);

/// The ladder design whose ω a swing-up on bars `spacing` away takes, and then continues with:
/// the symmetric orbit for the spacing on the plant, cancelling the controller's model.
LadderDesign DesignSwingUpLadder(const model::RobotModel& plant, const model::RobotModel& controller, double spacing);
/// The same with arm `arm` (0 = A, 1 = B) on the pivot (RobotModel::ForPivot of both models).
LadderDesign DesignSwingUpLadder(const model::RobotModel& plant, const model::RobotModel& controller, double spacing,
                                 int arm);

/// A solved ladder problem: the rungs of one ladder, or the designs of a family.
struct LadderSolution {
  bool family = false;
  LadderRungs rungs;  ///< for a family: one independent design per spacing
  bool converged() const noexcept { return rungs.converged(); }
};
LadderSolution SolveLadder(const DesignProblem& problem, const ProblemModels& models, const LadderOptions& options);

/// A solved swing-up problem.
struct SwingUpSolution {
  SwingUpProblem problem;      ///< what was evaluated or searched (ω resolved)
  SwingUpDesign design;
  double ladder_omega = 0.0;   ///< the ladder ω to continue with (0: no ladder design)
  /// For arms that differ (ArmsDiffer): the ladder ω with arm B on the pivot, the first ladder
  /// swing after a swing-up from hanging (arm A holds bar 0, arm B takes bar 1); 0 otherwise or
  /// when it has no design.
  double ladder_omega_b = 0.0;
  bool converged() const noexcept { return design.report.converged(); }
};
/// The SwingUpProblem a design problem describes, its ω resolved (the ladder design's, unless
/// given); `ladder_omega` receives the ladder ω to continue with. Throws InputError when no ω
/// can be found.
SwingUpProblem SwingUpProblemOf(const DesignProblem& problem, const ProblemModels& models, double& ladder_omega);
SwingUpSolution SolveSwingUp(const DesignProblem& problem, const ProblemModels& models);

/// The problem as a config is designed: a swing-up that counts either bar aims at the bar ahead
/// (side front), the bar the runtime swings toward.
DesignProblem ForConfig(DesignProblem problem);
/// Throws InputError(problem.Origin(), field) unless a config can be written from the problem:
/// a swing-up needs the voltage-pulse kick and the bar ahead the runtime applies; a ladder
/// family has no single config.
void RequireConfigurable(const DesignProblem& problem);

/// The controller config of a solved problem (it must have converged; for a swing-up, the kick
/// must be a voltage pulse and the target bar the one ahead, what the runtime applies). Its
/// provenance records `command`, the solver status and residual, the condition and, when the
/// problem came from a file, that file and its SHA-256. Throws InputError otherwise.
config::ControllerConfig ToControllerConfig(const DesignProblem& problem, const ProblemModels& models,
                                            const LadderSolution& solution, const std::string& command);
config::ControllerConfig ToControllerConfig(const DesignProblem& problem, const ProblemModels& models,
                                            const SwingUpSolution& solution, const std::string& command);

}  // namespace brachio::design
