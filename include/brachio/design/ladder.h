#pragma once
/// @file Shooting for the ladder frequency ω (sec. 4.1.1 of the paper; docs/conventions.md, "The ladder orbit").
///
/// The robot starts at rest with both hands on bars a distance d apart (model::
/// LadderStartState), the rear gripper opens and the ladder law drives θ = θ1 + θ2/2 along
/// θ(t) = −(π/2) cos ωt. The elbow's other degree of freedom, r, is not controlled: ω must be
/// chosen so that the free gripper arrives at the front bar. Conditions:
///
///  - symmetric: θ2(π/(2ω); ω) = 0. The arm passes straight at the midpoint; for a model whose
///    closed loop is time-reversible (no uncancelled joint-1 friction) the orbit is then the
///    "neutral orbit" of [8] and ends at rest at the mirror pose.
///  - reach:     r(π/ω; ω) = d. The gripper is at the bar's distance when θ reaches π/2.
///  - capture:   p(t_c; ω) = bar for unknowns (ω, t_c): the gripper position meets the bar
///    exactly, for models where joint-1 friction breaks the symmetry (sec. 3.2.3).
///
/// Each is solved by bracketing (a scan of a geometric grid in ω at loose tolerance, outward
/// from the expected root), then Newton's method on the forward sensitivity dx/dω (from
/// dopri5, the default integrator), safeguarded to stay in the bracket, with Brent's method as
/// the fallback. Residuals at a time that depends on ω carry the event-time term:
/// d/dω x(T(ω); ω) = S(T) + ẋ(T) dT/dω. Every converged root is checked for being physical: the
/// elbow passes straight exactly once over the swing, θ2 never wraps (|θ2| < π), and the swing
/// ends with the elbow mirrored (θ2 > 0), and the gripper arrives slowly (below a fraction of
/// ω·d). Brackets are pre-checked at the scan's tolerance and only physical ones refined. Of the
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
  double spacing = 0.6;          ///< bar spacing d, m (bars at the pivot's height): the bar ahead
  /// Distance to the bar behind, where the swing starts, m (0: the same as `spacing`). On an
  /// irregular ladder the two differ and the symmetric orbit does not exist; use reach or capture.
  double rear_spacing = 0.0;
  LadderCondition condition = LadderCondition::kSymmetric;

  double StartSpacing() const noexcept { return rear_spacing > 0.0 ? rear_spacing : spacing; }
};

/// The problem for one robot on bars `spacing` apart: its model is both the plant and the
/// controller's, its limits are what the design is checked against.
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
  /// A root is physical only if the gripper arrives slower than this fraction of ω·d (the
  /// swing's speed scale, about 2 m/s at 0.6 m); the spurious roots cross the bar at 4–5 m/s, an
  /// irregular ladder's reach roots arrive at 0.2–0.5 m/s.
  double max_arrival_speed_ratio = 0.3;
  int max_iterations = 30;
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
  kFastArrival,       ///< the gripper arrives faster than max_arrival_speed_ratio · ω·d
  kRefinementFailed,  ///< Newton/Brent (or the capture Newton) did not converge from the bracket
};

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

/// Solves the ladder problem. Throws InputError for an unreachable spacing (d ≤ 0 or
/// d ≥ l1 + l2) or invalid options; everything numerical is a status in the report.
LadderDesign DesignLadder(const LadderProblem& problem, const LadderOptions& options);

/// Called after each design of a family with its index and the design (for progress).
using FamilyProgress = std::function<void(std::size_t index, const LadderDesign& design)>;

/// Designs ω for each spacing in turn, warm-starting each solve from its neighbour's ω
/// (continuation); a solve that fails falls back to the full search by itself.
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
