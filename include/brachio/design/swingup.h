#pragma once
/// @file Swing-up design: evaluating gains (K_e, Ē*) for capture, capture maps, and searches.
///
/// The robot hangs at rest from the pivot bar (one hand on) and is kicked (an ideal elbow
/// impulse leaving θ̇ = S, or a voltage pulse V for T seconds before the law starts, as in
/// the paper). The swing-up law (eq. 9) then pumps the pseudo-energy toward Ē* = R·Ē*_nom.
/// Capture is the first time the free gripper enters the capture tolerance of a target bar,
/// a distance d from the pivot at its height, in front (+x), behind (−x) or either; it is an
/// event of the simulator, so a short dip inside the tolerance is never missed. A design is
/// capture-consistent when it captures within the horizon without exceeding the model's
/// voltage, elbow-speed or θ2 limits on the way.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/design/solver_result.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/parameters.h"
#include "brachio/sim/simulator.h"

namespace brachio::design {

/// What errors about a SwingUpProblem name as their source (fields are the struct's: "ke").
inline constexpr const char* kSwingUpProblemSource = "swing-up problem";

/// Which bars count for capture.
enum class CaptureSide { kEither, kFront, kRear };
inline constexpr ChoiceName<CaptureSide> kCaptureSideNames[] = {
    {"either", CaptureSide::kEither}, {"front", CaptureSide::kFront}, {"rear", CaptureSide::kRear}};
constexpr NameList<CaptureSide> Names(CaptureSide) noexcept { return kCaptureSideNames; }
inline const char* CaptureSideName(CaptureSide side) noexcept { return NameOf(side, "either"); }
/// Parses "either", "front" or "rear"; throws InputError naming `flag` otherwise.
inline CaptureSide ParseCaptureSide(const std::string& text, const std::string& flag) {
  return ParseChoice<CaptureSide>(text, flag, "", ", ");
}

/// The initial kick from hanging at rest.
struct Kick {
  double speed = 0.5;     ///< ideal impulse: θ̇ right after it, rad/s (used when duration == 0)
  double voltage = 0.0;   ///< pulse voltage, V
  double duration = 0.0;  ///< pulse length, s (> 0 selects the pulse)
  bool IsPulse() const noexcept { return duration > 0.0; }
};

struct SwingUpProblem {
  model::Parameters plant;
  model::Parameters controller;
  model::Limits limits;
  double spacing = 0.6;      ///< m
  double omega = 0.0;        ///< rad/s (the ladder design's ω for this spacing and model)
  double ke = 0.47;          ///< K_e, s/rad²
  double energy_ratio = 1.1; ///< R
  control::EnergyPumping pumping = control::EnergyPumping::kVelocity;
  Kick kick;
  double tolerance = 0.02;   ///< capture tolerance, m
  /// The fastest arrival the gripper catches, m/s (config::kDefaultCaptureMaxSpeed): a faster
  /// capture is not capture-consistent.
  double max_capture_speed = 2.0;
  double horizon = 15.0;     ///< s
  CaptureSide side = CaptureSide::kEither;
  double rtol = 1e-9;        ///< integrator tolerances, relative and absolute (dopri5, the default)
  double output_rate = 100.0;  ///< samples per second used to count swings
  /// A capture-consistent design keeps its peak voltage and elbow speed within this fraction
  /// of the model's limits (1: the limits themselves). Design problems (DesignProblem, hence
  /// `brachio design` and `map swingup`) default to 0.9; this low-level struct keeps 1.
  double limit_margin = 1.0;
};

/// Checks the problem; throws InputError(kSwingUpProblemSource, field) for bad values.
void ValidateSwingUp(const SwingUpProblem& problem);

/// The problem for one robot (its model both plant and controller, its limits the checks) on
/// bars `spacing` away, with the target's ω; gains, kick and the rest at their defaults.
SwingUpProblem SwingUpProblemFor(const model::RobotModel& robot, double spacing, double omega);

struct SwingUpEvaluation {
  bool ok = false;               ///< the simulation ran (false: integrator failure)
  bool captured = false;         ///< the gripper entered the tolerance of a target bar
  bool capture_consistent = false;  ///< captured and no limit exceeded before it
  double capture_time = 0.0;     ///< s from the start (the kick pulse included)
  int side = 0;                  ///< +1 the bar in front (x = +d), −1 behind, 0 none
  int swings = 0;                ///< swings up to capture: turning points of θ before it + 1
  double min_miss = 0.0;         ///< closest approach to a target bar over the run, m
  double min_miss_time = 0.0;    ///< when, s
  double capture_speed = 0.0;    ///< gripper speed at capture, m/s
  double peak_voltage = 0.0;     ///< V, up to capture or the end
  double peak_elbow_speed = 0.0; ///< rad/s
  bool voltage_exceeded = false;
  bool elbow_speed_exceeded = false;
  bool too_fast = false;         ///< captured faster than max_capture_speed
  bool joint_limit_reached = false;
  double t_end = 0.0;
  long steps = 0;
  std::string message;
};

/// The simulation one evaluation runs (kick, then the swing-up law; bars at ±spacing as
/// `side` asks, stopping at the first capture or the θ2 stop), sampled at `output_rate` Hz, for
/// figures and for checks of an evaluation. `side_of_bar`, when given, receives +1 (front) or −1
/// (rear) for each of the simulation's bars.
sim::SimulationResult SimulateSwingUp(const SwingUpProblem& problem, double output_rate,
                                      std::vector<int>* side_of_bar = nullptr);

/// What drives the elbow in a swing-up with gains (K_e, R): the kick pulse then the swing-up law
/// (or the law alone after an ideal impulse, which `x0` then receives: hanging at rest, kicked).
std::shared_ptr<const control::VoltageSource> SwingUpSource(const SwingUpProblem& problem, double ke, double ratio,
                                                            model::State& x0);

/// Simulates one design. Never throws for numerical trouble (ok = false).
SwingUpEvaluation EvaluateSwingUp(const SwingUpProblem& problem);

/// About how long one evaluation of `problem` takes on one core, s: 4.2 ms for a 15 s horizon
/// (the benchmark's median on this project's machine), in proportion to the horizon. For the
/// work bounds of commands that run many (maps, studies), not a promise.
double EstimatedRolloutSeconds(const SwingUpProblem& problem) noexcept;

/// The most rollouts a map or study runs unless its caller raises the bound.
inline constexpr long kDefaultMaxRollouts = 20000;

/// A grid of designs over K_e × R, evaluated in parallel (one simulation, with its own
/// integrator, per task; `threads` workers). Results in row-major order: ke index outer.
struct CaptureMap {
  std::vector<double> ke;
  std::vector<double> energy_ratio;
  std::vector<SwingUpEvaluation> cells;  ///< ke.size() × energy_ratio.size()
  double wall_seconds = 0.0;
  const SwingUpEvaluation& at(std::size_t i, std::size_t j) const { return cells[i * energy_ratio.size() + j]; }
};
using MapProgress = std::function<void(std::size_t done, std::size_t total)>;
CaptureMap EvaluateCaptureMap(const SwingUpProblem& base, const std::vector<double>& ke,
                              const std::vector<double>& energy_ratio, int threads, const MapProgress& progress);

}  // namespace brachio::design

