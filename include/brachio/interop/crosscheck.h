#pragma once
/// @file The cross-check: the same passive and open-loop runs in brachio and in MuJoCo.
///
/// The model is exported to MJCF (interop/export.h, without the elbow stop and the drive's
/// clamp, which brachio's simulator does not apply either) and integrated by MuJoCo's RK4 at a
/// fixed step; the voltage source is evaluated at every RK4 stage (MuJoCo's control callback),
/// so a time-varying input costs MuJoCo no order. brachio's reference run uses CVODES Adams at
/// rtol = atol = 1e-12. The model's armature (the elbow joint's MJCF `armature`) and centres of
/// mass off the link axes (the inertial `pos`) are in both; its drive lag Td in neither
/// (brachio's simulator has none: the lag is the runtime plant's). Both are sampled at the same
/// instants; the figure is the largest |Δθ1|, |Δθ2|.
/// Coulomb friction is where the engines differ by construction: MuJoCo's `frictionloss` is a
/// soft constraint (a friction force that grows over a velocity scale set by its solver
/// impedance), brachio's stick-slip is exact (a stuck joint does not move).
///
/// The timing runs the same first run in each engine at a matched accuracy: brachio at its
/// default method and tolerance (what a user gets), and MuJoCo at the largest step, from
/// a ladder of steps that divide the sample interval, whose angles are as close to the reference
/// as brachio's are (the steps 0.01 s / n, n = 1, 2, 3, 4, 5, 6, 8, 10, ... 1000). Each engine's time is
/// the best of three repetitions.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "brachio/control/voltage_source.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/parameters.h"
#include "brachio/sim/integrator_options.h"

namespace brachio::interop {

struct CrosscheckOptions {
  double duration = 3.0;            ///< s
  double step = 1e-4;               ///< MuJoCo's RK4 step, s (divides sample_interval)
  double sample_interval = 0.01;    ///< the instants compared, s
  std::vector<model::State> initial;  ///< empty: DefaultCrosscheckStates
  std::shared_ptr<const control::VoltageSource> voltage;  ///< null: zero
  bool coulomb = true;              ///< false: both engines without Coulomb friction
  bool timing = true;
  /// MuJoCo's model only: the links' centres of mass this far further off their axes than the
  /// model's own e1, e2 (m, CCW side positive), to measure what leaving them out costs.
  double com_offset1 = 0.0, com_offset2 = 0.0;
};

struct CrosscheckRun {
  model::State initial = model::State::Zero();
  double max_angle_difference = 0.0;  ///< max over samples of max(|Δθ1|, |Δθ2|), rad
  double max_theta1_difference = 0.0, max_theta2_difference = 0.0;  ///< rad
  double time_of_max = 0.0;           ///< s
  double final_theta1_brachio = 0.0, final_theta1_mujoco = 0.0;  ///< rad
  /// Energy balance residuals max |E(t) − E(0) − ∫ P dt| over the samples, J: brachio's from its
  /// integrated accounts (work − friction loss), MuJoCo's from its joint forces' power
  /// (actuator + passive + constraint) by the trapezoid rule at its step.
  double energy_residual_brachio = 0.0, energy_residual_mujoco = 0.0;
  double energy_scale = 0.0;          ///< max |E(t) − E(0)| of the brachio run, J
  double max_abs_theta2 = 0.0;        ///< rad, to see that no run reached the elbow stop
  std::string brachio_status;
  bool ok = true;
  std::string message;
};

struct EngineTiming {
  double brachio_rtol = sim::IntegratorOptions{}.rtol;      ///< brachio's default tolerance
  sim::OdeMethod brachio_method = sim::IntegratorOptions{}.method;  ///< and default method
  double brachio_error = 0.0;    ///< largest angle difference from the reference, rad
  double brachio_seconds = 0.0;  ///< wall time of one run (best of the repetitions)
  double mujoco_step = 0.0;      ///< the largest step as accurate as brachio, s (0: none was)
  double mujoco_error = 0.0;     ///< rad
  double mujoco_seconds = 0.0;
  /// false: the ladder stopped because two smaller steps did not bring MuJoCo closer to the
  /// reference (the engines' models differ: Coulomb friction), so no step matches brachio.
  bool converges = true;
  /// Every step tried: (step s, error rad, seconds).
  std::vector<std::array<double, 3>> ladder;
};

struct CrosscheckResult {
  std::vector<CrosscheckRun> runs;
  double max_angle_difference = 0.0;  ///< over every run, rad
  std::string mujoco_version;         ///< "2.2.2"
  double step = 0.0;
  bool coulomb = true;
  std::string voltage;                ///< the source's description
  bool timed = false;
  EngineTiming timing;
  bool ok = true;                     ///< false: an engine failed (message says which)
  std::string message;
};

/// Three initial states: a swing from θ1 = 0.5 rad with the arm straight, the ladder start at
/// 0.6 of the reach (the two-bar pose, at rest), and a moving state (1, −0.5, 2, −3).
std::vector<model::State> DefaultCrosscheckStates(const model::Parameters& p);

/// Runs the cross-check. Throws InputError for bad options (a step that does not divide the
/// sample interval, a duration out of range); an engine's failure is a status.
CrosscheckResult Crosscheck(const model::RobotModel& model, const CrosscheckOptions& options);

}  // namespace brachio::interop
