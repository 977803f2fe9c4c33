#pragma once
/// @file The runtime state machine: whole brachiation tasks, as in sec. 4 of the paper.
///
/// From the ceiling (both hands on bars): calibrate (the arm is still: estimate the gyro bias),
/// open the rear gripper, start the ladder law the config's lead (0.08 s) later, swing, detect
/// capture from the *sensed* state (the estimated gripper, moved on by its estimated velocity
/// over the gripper's closing time, within the capture tolerance of the bar ahead, no faster than
/// the config's capture.max_speed: a faster arrival is a missed bar), close the
/// front gripper, wait for its switch, settle (zero voltage, re-zero the
/// gyro from the two-bar geometry), swap the arms' roles, and go on to the next rung. Each swing's
/// law, predicted elbow acceleration, two-bar pose and capture check take the controller's model
/// of the arm on the pivot (RobotModel::ForPivot; one model for both unless it has a pivot_b).
/// From hanging (one hand on): calibrate, kick (a voltage pulse), swing-up law until capture of
/// the bar ahead, then ladder swings for the following rungs.
/// A missed bar (a swing longer than 1.5 π/ω + 0.5 s, or a swing-up past its horizon, or a
/// gripper that does not close) ends in a safe stop: zero voltage, grippers closed.
/// Safety, always on: the command is never NaN and never over the voltage limit; an estimate
/// beyond the θ2 limit or the elbow-speed limit (by 20 %), stale or frozen sensors (readings
/// repeated bit for bit) beyond the watchdog, or a robot fault stops safely. A tick without a
/// reading moves the estimate on by its rates. Every stop has a reason.
///
/// Step() is one handler per phase between a sensor stage (freshness, watchdog, estimator), an
/// always-on safety monitor and a command stage (limits, prediction). The laws are built from the
/// config through config::MakeLaw: any law the config names runs without the supervisor
/// knowing its kind. Configure() allocates and may throw; Step() is noexcept, bounded and
/// allocation-free, with the time passed in.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/control/law.h"
#include "brachio/runtime/estimator.h"
#include "brachio/runtime/robot_interface.h"
#include "brachio/runtime/start_pose.h"

namespace brachio::runtime {

/// Where errors about a task's options say they came from (the CLI names its flags instead).
inline constexpr const char* kTaskSource = "task";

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
  /// The kick from hanging; empty: the one the config's swing-up law was designed with.
  std::optional<config::Kick> kick;
  double swingup_horizon = 15.0;    ///< s
  /// rad/s: |q̇_i| below this compensates no Coulomb friction, except when a ladder swing breaks
  /// away from rest (both joints within it): then each joint's sign is that of its acceleration
  /// under the law's command without friction compensation, the direction it is about to move.
  double sign_deadband = 0.05;
  double encoder_resolution = kElbowEncoderResolution;  ///< rad per count
};

enum class Phase : int {
  kCalibrate, kRelease, kSwing, kKick, kSwingUp, kClosing, kSettle, kDone, kSafeStop,
};
inline constexpr ChoiceName<Phase> kPhaseNames[] = {
    {"calibrate", Phase::kCalibrate}, {"release", Phase::kRelease}, {"swing", Phase::kSwing},
    {"kick", Phase::kKick},           {"swingup", Phase::kSwingUp}, {"closing", Phase::kClosing},
    {"settle", Phase::kSettle},       {"done", Phase::kDone},       {"safe_stop", Phase::kSafeStop}};
constexpr NameList<Phase> Names(Phase) noexcept { return kPhaseNames; }
/// The phase's name in logs ("calibrate", ..., "safe_stop").
inline const char* PhaseName(Phase phase) noexcept { return NameOf(phase); }

enum class Outcome { kRunning, kCompleted, kMissedBar, kSafeStop };
inline constexpr ChoiceName<Outcome> kOutcomeNames[] = {{"running", Outcome::kRunning},
                                                        {"completed", Outcome::kCompleted},
                                                        {"missed_bar", Outcome::kMissedBar},
                                                        {"safe_stop", Outcome::kSafeStop}};
constexpr NameList<Outcome> Names(Outcome) noexcept { return kOutcomeNames; }
inline const char* OutcomeName(Outcome outcome) noexcept { return NameOf(outcome); }

