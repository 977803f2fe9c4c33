#pragma once
/// @file Shooting for the ladder frequency ω (sec. 4.1.1 of the paper; docs/conventions.md, "The ladder orbit").
///
/// The robot starts at rest with both hands on bars (model::TwoBarPose on the rear bar), the rear
/// gripper opens and the ladder law drives θ = θ1 + θ2/2 along θ(t) = θc − A cos ωt, from the
/// rear bar's polar angle θs to the target's θt (θc = (θs + θt)/2, A = (θt − θs)/2; for bars at
/// the pivot's height θ(t) = −(π/2) cos ωt). The elbow's other degree of freedom, r, is not
/// controlled: ω must be chosen so that the free gripper arrives at the front bar
/// (docs/conventions.md, "Bars at other heights"). Conditions:
///
///  - symmetric: θ2(π/(2ω); ω) = 0, for a rear bar that mirrors the target (the paper's ladder).
///    The arm passes straight at the midpoint; for a model whose
///    closed loop is time-reversible (no uncancelled joint-1 friction) the orbit is then the
///    "neutral orbit" of [8] and ends at rest at the mirror pose.
///  - reach:     r(π/ω; ω) = |target|. The gripper is at the bar's distance when θ reaches the
///    bar's angle.
///  - capture:   p(t_c; ω) = bar for unknowns (ω, t_c): the gripper position meets the bar
///    exactly, for models where joint-1 friction breaks the symmetry (sec. 3.2.3).
///
/// Each is solved by bracketing (a scan of a geometric grid in ω at loose tolerance, outward
/// from the expected root), then Newton's method on the forward sensitivity dx/dω (from
/// dopri5, the default integrator), safeguarded to stay in the bracket, with Brent's method as
/// the fallback. Residuals at a time that depends on ω carry the event-time term:
/// d/dω x(T(ω); ω) = S(T) + ẋ(T) dT/dω. Every converged root is checked for being physical: the
/// elbow passes straight exactly once over the swing, θ2 never wraps (|θ2| < π), and the swing
/// ends with the elbow mirrored (θ2 > 0), the gripper arrives no faster than it can catch
/// (max_arrival_speed), and the swing stays within the drive's voltage and elbow-speed limits.
/// Brackets are pre-checked at the scan's tolerance and only physical ones refined. Of the
/// physical roots the one with the smallest arrival miss plus speed (each scaled by d and ω·d)
/// is returned; the others are reported.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "brachio/design/solver_result.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/parameters.h"

namespace brachio::design {

/// What errors about a LadderProblem or its options name as their source (fields are the
/// struct's: "spacing", "condition").
inline constexpr const char* kLadderProblemSource = "ladder problem";

enum class LadderCondition { kSymmetric, kReach, kCapture };
inline constexpr ChoiceName<LadderCondition> kLadderConditionNames[] = {{"symmetric", LadderCondition::kSymmetric},
                                                                        {"reach", LadderCondition::kReach},
                                                                        {"capture", LadderCondition::kCapture}};
constexpr NameList<LadderCondition> Names(LadderCondition) noexcept { return kLadderConditionNames; }
inline const char* LadderConditionName(LadderCondition condition) noexcept { return NameOf(condition); }
/// Parses "symmetric", "reach" or "capture"; throws InputError naming `flag` otherwise.
inline LadderCondition ParseLadderCondition(const std::string& text, const std::string& flag) {
  return ParseChoice<LadderCondition>(text, flag, "", ", ");
}

struct LadderProblem {
  model::Parameters plant;       ///< the robot simulated
  model::Parameters controller;  ///< the model the ladder law cancels (usually the plant's)
  model::Limits limits;          ///< drive limits the design is checked against
  /// The swing's bars as offsets from the pivot bar, m (x ahead, y up): the free gripper starts
  /// on `rear` (behind, x < 0) in the two-bar pose and must take `target` (ahead, x > 0). The
  /// paper's ladder: (−d, 0) and (d, 0). The law swings θ from the rear bar's polar angle to the
  /// target's about their midpoint θc (world::SwingCenter).
  model::Vector2 rear{-0.6, 0.0};
  model::Vector2 target{0.6, 0.0};
  LadderCondition condition = LadderCondition::kSymmetric;
  /// The fastest arrival the gripper catches, m/s (config::kDefaultCaptureMaxSpeed, the config's
  /// capture.max_speed): a root arriving faster is not physical.
  double max_arrival_speed = 2.0;

