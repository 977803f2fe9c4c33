#pragma once
/// @file The event-accurate hybrid simulator.
///
/// Integrates eq. (7) for a plant model driven by a VoltageSource, with the integrator
/// IntegratorOptions::method names (sim/integrator_options.h): by default dopri5, the
/// Dormand–Prince 5(4) pair (src/sim/dopri5.cc); CVODES or ARKODE behind their adapters inside
/// the library otherwise. The right-hand side is smooth between events; everything
/// discontinuous is an event located by root finding:
///  - friction: a slipping joint's velocity reaches zero, or a stuck joint's static-friction
///    reaction reaches the friction cone c_i (sim/friction.h decides stick or slip);
///  - capture: the free gripper comes within the capture tolerance of a bar (terminal by
///    default: the gripper closes);
///  - closest approach: the gripper-to-bar distance has a local minimum (recorded, with the
///    distance, so a near miss is measured exactly);
///  - joint limit: |θ2| reaches the model's θ2 limit (terminal by default);
///  - breakpoints of the voltage source (the end of a kick pulse, table nodes) and the end time.
/// The state is augmented by two energy accounts integrated with it: the actuator work
/// ∫ K v θ̇2 dt and the friction loss ∫ (q̇ᵀ D q̇ + Σ c_i |q̇_i|) dt (J), so that
/// E(t) − E(0) = work − loss can be checked.

#include <cstddef>
#include <string>
#include <vector>

#include "brachio/common/enum_names.h"
#include "brachio/control/voltage_source.h"
#include "brachio/model/dynamics.h"
#include "brachio/sim/integrator_options.h"

namespace brachio::sim {

using model::State;
using model::Vector2;

struct SimulationOptions {
  double t_final = 2.0;             ///< end time, s (the start time is 0)
  IntegratorOptions integrator;     ///< tolerances and method
  double output_rate = 1000.0;      ///< trajectory samples per second, Hz (0: start and end only)
  std::vector<Vector2> bars;        ///< target bar positions relative to the pivot, m
  double capture_tolerance = 0.02;  ///< capture radius around a bar, m
  bool stop_at_capture = true;      ///< end the run at the first capture
  bool stop_at_joint_limit = true;  ///< end the run when |θ2| reaches the θ2 limit
  double theta2_limit = 0.0;        ///< |θ2| limit, rad (0: no limit event)
  long max_events = 100000;         ///< safety cap on the number of events
  long max_steps = 2000000;         ///< integrator steps before the run fails (a stalled step size)
  /// Forward sensitivities of the final state with respect to parameters of the source's
  /// feedback law: indices into VoltageSource::Parameters() (e.g. TargetDynamicsLaw::kOmega),
  /// all integrated with the state in one solve, by dopri5 (the default) or CVODES; a run with
  /// an ARKODE method integrates with CVODES Adams instead. Empty: none. Each sensitivity
  /// right-hand side is formed by centred differences, perturbing the parameter by
  /// h·|p| (h when p = 0), h = sqrt(rtol) clamped to [1e-8, 1e-3]: dopri5 along the state and
  /// the parameter at once (two right-hand sides, src/sim/dopri5.cc), CVODES each apart (four).
  std::vector<int> sensitivity_parameters;
};

enum class EventKind {
  kCapture,          ///< the gripper entered the capture tolerance of a bar
  kClosestApproach,  ///< local minimum of the gripper-to-bar distance
  kStick,            ///< a joint stuck (static friction holds it)
  kSlip,             ///< a joint started slipping or reversed
  kJointLimit,       ///< |θ2| reached its limit
};
inline constexpr ChoiceName<EventKind> kEventKindNames[] = {{"capture", EventKind::kCapture},
                                                            {"closest_approach", EventKind::kClosestApproach},
                                                            {"stick", EventKind::kStick},
                                                            {"slip", EventKind::kSlip},
                                                            {"joint_limit", EventKind::kJointLimit}};
constexpr NameList<EventKind> Names(EventKind) noexcept { return kEventKindNames; }
inline const char* EventKindName(EventKind kind) noexcept { return NameOf(kind); }

struct Event {
  EventKind kind = EventKind::kCapture;
  double t = 0.0;                             ///< s
  int index = 0;                              ///< bar index (capture, approach) or joint 0/1
  double distance = 0.0;                      ///< gripper-to-bar distance, m (capture, approach)
  Vector2 gripper_velocity = Vector2::Zero(); ///< m/s
  State state = State::Zero();                ///< state at the event
  double direction = 0.0;                     ///< slip direction for kSlip (−1/+1), limit side for kJointLimit
};

struct Sample {
  double t = 0.0;         ///< s
  State x = State::Zero();
  double voltage = 0.0;   ///< v_r, V
};

enum class SimulationStatus {
  kCompleted,         ///< reached the end time
  kCaptured,          ///< stopped at a capture
  kJointLimit,        ///< stopped at the θ2 limit
  kIntegratorFailure, ///< the integrator failed, or could not be set up or restarted (message says why)
  kEventLimit,        ///< too many events (chattering)
};
inline constexpr ChoiceName<SimulationStatus> kSimulationStatusNames[] = {
    {"completed", SimulationStatus::kCompleted},
    {"captured", SimulationStatus::kCaptured},
    {"joint_limit", SimulationStatus::kJointLimit},
    {"integrator_failure", SimulationStatus::kIntegratorFailure},
    {"event_limit", SimulationStatus::kEventLimit}};
constexpr NameList<SimulationStatus> Names(SimulationStatus) noexcept { return kSimulationStatusNames; }
inline const char* SimulationStatusName(SimulationStatus status) noexcept { return NameOf(status); }

struct SimulationStatistics {
  long steps = 0;            ///< the integrator's accepted internal steps
  long rhs_evaluations = 0;  ///< right-hand-side evaluations
  long guard_evaluations = 0;
  long failures = 0;         ///< rejected steps: error-test (and CVODES's nonlinear-solver) failures
  long resets = 0;           ///< re-initialisations (mode changes, breakpoints)
  long inconsistent_modes = 0;  ///< friction mode resolutions with no consistent choice
  long samples = 0;          ///< trajectory samples produced (kept in `trajectory`, or given to the sink)
  /// The run's wall time: the integration, the sampling and, for a run with a SampleSink, the
  /// sink's handling of the samples (output_seconds of it). Not the reading of inputs before
  /// the call or anything done with the result after it.
  double wall_seconds = 0.0;
  double output_seconds = 0.0;  ///< of wall_seconds, the time spent in the SampleSink
};

struct SimulationResult {
  SimulationStatus status = SimulationStatus::kCompleted;
  std::string message;
  /// First row at t = 0, last row at the end time exactly; empty for a run given a SampleSink.
  std::vector<Sample> trajectory;
  State start_state = State::Zero();  ///< the state at t = 0
  std::vector<Event> events;
  SimulationStatistics stats;
  double t_end = 0.0;
  State final_state = State::Zero();
  double peak_voltage = 0.0;       ///< max |v_r| over steps and samples, V
  double peak_elbow_speed = 0.0;   ///< max |θ̇2| over steps and samples, rad/s
  double actuator_work = 0.0;      ///< ∫ K v θ̇2 dt, J
  double friction_loss = 0.0;      ///< ∫ (q̇ᵀ D q̇ + Σ c_i |q̇_i|) dt, J
  /// d final_state / d p_k at the end time (held fixed), one per entry of
  /// SimulationOptions::sensitivity_parameters, when they were asked for. Across friction
  /// reversals they carry the saltation update S⁺ = S⁻ + (f⁻ − f⁺) dt*/dp with
  /// dt*/dp = −S⁻_q̇i / f⁻_q̇i; a joint sticking makes them invalid.
  std::vector<State> final_sensitivity;
  bool sensitivity_valid = false;
  std::vector<double> closest_approach;  ///< per bar: smallest distance seen, m
  std::vector<double> closest_approach_time;  ///< per bar: when, s