/// What happened in a tick, for the log and the per-swing records.
enum class TaskEvent : int {
  kNone,
  kOpenRearGripper,      ///< from the ceiling: the rear gripper's open command
  kKick,                 ///< from hanging: the kick pulse starts
  kLadderLawOn,          ///< the ladder law starts a rung
  kSwingUpLawOn,         ///< the swing-up law starts after the kick
  kCaptureCloseGripper,  ///< capture detected: the free gripper's close command
  kGrasped,              ///< the free gripper's switch reports it closed on the bar
  kSwapArms,             ///< settled on two bars: the arm that caught is the new pivot
};
/// The events' names in logs ("" is kNone).
inline constexpr ChoiceName<TaskEvent> kTaskEventNames[] = {{"", TaskEvent::kNone},
                                                            {"open_rear_gripper", TaskEvent::kOpenRearGripper},
                                                            {"kick", TaskEvent::kKick},
                                                            {"ladder_law_on", TaskEvent::kLadderLawOn},
                                                            {"swingup_law_on", TaskEvent::kSwingUpLawOn},
                                                            {"capture_close_gripper", TaskEvent::kCaptureCloseGripper},
                                                            {"grasped", TaskEvent::kGrasped},
                                                            {"swap_arms", TaskEvent::kSwapArms}};
constexpr NameList<TaskEvent> Names(TaskEvent) noexcept { return kTaskEventNames; }
/// The event's name in logs ("open_rear_gripper", ...; "" for kNone).
inline const char* TaskEventName(TaskEvent event) noexcept { return NameOf(event, ""); }

/// The bars a task touches, in the world frame (world/ladder.h), the same for both starts: from
/// the ceiling the robot holds bars 0 and 1, hanging it hangs from bar 0 and its swing-up takes
/// bar 1; rung k takes bar k + 2. Bars 0 to rungs + 1 of the config's ladder (a listed ladder's
/// bars run out at its last).
std::vector<world::Point> TaskBars(const config::ControllerConfig& config, int rungs);

/// The ladder swings a task flies by default: every swing of a listed ladder, 3 of a regular one.
int DefaultRungs(const config::ControllerConfig& config) noexcept;
/// Throws InputError(kTaskSource, "rungs", ...) for more ladder swings than a listed ladder has
/// (naming its bars and swings); a regular ladder goes on without end.
void RequireRungsWithinLadder(const config::ControllerConfig& config, int rungs);

/// The arm (0 = A, 1 = B) that pivots in ladder swing `swing` (0-based): from the ceiling arm A
/// pivots first; hanging, arm B, which takes bar 1 in the swing-up.
int PivotArmOf(TaskStart start, std::size_t swing) noexcept;

/// Refuses a plant that cannot stand in the task's start pose or reach its bars: every gap
/// between consecutive bars of a task of `rungs` (TaskBars, the same for both starts) within the
/// plant's reach (l1 + l2), and the two-bar pose on each such pair, where it starts or settles,
/// within its theta2 limit. Throws InputError(source, plant.name, "the bars 0.72 m apart are out
/// of its reach (l1 + l2 = 0.629293 m)"), naming the bars on a listed ladder.
void RequirePlantFits(const config::ControllerConfig& config, int rungs, const model::RobotModel& plant,
                      const std::string& source);

/// What Step() reports for the log, besides the command.
struct StepReport {
  Phase phase = Phase::kCalibrate;
  model::State estimate = model::State::Zero();
  double gripper_distance = 0.0;  ///< estimated free gripper to the target bar, m
  double gripper_speed = 0.0;     ///< estimated free gripper speed, m/s
  int pivot_arm = 0;              ///< the arm the controller takes to hang from the pivot (0 = A, 1 = B)
  double pivot_x = 0.0;           ///< world position of the bar it hangs from, m (world/ladder.h: bar 0 at the origin)
  double pivot_y = 0.0;
  double target_x = 0.0;          ///< world position of the bar it is going for, m
  double target_y = 0.0;
  TaskEvent event = TaskEvent::kNone;
};

class Supervisor {
 public:
  /// Validates and sizes everything; throws InputError for a config this task cannot run
  /// (task options are named as fields of kTaskSource: "rungs", "start", "kick.voltage").
  void Configure(const config::ControllerConfig& config, const SupervisorOptions& options);

  /// One control tick at time t (s) with a fresh reading (`fresh` false: the link gave none).
  Command Step(double t, const SensorReading& reading, bool fresh, StepReport& report) noexcept;