  /// Bars at the pivot's height: `ahead` in front, `behind` behind (0: the same as ahead).
  void SetLevel(double ahead, double behind = 0.0) noexcept {
    target = model::Vector2(ahead, 0.0);
    rear = model::Vector2(-(behind > 0.0 ? behind : ahead), 0.0);
  }
  /// The distance to the bar ahead, m.
  double Distance() const noexcept { return target.norm(); }
  /// The rear bar is the target's mirror image about the vertical through the pivot: the
  /// symmetric orbit can exist.
  bool Mirrored() const noexcept { return rear[0] == -target[0] && rear[1] == target[1]; }
  /// θc of the law, rad: 0 for a mirrored swing.
  double Center() const noexcept;
};

/// The problem for one robot on bars `spacing` apart at one height: its model is both the plant
/// and the controller's, its limits are what the design is checked against.
LadderProblem LadderProblemFor(const model::RobotModel& robot, double spacing,
                               LadderCondition condition = LadderCondition::kSymmetric);

struct LadderOptions {
  /// Integrator tolerances (dopri5, the default), relative and absolute, of the refinement and
  /// the checks. 1e-9 puts the residual's error near 1e-9 rad and ω's near 1e-9 rad/s, far
  /// inside the 1e-6 a design needs.
  double rtol = 1e-9;
  double atol = 1e-9;
  double scan_rtol = 1e-5;       ///< tolerances of the bracketing scan and the physical pre-check
  double omega_min = 0.0;        ///< scan range, rad/s (0: 0.4 × the straight-arm pendulum frequency)
  double omega_max = 0.0;        ///< (0: 2.5 × the straight-arm pendulum frequency)
  int scan_points = 24;          ///< scan grid points, geometrically spaced over the range
  /// false: search the grid outward from the expected ω (0.85 × the pendulum frequency, or the
  /// warm start) and stop at the first physical root. true: scan the whole grid and refine every
  /// physical bracket (the others are reported either way as they are met).
  bool all_roots = false;
  /// Newton/Brent step tolerance on ω, relative. The residual is only known to about the
  /// integration tolerance, so tighter tolerances buy nothing; Newton also stops at that noise
  /// floor (|residual| below 100 rtol and no longer halving).
  double omega_tolerance = 1e-9;
  double residual_tolerance = 1e-9;  ///< |residual| tolerance (rad, m)
  int max_iterations = 30;
  /// true: a root whose swing exceeds the drive's voltage or elbow-speed limit is not physical
  /// (kBeyondLimits): what a config flies. false: it is kept and flagged (within_limits), for
  /// curves of ω against the spacing (DesignLadderFamily's callers choose).
  bool require_within_limits = true;
  /// Warm start (continuation): the outward search starts here when > 0.
  double omega_guess = 0.0;
};

/// What the checks made of a root.
enum class RootVerdict {
  kPhysical,          ///< the elbow passes straight once, ends mirrored, the gripper arrives slowly
  kSimulationFailed,  ///< the swing could not be simulated
  kElbowWraps,        ///< |θ2| reaches π
  kElbowCrossings,    ///< the elbow passes straight more or less than once
  kNotMirrored,       ///< the swing ends with θ2 ≤ 0
  kFastArrival,       ///< the gripper arrives faster than the problem's max_arrival_speed
  kBeyondLimits,      ///< the swing needs more voltage or elbow speed than the drive's limits
  kRefinementFailed,  ///< Newton/Brent did not converge from the bracket
  kNoCapture,         ///< the capture Newton on (ω, t_c) found no meeting of gripper and bar near the root
};

inline constexpr ChoiceName<RootVerdict> kRootVerdictNames[] = {
    {"physical", RootVerdict::kPhysical},           {"simulation_failed", RootVerdict::kSimulationFailed},
    {"elbow_wraps", RootVerdict::kElbowWraps},      {"elbow_crossings", RootVerdict::kElbowCrossings},
    {"not_mirrored", RootVerdict::kNotMirrored},    {"fast_arrival", RootVerdict::kFastArrival},
    {"beyond_limits", RootVerdict::kBeyondLimits},  {"refinement_failed", RootVerdict::kRefinementFailed},
    {"no_capture", RootVerdict::kNoCapture}};
constexpr NameList<RootVerdict> Names(RootVerdict) noexcept { return kRootVerdictNames; }
inline const char* RootVerdictName(RootVerdict verdict) noexcept { return NameOf(verdict); }

/// One root of the shooting condition and how it fares.
struct LadderRoot {
  double omega = 0.0;           ///< rad/s
  bool converged = false;       ///< refined to tolerance (non-physical brackets are not refined)
  bool physical = false;
  RootVerdict verdict = RootVerdict::kSimulationFailed;
  std::string rejection;        ///< why it is not physical, in words (empty when physical)
  double capture_error = 0.0;   ///< |gripper − bar| at the arrival time, m
  double arrival_speed = 0.0;   ///< |gripper velocity| at the arrival time, m/s
};

struct LadderDesign {
  SolverReport report;
  double omega = 0.0;            ///< rad/s
  double locomotion_time = 0.0;  ///< π/ω, s
  double arrival_time = 0.0;     ///< t_c for the capture condition, π/ω otherwise, s
  double capture_error = 0.0;    ///< |gripper − bar| at the arrival time, m
  double arrival_speed = 0.0;    ///< |gripper velocity| at the arrival time, m/s
  model::State arrival_state = model::State::Zero();
  double peak_voltage = 0.0;     ///< max |v_r| over the swing, V
  double peak_elbow_speed = 0.0; ///< max |θ̇2| over the swing, rad/s
  bool within_limits = false;    ///< peaks within the model's voltage and elbow-speed limits
  std::vector<LadderRoot> roots; ///< every root found (the chosen one included)
  /// The bracketing scan: (ω, residual) per sample; NaN residual where the simulation failed.
  std::vector<std::pair<double, double>> scan;
  /// For no-solution results: the scan sample with the smallest |residual| and its value.
  double closest_omega = 0.0;
  double closest_residual = 0.0;
};

/// Solves the ladder problem. Throws InputError for an unreachable bar (|offset| ≥ l1 + l2, or
/// not behind / ahead) or invalid options; everything numerical is a status in the report.
LadderDesign DesignLadder(const LadderProblem& problem, const LadderOptions& options);

/// Called after each design of a family with its index and the design (for progress).
using FamilyProgress = std::function<void(std::size_t index, const LadderDesign& design)>;

/// Designs ω for each spacing in turn, warm-starting each solve from its neighbour's ω
/// (continuation); a solve that fails falls back to the full search by itself. A family is a
/// curve: designs beyond the drive's limits are kept and flagged (require_within_limits false).
std::vector<LadderDesign> DesignLadderFamily(const LadderProblem& problem, const std::vector<double>& spacings,
                                             const LadderOptions& options, const FamilyProgress& progress = nullptr);

/// The shooting residual and its derivative dF/dω at ω (sensitivities from dopri5), for tests
/// and diagnostics. For kCapture the residual is the gripper's distance to the bar at π/ω.
struct ShootingEvaluation {
  bool ok = false;
  double residual = 0.0;
  double derivative = 0.0;  ///< dF/dω (NaN when unavailable)
  model::State state = model::State::Zero();  ///< state at the condition's time
};
ShootingEvaluation EvaluateLadderResidual(const LadderProblem& problem, double omega, double rtol,
                                          double atol, bool with_derivative);

}  // namespace brachio::design