  bool ok() const noexcept {
    return status != SimulationStatus::kIntegratorFailure && status != SimulationStatus::kEventLimit;
  }
  /// The first capture event, or nullptr.
  const Event* FirstCapture() const noexcept;
};

/// The most trajectory samples a run may ask for (t_final × output_rate): 640 MB in memory at
/// kSampleBytes each (64 with Eigen's alignment), about 2.2 GB as a CSV (report.h,
/// kTrajectoryCsvBytesPerRow).
inline constexpr double kMaxSamples = 1e7;

/// What errors about SimulationOptions name as their source (fields: "t_final", "rtol", ...).
inline constexpr const char* kSimulationOptionsSource = "simulation options";

/// Checks the options: t_final finite > 0, 0 < rtol < 1, atol finite > 0, output_rate finite
/// ≥ 0 (and at most kMaxSamples samples), capture_tolerance finite > 0, theta2_limit ≥ 0, a step budget,
/// at most 4 sensitivities. Throws InputError(kSimulationOptionsSource, field).
void ValidateOptions(const SimulationOptions& options);

/// Simulates `plant` from x0 at t = 0 driven by `source`. Never throws for numerical trouble:
/// failures are a status. Throws InputError for invalid options (t_final ≤ 0, tolerances ≤ 0).
/// The samples are kept in SimulationResult::trajectory: t_final × output_rate + 2 of them at
/// most, kSampleBytes each.
SimulationResult Simulate(const model::Parameters& plant, const control::VoltageSource& source,
                          const State& x0, const SimulationOptions& options);

/// Where a run's trajectory samples go as they are produced, instead of into memory: in time
/// order (the first at t = 0, the last at the end time), in batches of at most kSampleBatch.
/// A long run so holds one batch, whatever its duration.
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void Consume(const Sample* samples, std::size_t count) = 0;
};
inline constexpr std::size_t kSampleBatch = 256;
inline constexpr std::size_t kSampleBytes = sizeof(Sample);

/// Simulate, each sample handed to `sink` (SimulationResult::trajectory stays empty;
/// stats.samples counts them). An exception from the sink ends the run and propagates.
SimulationResult Simulate(const model::Parameters& plant, const control::VoltageSource& source,
                          const State& x0, const SimulationOptions& options, SampleSink& sink);

/// The state after an ideal elbow impulse at x that sets θ̇ = θ̇1 + θ̇2/2 to `theta_dot`, the
/// pose unchanged: Δq̇ = J M⁻¹ (0, 1)ᵀ with J = (θ̇* − θ̇)/(n12 + n22/2).
State ApplyElbowImpulse(const model::Parameters& p, const State& x, double theta_dot) noexcept;

}  // namespace brachio::sim