namespace brachio::design {

enum class SwingUpObjective {
  kTime,    ///< capture as early as possible (Ipopt then minimises t_c at exact capture)
  kMargin,  ///< the largest distance in (K_e, R) to a non-capturing design (Ipopt then
            ///< minimises the gripper speed at exact capture, in a small box around it)
};
inline constexpr ChoiceName<SwingUpObjective> kSwingUpObjectiveNames[] = {{"time", SwingUpObjective::kTime},
                                                                          {"margin", SwingUpObjective::kMargin}};
constexpr NameList<SwingUpObjective> Names(SwingUpObjective) noexcept { return kSwingUpObjectiveNames; }
/// Parses "time" or "margin"; throws InputError naming `flag` otherwise.
inline SwingUpObjective ParseSwingUpObjective(const std::string& text, const std::string& flag) {
  return ParseChoice<SwingUpObjective>(text, flag);
}

struct SwingUpSearchOptions {
  double ke_min = 0.01, ke_max = 1.5;  ///< bounds on K_e
  double ratio_min = 0.9, ratio_max = 1.3;  ///< bounds on R
  SwingUpObjective objective = SwingUpObjective::kTime;
  /// NLopt DIRECT-L budget (0: 400 for the time objective, 120 for margin, whose every
  /// capturing evaluation costs ~40 probe rollouts)
  int global_evaluations = 0;
  int local_evaluations = 0;     ///< NLopt Sbplx budget (0: 80 for time, 30 for margin)
  unsigned seed = 1;
  bool refine = true;            ///< run the Ipopt refinement
  int threads = 2;               ///< for the margin probes and the screen
  /// The screen: a screen_ke × screen_ratio capture map of the box (EvaluateCaptureMap, linspace
  /// grids including the bounds) whose fastest capture-consistent cells, none next to another
  /// taken, start further local searches beside the global pass's (−1: kScreenKe × kScreenRatio
  /// for the time objective, none for margin; 0 × 0: none).
  int screen_ke = -1, screen_ratio = -1;
  int screen_starts = 3;         ///< how many screen cells start a local search
};
/// The time objective's default screen: 40 × 11 cells (K_e steps of 0.038 s/rad² and R steps of
/// 0.04 over the default box), 440 rollouts, about 0.3 s on 2 threads.
inline constexpr int kScreenKe = 40, kScreenRatio = 11;

/// One drive-limit constraint of the Ipopt refinement at its solution: g = peak over [0, t_c] /
/// (margin · limit) − 1 ≤ 0.
struct LimitConstraint {
  double value = 0.0;       ///< g (−0.05: the peak is 5 % below margin · limit)
  double multiplier = 0.0;  ///< Ipopt's λ (> 0 when the limit holds the design back)
  bool active = false;      ///< g > −kActiveConstraint: the refined design rides margin · limit
};
/// |g| below this counts as an active limit constraint (Ipopt's tolerances are ~1e-8).
inline constexpr double kActiveConstraint = 1e-6;

struct SwingUpDesign {
  SolverReport report;           ///< overall status (kConverged: a capture-consistent design)
  double ke = 0.0;
  double energy_ratio = 0.0;
  SwingUpEvaluation evaluation;  ///< of the returned design
  double margin = 0.0;           ///< normalised distance to the nearest non-capturing design probed
  SolverReport global;           ///< the NLopt global pass
  SolverReport screen;           ///< the capture-map screen (status kNumericalFailure if not run)
  int starts = 1;                ///< local searches run (the global pass's and the screen's)
  std::string start;             ///< where the returned design's local search started
  SolverReport local;            ///< the NLopt local polish of the returned design
  SolverReport refinement;       ///< the Ipopt refinement (status kNumericalFailure if not run)
  bool refined = false;          ///< the returned design is the Ipopt one
  double exact_capture_time = 0.0;   ///< t_c of the refinement, s
  double exact_capture_error = 0.0;  ///< |gripper(t_c) − bar| after refinement, m
  LimitConstraint voltage_constraint;      ///< of the refinement (when refined)
  LimitConstraint elbow_speed_constraint;  ///< of the refinement (when refined)
  int rollouts = 0;
};

/// Objective value of one design (finite always): capture time for a capture-consistent
/// design; otherwise horizon + 1 + 10·(closest approach / d), plus 1 if it captured only by
/// exceeding a limit. Lower is better.
double SwingUpTimeObjective(const SwingUpProblem& problem, const SwingUpEvaluation& e) noexcept;

/// One design evaluated as a design result (no search): kConverged when it is capture-consistent.
SwingUpDesign EvaluateSwingUpDesign(const SwingUpProblem& problem);

/// Global NLopt pass and a capture-map screen of the box, then from the global pass's point and
/// from each of the screen's best cells a local polish (over the box from the global point, over
/// the neighbouring cells from a screen cell) and the Ipopt refinement; the best result wins
/// (capture-consistent first, then the objective). See SwingUpSearchOptions. The feasible
/// set is the capture-consistent designs: peak |v_r| ≤ margin · V_max and peak |θ̇2| ≤ margin ·
/// θ̇2_max over the rollout up to capture (SwingUpProblem::limit_margin). DIRECT-L and Sbplx
/// take bounds only, so the NLopt passes carry the limits through the objective (a design that
/// exceeds them scores above every capture-consistent one); the Ipopt refinement carries them
/// as inequality constraints (LimitConstraint, EvaluateRolloutPeaks), and its result is checked
/// by one more rollout.
SwingUpDesign SearchSwingUp(const SwingUpProblem& base, const SwingUpSearchOptions& options);

/// The peaks of |v_r| and |θ̇2| over [0, t_c] of the swing-up with gains (K_e, R), for the
/// Ipopt refinement's limit constraints. A smooth measure of the peak: the trajectory sampled at
/// kPeakSampleRate, each local maximum refined by the vertex of the parabola through it and its
/// neighbours (error ~(ω/rate)⁴ of the peak; the value varies smoothly as the peak slides along
/// the grid, so central differences of it are gradients). False if the simulation fails.
struct RolloutPeaks {
  double voltage = 0.0;      ///< V
  double elbow_speed = 0.0;  ///< rad/s
};
inline constexpr double kPeakSampleRate = 1000.0;  ///< Hz
bool EvaluateRolloutPeaks(const SwingUpProblem& problem, double ke, double ratio, double t_c, RolloutPeaks& out);

/// The capture constraint and its derivatives at (K_e, R, t_c): gripper(t_c) − bar, with
/// ∂/∂K_e and ∂/∂R from forward sensitivities (dopri5's, the default integrator) and ∂/∂t_c the gripper velocity. For
/// tests and the Ipopt refinement. Returns false if the simulation fails.
struct CaptureConstraint {
  model::Vector2 offset = model::Vector2::Zero();   ///< gripper − bar, m
  model::Vector2 d_ke = model::Vector2::Zero();     ///< m per unit K_e
  model::Vector2 d_ratio = model::Vector2::Zero();  ///< m per unit R
  model::Vector2 velocity = model::Vector2::Zero(); ///< m/s
  model::Vector2 acceleration = model::Vector2::Zero();  ///< m/s²
  model::Matrix2 dvelocity = model::Matrix2::Zero();      ///< ∂velocity/∂(K_e, R), columns
};
bool EvaluateCaptureConstraint(const SwingUpProblem& problem, double ke, double ratio, double t_c, int side,
                               CaptureConstraint& out);

}  // namespace brachio::design