  /// An operator stop (Ctrl-C, SIGTERM, SIGHUP): the same safe stop, with that reason (a static
  /// string, e.g. StopSignalReason's).
  void Interrupt(double t, const char* reason = "interrupted by the operator") noexcept {
    SafeStop(reason, Outcome::kSafeStop, t);
  }
  /// A safe stop for a reason of the caller's (a static string), e.g. the task's time limit.
  void Stop(const char* reason, double t) noexcept { SafeStop(reason, Outcome::kSafeStop, t); }

  Outcome outcome() const noexcept { return outcome_; }
  const char* reason() const noexcept { return reason_; }
  int rungs_completed() const noexcept { return rungs_completed_; }
  double peak_voltage() const noexcept { return peak_voltage_; }
  int pivot_arm() const noexcept { return pivot_; }
  const SupervisorOptions& options() const noexcept { return o_; }
  /// The kick the task applies from hanging (the config's, or the options' override).
  const config::Kick& kick() const noexcept { return kick_; }

 private:
  // What one tick works with, computed once from the estimate.
  struct Tick {
    double t = 0.0;
    double elapsed = 0.0;        // s in the current phase
    model::State x = model::State::Zero();
    model::Vector2 sign = model::Vector2::Zero();
    const control::Law* ladder = nullptr;  // the current rung's law
    double rung_omega = 0.0;     // its ω
    double closing_distance = 0.0;  // where the free gripper will be once closed, to the bar
    double gripper_speed = 0.0;     // the free gripper's estimated speed, m/s
    int free_arm = 1;
    bool in_swingup = false;
    // Phases that last a given time end when `elapsed` reaches it to within 1 ns: times are
    // ticks × period, so a whole number of ticks can come out a rounding error short.
    bool Lasted(double duration) const noexcept { return elapsed >= duration - 1e-9; }
  };

  // Sensors: freshness (frozen readings are stale), the estimator, the watchdog, faults.
  void ReadSensors(double t, const SensorReading& reading, bool fresh) noexcept;
  // The always-on checks on the estimate: a stop with its reason, or nothing.
  void MonitorSafety(const Tick& k) noexcept;
  // One handler per phase; each returns the voltage it commands.
  double OnCalibrate(const Tick& k, StepReport& report) noexcept;
  double OnRelease(const Tick& k, StepReport& report) noexcept;
  double OnKick(const Tick& k, StepReport& report) noexcept;
  double OnSwing(const Tick& k, StepReport& report) noexcept;
  double OnClosing(const Tick& k, const SensorReading& reading, StepReport& report) noexcept;
  double OnSettle(const Tick& k, StepReport& report) noexcept;
  // Limits the voltage, predicts the elbow for the estimator and assembles the command.
  Command Finish(const Tick& k, double voltage, const SensorReading& reading, StepReport& report) noexcept;

  void Enter(Phase phase, double t) noexcept;
  void SafeStop(const char* reason, Outcome outcome, double t) noexcept;
  // The ladder swing under way (0-based): the pivot bar less one (0 during a swing-up).
  std::size_t LadderSwing() const noexcept { return bar_ > 0 ? bar_ - 1 : 0; }
  // The law of the ladder swing under way, and its config rung.
  const control::Law* LadderLaw() const noexcept;
  const config::Rung& LadderRung() const noexcept;
  // The two-bar pose with the pivot on bar `pivot` and the free gripper on bar `pivot` - 1.
  model::State TwoBarPose(std::size_t pivot) const noexcept;
  // The controller's two-link parameters with the current pivot arm on the bar: what the law,
  // the estimator's prediction, the two-bar pose and the capture prediction take this swing.
  const model::Parameters& PivotModel() const noexcept { return config_.model.ForPivot(pivot_); }
  // The arm on the pivot during a swing-up from hanging: arm A holds bar 0.
  static constexpr int PivotArmOfSwingUp() noexcept { return 0; }
  model::Vector2 SignOf(const model::State& x) const noexcept;
  model::Vector2 BreakawaySign(const Tick& k) const noexcept;

  config::ControllerConfig config_;
  SupervisorOptions o_;
  config::Kick kick_;
  double watchdog_ = 0.05;  // the config's
  // A listed ladder: one per task swing; a regular one: one per pivot arm (0 = A, 1 = B).
  std::vector<std::unique_ptr<control::Law>> rung_laws_;
  std::unique_ptr<control::Law> swingup_law_;             // from hanging
  StateEstimator estimator_;
  Phase phase_ = Phase::kCalibrate;
  double phase_start_ = 0.0;
  double last_fresh_ = 0.0;
  int pivot_ = 0;
  std::size_t bar_ = 0;       // the bar the pivot holds (TaskBars' index); the target is bar_ + 1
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
