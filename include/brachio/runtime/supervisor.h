#pragma once
/// @file The runtime state machine: whole brachiation tasks, as in sec. 4 of the paper.
///
/// From the ceiling (both hands on bars): calibrate (the arm is still: estimate the gyro bias),
/// open the rear gripper, start the ladder law the config's lead (0.08 s) later, swing, detect
/// capture from the *sensed* state (the estimated gripper, moved on by its estimated velocity
/// over the gripper's closing time, within the capture tolerance of the bar ahead), close the
/// front gripper, wait for its switch, settle (zero voltage, re-zero the
/// gyro from the two-bar geometry), swap the arms' roles, and go on to the next rung.
/// From hanging (one hand on): calibrate, kick (a voltage pulse), swing-up law until capture of
/// the bar ahead, then ladder swings for the following rungs.
/// A missed bar (a swing longer than 1.5 π/ω + 0.5 s, or a swing-up past its horizon, or a
/// gripper that does not close) ends in a safe stop: zero voltage, grippers closed.
/// Safety, always on: the command is never NaN and never over the voltage limit; an estimate
/// beyond the θ2 limit or the elbow-speed limit (by 20 %), stale or frozen sensors (readings
/// repeated bit for bit) beyond the watchdog, or a robot fault stops safely. A tick without a
/// reading moves the estimate on by its rates. Every stop has a reason.
///
/// Configure() allocates and may throw; Step() is noexcept, bounded and allocation-free, with
/// the time passed in.

#include <cstdint>
#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/runtime/estimator.h"
#include "brachio/runtime/robot_interface.h"

namespace brachio::runtime {

enum class TaskStart { kCeiling, kHanging };

struct SupervisorOptions {
  TaskStart start = TaskStart::kCeiling;
  int rungs = 3;                    ///< ladder swings to complete (after the swing-up, if any)
  double calibration_time = 0.2;    ///< s still at the start, to estimate the gyro bias
  double settle_time = 0.2;         ///< s on two bars before the next release
  double close_timeout = 0.15;      ///< s for a gripper switch to report closed
  /// s the gripper takes to close: the close command goes out when the gripper, moving on at
  /// its estimated velocity, will be within the capture tolerance once closed (a swing-up
  /// arrives at ~1 m/s and would otherwise be 3 cm past the bar).
  double gripper_close_time = 0.03;
  double kick_voltage = 3.0;        ///< V, from hanging
  double kick_duration = 0.1;       ///< s
  double swingup_horizon = 15.0;    ///< s
  double watchdog = 0.05;           ///< s without a fresh reading → safe stop (Configure takes the config's)
  double sign_deadband = 0.05;      ///< rad/s: |q̇_i| below this compensates no Coulomb friction
  double encoder_resolution = 2.0 * 3.14159265358979323846 / 20000.0;
};

enum class Phase : int {
  kCalibrate, kRelease, kSwing, kKick, kSwingUp, kClosing, kSettle, kDone, kSafeStop,
};
const char* PhaseName(Phase phase) noexcept;

enum class Outcome { kRunning, kCompleted, kMissedBar, kSafeStop };
const char* OutcomeName(Outcome outcome) noexcept;

/// Bar positions (x, m) for a task: the bars held at the start (two from the ceiling, one
/// hanging), then one per swing, each the config rung's spacing ahead (the last rung repeats).
std::vector<double> TaskBars(const config::ControllerConfig& config, TaskStart start, int rungs);

/// What Step() reports for the log, besides the command.
struct StepReport {
  Phase phase = Phase::kCalibrate;
  model::State estimate = model::State::Zero();
  double gripper_distance = 0.0;  ///< estimated free gripper to the target bar, m
  int pivot_arm = 0;              ///< the arm the controller takes to hang from the pivot (0 = A, 1 = B)
  double pivot_x = 0.0;           ///< world x of the bar it hangs from, m (the task's first bar is x = 0)
  double target_x = 0.0;          ///< world x of the bar it is going for, m
  const char* event = "";         ///< a static string naming what happened this tick, or ""
};

class Supervisor {
 public:
  /// Validates and sizes everything; throws InputError for a config this task cannot run.
  void Configure(const config::ControllerConfig& config, const SupervisorOptions& options);

  /// One control tick at time t (s) with a fresh reading (`fresh` false: the link gave none).
  Command Step(double t, const SensorReading& reading, bool fresh, StepReport& report) noexcept;

  /// An operator stop (Ctrl-C): the same safe stop, with that reason.
  void Interrupt(double t) noexcept { SafeStop("interrupted by the operator", Outcome::kSafeStop, t); }
  /// A safe stop for a reason of the caller's (a static string), e.g. the task's time limit.
  void Stop(const char* reason, double t) noexcept { SafeStop(reason, Outcome::kSafeStop, t); }

  Outcome outcome() const noexcept { return outcome_; }
  const char* reason() const noexcept { return reason_; }
  int rungs_completed() const noexcept { return rungs_completed_; }
  double peak_voltage() const noexcept { return peak_voltage_; }
  int pivot_arm() const noexcept { return pivot_; }
  const SupervisorOptions& options() const noexcept { return o_; }

 private:
  void Enter(Phase phase, double t) noexcept;
  void SafeStop(const char* reason, Outcome outcome, double t) noexcept;
  double Spacing(int rung) const noexcept;
  model::State TwoBarPose(double rear_distance) const noexcept;
  model::Vector2 SignOf(const model::State& x) const noexcept;

  config::ControllerConfig config_;
  SupervisorOptions o_;
  std::vector<control::TargetDynamicsLaw> ladder_laws_;  // one per config rung
  std::vector<control::TargetDynamicsLaw> swingup_law_;  // zero or one
  StateEstimator estimator_;
  Phase phase_ = Phase::kCalibrate;
  double phase_start_ = 0.0;
  double last_fresh_ = 0.0;
  int pivot_ = 0;
  double pivot_x_ = 0.0;      // world x of the pivot bar (TaskBars' frame)
  int rung_ = 0;              // index of the swing under way (0-based over the task)
  int rungs_completed_ = 0;
  bool swingup_done_ = false;
  Outcome outcome_ = Outcome::kRunning;
  const char* reason_ = "";
  double peak_voltage_ = 0.0;
  double predicted_elbow_accel_ = 0.0;
  bool have_last_reading_ = false;
  bool frozen_ = false;
  double last_gyro_ = 0.0;
  std::int32_t last_counts_ = 0;
  std::uint32_t sequence_ = 0;
  bool grippers_open_[2] = {false, false};
};

}  // namespace brachio::runtime
