#include "brachio/runtime/supervisor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "brachio/common/error.h"

namespace brachio::runtime {

const char* PhaseName(Phase phase) noexcept {
  switch (phase) {
    case Phase::kCalibrate: return "calibrate";
    case Phase::kRelease: return "release";
    case Phase::kSwing: return "swing";
    case Phase::kKick: return "kick";
    case Phase::kSwingUp: return "swingup";
    case Phase::kClosing: return "closing";
    case Phase::kSettle: return "settle";
    case Phase::kDone: return "done";
    case Phase::kSafeStop: return "safe_stop";
  }
  return "unknown";
}

const char* OutcomeName(Outcome outcome) noexcept {
  switch (outcome) {
    case Outcome::kRunning: return "running";
    case Outcome::kCompleted: return "completed";
    case Outcome::kMissedBar: return "missed_bar";
    case Outcome::kSafeStop: return "safe_stop";
  }
  return "unknown";
}

std::vector<double> TaskBars(const config::ControllerConfig& config, TaskStart start, int rungs) {
  const auto spacing = [&](int rung) {
    return config.rungs[std::min<std::size_t>(static_cast<std::size_t>(std::max(rung, 0)), config.rungs.size() - 1)].spacing;
  };
  std::vector<double> bars = {0.0};
  if (start == TaskStart::kCeiling) {
    bars.push_back(spacing(0));  // the rear and the pivot bar
    for (int k = 0; k < rungs; ++k) bars.push_back(bars.back() + spacing(k));
  } else {
    for (int k = 0; k <= rungs; ++k) bars.push_back(bars.back() + spacing(k));  // swing-up, then rungs
  }
  return bars;
}

void Supervisor::Configure(const config::ControllerConfig& config, const SupervisorOptions& options) {
  config::Validate(config, "config");
  if (options.rungs < 0 || options.rungs > 10000) {
    throw InputError("--rungs", "", fmt::format("{}: expected 0 to 10000 ladder swings", options.rungs));
  }
  if (options.start == TaskStart::kCeiling && options.rungs < 1) {
    throw InputError("--rungs", "", "from the ceiling the task needs at least 1 rung");
  }
  if (options.start == TaskStart::kHanging && config.law != config::LawKind::kSwingUp) {
    throw InputError("--start", "", "hanging needs a swing-up config (law kind swingup, from brachio design swingup -o)");
  }
  if (!(options.kick_duration > 0.0) || !std::isfinite(options.kick_voltage)) {
    throw InputError("--kick-duration", "", "the kick needs a finite voltage and a duration > 0 s");
  }
  config_ = config;
  o_ = options;
  o_.watchdog = config.watchdog;  // the config's watchdog is the one that runs
  ladder_laws_.clear();
  for (const config::Rung& r : config.rungs) {
    ladder_laws_.emplace_back(config.model.parameters, control::TargetDynamics::Ladder(r.omega));
  }
  swingup_law_.clear();
  if (config.law == config::LawKind::kSwingUp) {
    swingup_law_.emplace_back(config.model.parameters,
                              control::TargetDynamics::SwingUp(config.swingup.omega, config.swingup.ke,
                                                               config.swingup.energy_ratio, config.swingup.pumping));
  }
  EstimatorOptions eo;
  eo.control_period = 1.0 / config.control_rate;
  eo.encoder_resolution = options.encoder_resolution;

  estimator_ = StateEstimator(eo);
  pivot_ = 0;
  rung_ = 0;
  pivot_x_ = o_.start == TaskStart::kCeiling ? Spacing(0) : 0.0;  // as TaskBars lays the bars out
  rungs_completed_ = 0;
  swingup_done_ = false;
  outcome_ = Outcome::kRunning;
  reason_ = "";
  peak_voltage_ = 0.0;
  predicted_elbow_accel_ = 0.0;
  sequence_ = 0;
  last_fresh_ = 0.0;
  have_last_reading_ = false;
  frozen_ = false;
  grippers_open_[0] = false;
  grippers_open_[1] = options.start == TaskStart::kHanging;  // the free hand stays open
  estimator_.Reset(options.start == TaskStart::kCeiling ? TwoBarPose(Spacing(0)) : model::State::Zero(), 0);
  Enter(Phase::kCalibrate, 0.0);
  estimator_.BeginStill();
}

double Supervisor::Spacing(int rung) const noexcept {
  const std::size_t n = config_.rungs.size();
  return config_.rungs[std::min<std::size_t>(static_cast<std::size_t>(rung), n - 1)].spacing;
}

model::State Supervisor::TwoBarPose(double rear_distance) const noexcept {
  return model::LadderStartState(config_.model.parameters, rear_distance);
}

model::Vector2 Supervisor::SignOf(const model::State& x) const noexcept {
  // Friction compensation from estimated velocities: within the deadband the sign is 0, so
  // estimation noise around a stop does not chatter the command by ±c_i/K.
  const auto sgn = [this](double v) { return std::abs(v) < o_.sign_deadband ? 0.0 : (v > 0.0 ? 1.0 : -1.0); };
  return model::Vector2(sgn(x[2]), sgn(x[3]));
}

void Supervisor::Enter(Phase phase, double t) noexcept {
  phase_ = phase;
  phase_start_ = t;
}

void Supervisor::SafeStop(const char* reason, Outcome outcome, double t) noexcept {
  if (phase_ == Phase::kSafeStop || phase_ == Phase::kDone) return;
  reason_ = reason;
  outcome_ = outcome;
  grippers_open_[0] = grippers_open_[1] = false;  // hold on with whatever holds
  Enter(Phase::kSafeStop, t);
}

Command Supervisor::Step(double t, const SensorReading& reading, bool fresh, StepReport& report) noexcept {
  report.event = "";
  double voltage = 0.0;
  // A live gyro is never bit-for-bit repeated (noise); a reading identical to the last one in
  // gyro and encoder is frozen sensors, as stale as no reading at all.
  if (fresh && have_last_reading_ && reading.gyro_rate == last_gyro_ && reading.elbow_counts == last_counts_) {
    fresh = false;
    frozen_ = true;
  } else if (fresh) {
    frozen_ = false;
  }
  if (fresh) {
    have_last_reading_ = true;
    last_gyro_ = reading.gyro_rate;
    last_counts_ = reading.elbow_counts;
    last_fresh_ = t;
    estimator_.Update(reading, predicted_elbow_accel_);
    if (reading.status != 0) SafeStop("the robot reports a fault", Outcome::kSafeStop, t);
  } else {
    estimator_.Predict(predicted_elbow_accel_);
    if (t - last_fresh_ > o_.watchdog && phase_ != Phase::kDone) {
      SafeStop(frozen_ ? "the sensors are frozen (identical readings) beyond the watchdog time"
                       : "no fresh sensor reading within the watchdog time",
               Outcome::kSafeStop, t);
    }
  }
  const model::State& x = estimator_.estimate();
  const model::Limits& limits = config_.model.limits;
  const bool moving = phase_ == Phase::kSwing || phase_ == Phase::kSwingUp || phase_ == Phase::kClosing ||
                      phase_ == Phase::kKick;
  // Time in the phase. Times are ticks × period, so a duration of a whole number of ticks can
  // come out a rounding error short (0.28 − 0.2 < 0.08); phases that last a given time end
  // when `elapsed` reaches it to within 1 ns, not one tick later.
  const double elapsed = t - phase_start_;
  const auto lasted = [elapsed](double duration) { return elapsed >= duration - 1e-9; };
  const control::TargetDynamicsLaw& ladder =
      ladder_laws_[std::min<std::size_t>(static_cast<std::size_t>(rung_), ladder_laws_.size() - 1)];
  // A ladder swing past its arrival time π/ω without a capture has missed the bar, whichever
  // check then stops it.
  const bool overdue = phase_ == Phase::kSwing && elapsed > M_PI / ladder.target().omega;
  if (!x.allFinite()) {
    SafeStop("the state estimate is not finite", Outcome::kSafeStop, t);
  } else if (moving && std::abs(x[1]) > limits.theta2) {
    SafeStop(overdue ? "missed the bar: past the arrival time, theta2 beyond its limit" : "theta2 beyond its limit",
             overdue ? Outcome::kMissedBar : Outcome::kSafeStop, t);
  } else if (moving && std::abs(x[3]) > 1.2 * limits.elbow_speed) {
    SafeStop(overdue ? "missed the bar: past the arrival time, elbow speed beyond 1.2 x its limit"
                     : "elbow speed beyond 1.2 x its limit",
             overdue ? Outcome::kMissedBar : Outcome::kSafeStop, t);
  }
  const model::Vector2 target(Spacing(rung_), 0.0);
  const model::Vector2 gripper = model::GripperPosition(config_.model.parameters, x.head<2>());
  report.gripper_distance = (gripper - target).norm();
  const model::Vector2 gripper_when_closed =
      gripper + o_.gripper_close_time * model::GripperVelocity(config_.model.parameters, x);
  const double closing_distance = (gripper_when_closed - target).norm();
  const int free_arm = 1 - pivot_;
  const bool in_swingup = o_.start == TaskStart::kHanging && !swingup_done_;

  switch (phase_) {
    case Phase::kCalibrate:
      if (lasted(o_.calibration_time)) {
        estimator_.Rezero(o_.start == TaskStart::kCeiling ? TwoBarPose(Spacing(0)) : model::State::Zero());
        report.event = "calibrated";
        if (o_.start == TaskStart::kCeiling) {
          grippers_open_[free_arm] = true;
          Enter(Phase::kRelease, t);
          report.event = "open_rear_gripper";
        } else {
          Enter(Phase::kKick, t);
          report.event = "kick";
        }
      }
      break;
    case Phase::kRelease:
      if (lasted(config_.gripper_open_lead)) {
        Enter(Phase::kSwing, t);
        report.event = "ladder_law_on";
        voltage = ladder.Voltage(x, SignOf(x));
      }
      break;
    case Phase::kKick:
      voltage = o_.kick_voltage;
      if (lasted(o_.kick_duration)) {
        Enter(Phase::kSwingUp, t);
        report.event = "swingup_law_on";
      }
      break;
    case Phase::kSwing:
    case Phase::kSwingUp: {
      const bool swingup = phase_ == Phase::kSwingUp;
      voltage = swingup ? swingup_law_.front().Voltage(x, SignOf(x)) : ladder.Voltage(x, SignOf(x));
      if (closing_distance <= config_.capture_tolerance) {
        grippers_open_[free_arm] = false;
        Enter(Phase::kClosing, t);
        report.event = "capture_close_gripper";
      } else if (swingup ? elapsed > o_.swingup_horizon : elapsed > 1.5 * M_PI / ladder.target().omega + 0.5) {
        SafeStop(swingup ? "the swing-up did not reach the bar within its horizon"
                         : "the swing did not reach the bar (timeout)",
                 Outcome::kMissedBar, t);
      }
      break;
    }
    case Phase::kClosing:
      voltage = in_swingup ? swingup_law_.front().Voltage(x, SignOf(x)) : ladder.Voltage(x, SignOf(x));
      if (reading.gripper_closed[free_arm]) {
        Enter(Phase::kSettle, t);
        estimator_.BeginStill();
        report.event = "grasped";
      } else if (elapsed > o_.close_timeout) {
        SafeStop("the gripper closed on no bar", Outcome::kMissedBar, t);
      }
      break;
    case Phase::kSettle:
      if (lasted(o_.settle_time)) {
        // The arm that caught is the new pivot; the old pivot, now behind, is the free hand.
        const double rear = Spacing(rung_);
        pivot_ = free_arm;
        pivot_x_ += rear;
        estimator_.SetPivot(pivot_);
        estimator_.Rezero(TwoBarPose(rear));
        if (in_swingup) {
          swingup_done_ = true;
        } else {
          ++rungs_completed_;
        }
        ++rung_;
        report.event = "swap_arms";
        if (rungs_completed_ >= o_.rungs) {
          outcome_ = Outcome::kCompleted;
          reason_ = "all rungs completed";
          Enter(Phase::kDone, t);
        } else {
          grippers_open_[1 - pivot_] = true;
          Enter(Phase::kRelease, t);
        }
      }
      break;
    case Phase::kDone:
    case Phase::kSafeStop:
      break;
  }

  if (!std::isfinite(voltage)) {
    voltage = 0.0;
    SafeStop("the law produced a non-finite voltage", Outcome::kSafeStop, t);
  }
  if (phase_ == Phase::kSafeStop || phase_ == Phase::kDone) voltage = 0.0;
  voltage = std::clamp(voltage, -limits.voltage, limits.voltage);
  peak_voltage_ = std::max(peak_voltage_, std::abs(voltage));

  // The elbow acceleration the controller's model expects under this command, for the next
  // estimator update (zero while both hands hold: the arm cannot move).
  const bool swinging = phase_ == Phase::kSwing || phase_ == Phase::kSwingUp || phase_ == Phase::kClosing ||
                        phase_ == Phase::kKick;
  predicted_elbow_accel_ =
      swinging ? model::ForwardDynamics(config_.model.parameters, x, voltage, SignOf(x))[1] : 0.0;
  if (!std::isfinite(predicted_elbow_accel_)) predicted_elbow_accel_ = 0.0;

  Command c;
  c.sequence = ++sequence_;
  c.echoed_sensor = reading.sequence;
  c.voltage = voltage;
  c.gripper_open[0] = grippers_open_[0];
  c.gripper_open[1] = grippers_open_[1];
  c.enable = phase_ != Phase::kSafeStop && phase_ != Phase::kDone;
  report.phase = phase_;
  report.estimate = x;
  report.pivot_arm = pivot_;
  report.pivot_x = pivot_x_;
  report.target_x = pivot_x_ + Spacing(rung_);
  return c;
}

}  // namespace brachio::runtime
