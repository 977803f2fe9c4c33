#include "brachio/runtime/supervisor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "brachio/common/error.h"
#include "brachio/runtime/protocol.h"

namespace brachio::runtime {

std::vector<world::Point> TaskBars(const config::ControllerConfig& config, int rungs) {
  return config.ladder.TaskBars(static_cast<std::size_t>(std::max(rungs, 0)));
}

int DefaultRungs(const config::ControllerConfig& config) noexcept {
  return config.ladder.regular() ? 3 : static_cast<int>(std::min<std::size_t>(config.ladder.rungs(), config::kMaxRungs));
}

void RequireRungsWithinLadder(const config::ControllerConfig& config, int rungs) {
  if (config.ladder.regular() || rungs < 0 || static_cast<std::size_t>(rungs) <= config.ladder.rungs()) return;
  throw InputError(kTaskSource, "rungs",
                   fmt::format("{}: the config's ladder has {} bars, {} ladder swings from its start (expected at most "
                               "{}; only a regular ladder goes on without end)",
                               rungs, config.ladder.bars().size(), config.ladder.rungs(), config.ladder.rungs()));
}

int PivotArmOf(TaskStart start, std::size_t swing) noexcept {
  return static_cast<int>((swing + (start == TaskStart::kHanging ? 1 : 0)) % 2);
}

void RequirePlantFits(const config::ControllerConfig& config, int rungs, const model::RobotModel& plant,
                      const std::string& source) {
  const model::Parameters& p = plant.parameters;
  const double reach = p.l1 + p.l2;
  const std::vector<world::Point> bars = TaskBars(config, rungs);
  // The same pair of bars, one gap apart, recurs on a regular ladder: each distinct gap is checked once.
  const std::size_t pairs = config.ladder.regular() ? 1 : bars.size() - 1;
  for (std::size_t i = 0; i < pairs && i + 1 < bars.size(); ++i) {
    const double gap = world::Distance(bars[i], bars[i + 1]);
    const bool regular = config.ladder.regular();
    if (!model::Reachable(p, model::AsVector(bars[i + 1] - bars[i]))) {
      throw InputError(source, plant.name,
                       fmt::format("{} out of its reach (l1 + l2 = {} m)",
                                   regular ? fmt::format("the bars {} m apart are", FormatNumber(gap))
                                           : fmt::format("bars {} and {}, {} m apart, are", i, i + 1, FormatNumber(gap)),
                                   FormatNumber(reach)));
    }
    // Both hands on the pair: the pivot on bar i + 1, the free gripper on bar i behind it.
    const double theta2 = model::TwoBarPose(p, model::AsVector(bars[i] - bars[i + 1]))[1];
    if (!(std::abs(theta2) < plant.limits.theta2)) {
      throw InputError(source, plant.name,
                       fmt::format("on {} its two-bar pose has theta2 = {} rad, at or beyond its limit of {} rad",
                                   regular ? fmt::format("bars {} m apart", FormatNumber(gap))
                                           : fmt::format("bars {} and {} ({} m apart)", i, i + 1, FormatNumber(gap)),
                                   FormatNumber(theta2), FormatNumber(plant.limits.theta2)));
    }
  }
}

namespace {

// The ladder laws of a task, each cancelling the model of the arm that pivots in its swing: one
// per task swing on a listed ladder (the swing's rung, its centre from its bars), one per arm on
// a regular one. Refuses a rung for an arm that does not pivot in its swing.
std::vector<std::unique_ptr<control::Law>> LadderLaws(const config::ControllerConfig& config,
                                                      const SupervisorOptions& options) {
  std::vector<std::unique_ptr<control::Law>> laws;
  if (config.ladder.regular()) {
    // One law per arm: its config rung (ValidateRungs: one for both arms, or one per arm) with
    // the model of that arm on the pivot.
    for (int arm = 0; arm < 2; ++arm) {
      laws.push_back(config::MakeLaw(config.RungLaw(0, arm), config.model.ForPivot(arm)));
    }
    return laws;
  }
  // A listed ladder: swing s is the config's rung s, for the arm that pivots in it.
  const std::size_t swings = static_cast<std::size_t>(std::max(options.rungs, 1));
  for (std::size_t s = 0; s < swings; ++s) {
    const int arm = PivotArmOf(options.start, s);
    const config::RungArm rung_arm = config.rungs[config.RungFor(s, arm)].arm;
    if (rung_arm != config::RungArm::kEither && rung_arm != (arm == 0 ? config::RungArm::kA : config::RungArm::kB)) {
      throw InputError(kTaskSource, "start",
                       fmt::format("from {} arm {} pivots in swing {}, but the config's rungs[{}] is for arm {}",
                                   options.start == TaskStart::kCeiling ? "the ceiling" : "hanging", arm == 0 ? "A" : "B",
                                   s + 1, config.RungFor(s, arm), NameOf(rung_arm)));
    }
    laws.push_back(config::MakeLaw(config.RungLaw(s, arm), config.model.ForPivot(arm)));
  }
  return laws;
}

}  // namespace

void Supervisor::Configure(const config::ControllerConfig& config, const SupervisorOptions& options) {
  config::Validate(config, "config");
  if (options.rungs < 0 || options.rungs > static_cast<int>(config::kMaxRungs)) {
    throw InputError(kTaskSource, "rungs", fmt::format("{}: expected 0 to {} ladder swings", options.rungs, config::kMaxRungs));
  }
  if (options.start == TaskStart::kCeiling && options.rungs < 1) {
    throw InputError(kTaskSource, "rungs", "from the ceiling the task needs at least 1 rung");
  }
  if (options.start == TaskStart::kHanging && !config.swingup) {
    throw InputError(kTaskSource, "start", "hanging needs a swing-up config (law kind swingup, from brachio design swingup -o)");
  }
  RequireRungsWithinLadder(config, options.rungs);
  std::vector<std::unique_ptr<control::Law>> laws = LadderLaws(config, options);
  config_ = config;
  o_ = options;
  watchdog_ = config.watchdog;  // the config's watchdog is the one that runs
  rung_laws_ = std::move(laws);
  swingup_law_.reset();
  kick_ = config::Kick{};
  if (config.swingup) {
    // The kick a task overrides is checked as the config's own would be.
    config::LawConfig law = *config.swingup;
    if (options.kick) {
      if (config::Kick* k = config::KickOf(law)) *k = *options.kick;
      config::Validate(law, config.model, kTaskSource, fmt::format("law.{}.", config::LawKindName(law)));
    }
    if (const config::Kick* k = config::KickOf(law)) kick_ = *k;
    swingup_law_ = config::MakeLaw(law, config.model.ForPivot(PivotArmOfSwingUp()));
  }
  EstimatorOptions eo;
  eo.control_period = 1.0 / config.control_rate;
  eo.encoder_resolution = options.encoder_resolution;
  eo.encoder_offset = config.model.parameters.o2;  // arm A's model: the encoder reads θ2 + o2 with arm A on the pivot

  estimator_ = StateEstimator(eo);
  pivot_ = 0;
  bar_ = o_.start == TaskStart::kCeiling ? 1 : 0;  // from the ceiling the pivot holds bar 1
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
  estimator_.Reset(options.start == TaskStart::kCeiling ? TwoBarPose(bar_) : model::State::Zero(), 0);
  Enter(Phase::kCalibrate, 0.0);
  estimator_.BeginStill();
}

const control::Law* Supervisor::LadderLaw() const noexcept {
  const std::size_t i = config_.ladder.regular() ? static_cast<std::size_t>(pivot_) : LadderSwing();
  return rung_laws_[std::min(i, rung_laws_.size() - 1)].get();
}

const config::Rung& Supervisor::LadderRung() const noexcept {
  return config_.rungs[config_.RungFor(LadderSwing(), pivot_)];
}

model::State Supervisor::TwoBarPose(std::size_t pivot) const noexcept {
  // The pose the design started the swing from: the same offsets (world::RungSwing).
  const world::Point rear = world::RungSwing(config_.ladder, pivot - 1).RearOffset();
  return model::TwoBarPose(PivotModel(), model::AsVector(rear));
}

model::Vector2 Supervisor::SignOf(const model::State& x) const noexcept {
  // Friction compensation from estimated velocities: within the deadband the sign is 0, so
  // estimation noise around a stop does not chatter the command by ±c_i/K.
  const auto sgn = [this](double v) { return std::abs(v) < o_.sign_deadband ? 0.0 : (v > 0.0 ? 1.0 : -1.0); };
  return model::Vector2(sgn(x[2]), sgn(x[3]));
}

model::Vector2 Supervisor::BreakawaySign(const Tick& k) const noexcept {
  // A ladder swing starts from rest: both joints within the deadband, so SignOf compensates no
  // Coulomb friction and the arm can stick (a rung whose start is far from the law's centre
  // needs a breakaway). The sign is then the direction each joint is about to move: that of its
  // acceleration under the law's command without friction compensation.
  const double voltage = k.ladder->Voltage(k.x, model::Vector2::Zero());
  const model::Vector2 a = model::ForwardDynamics(PivotModel(), k.x, voltage, model::Vector2::Zero());
  const auto sgn = [](double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); };
  return model::Vector2(sgn(a[0]), sgn(a[1]));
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

namespace {

bool Swinging(Phase phase) noexcept {
  return phase == Phase::kSwing || phase == Phase::kSwingUp || phase == Phase::kClosing || phase == Phase::kKick;
}

}  // namespace

void Supervisor::ReadSensors(double t, const SensorReading& reading, bool fresh) noexcept {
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
    if (reading.status & protocol::kStatusStopping) {
      SafeStop("the robot was stopped (its drive is disabled)", Outcome::kSafeStop, t);
    } else if (reading.status != 0) {
      SafeStop("the robot reports a fault", Outcome::kSafeStop, t);
    }
    // Readings back after a silence: if their stamps are further apart than the watchdog, the
    // link was lost in the robot's own time, however the arrivals happened to fall.
    if (estimator_.last_interval() > watchdog_ + 1e-9) {
      SafeStop("lost link: the readings' stamps show a gap longer than the watchdog time", Outcome::kSafeStop, t);
    }
  } else {
    estimator_.Predict(predicted_elbow_accel_);
    // The watchdog in the task's time, which a real-time loop keeps with the wall clock: no
    // fresh reading for `watchdog` seconds (to within 1 ns of tick rounding) is a lost link.
    if (t - last_fresh_ >= watchdog_ - 1e-9 && phase_ != Phase::kDone) {
      SafeStop(frozen_ ? "the sensors are frozen (identical readings) beyond the watchdog time"
                       : "lost link: no fresh sensor reading within the watchdog time",
               Outcome::kSafeStop, t);
    }
  }
}

void Supervisor::MonitorSafety(const Tick& k) noexcept {
  const model::Limits& limits = config_.model.limits;
  const bool moving = Swinging(phase_);
  // A ladder swing past its arrival time π/ω without a capture has missed the bar, whichever
  // check then stops it.
  const bool overdue = phase_ == Phase::kSwing && k.elapsed > M_PI / k.rung_omega;
  if (!k.x.allFinite()) {
    SafeStop("the state estimate is not finite", Outcome::kSafeStop, k.t);
  } else if (moving && std::abs(k.x[1]) > limits.theta2) {
    SafeStop(overdue ? "missed the bar: past the arrival time, theta2 beyond its limit" : "theta2 beyond its limit",
             overdue ? Outcome::kMissedBar : Outcome::kSafeStop, k.t);
  } else if (moving && std::abs(k.x[3]) > 1.2 * limits.elbow_speed) {
    SafeStop(overdue ? "missed the bar: past the arrival time, elbow speed beyond 1.2 x its limit"
                     : "elbow speed beyond 1.2 x its limit",
             overdue ? Outcome::kMissedBar : Outcome::kSafeStop, k.t);
  }
}

double Supervisor::OnCalibrate(const Tick& k, StepReport& report) noexcept {
  if (!k.Lasted(o_.calibration_time)) return 0.0;
  estimator_.Rezero(o_.start == TaskStart::kCeiling ? TwoBarPose(bar_) : model::State::Zero());
  if (o_.start == TaskStart::kCeiling) {
    grippers_open_[k.free_arm] = true;
    Enter(Phase::kRelease, k.t);
    report.event = TaskEvent::kOpenRearGripper;
  } else {
    Enter(Phase::kKick, k.t);
    report.event = TaskEvent::kKick;
  }
  return 0.0;
}

double Supervisor::OnRelease(const Tick& k, StepReport& report) noexcept {
  if (!k.Lasted(config_.gripper_open_lead)) return 0.0;
  Enter(Phase::kSwing, k.t);
  report.event = TaskEvent::kLadderLawOn;
  return k.ladder->Voltage(k.x, k.sign);
}

double Supervisor::OnKick(const Tick& k, StepReport& report) noexcept {
  if (k.Lasted(kick_.duration)) {
    Enter(Phase::kSwingUp, k.t);
    report.event = TaskEvent::kSwingUpLawOn;
  }
  return kick_.voltage;
}

double Supervisor::OnSwing(const Tick& k, StepReport& report) noexcept {
  const bool swingup = phase_ == Phase::kSwingUp;
  const double voltage = (swingup ? *swingup_law_ : *k.ladder).Voltage(k.x, k.sign);
  if (k.closing_distance <= config_.capture_tolerance && k.gripper_speed > config_.capture_max_speed) {
    // The one capture-speed check (docs/conventions.md, "The capture speed"): a faster arrival
    // is not caught, so the gripper is not closed on it.
    SafeStop("the gripper arrived faster than it catches (capture.max_speed)", Outcome::kMissedBar, k.t);
  } else if (k.closing_distance <= config_.capture_tolerance) {
    grippers_open_[k.free_arm] = false;
    Enter(Phase::kClosing, k.t);
    report.event = TaskEvent::kCaptureCloseGripper;
  } else if (swingup ? k.elapsed > o_.swingup_horizon : k.elapsed > 1.5 * M_PI / k.rung_omega + 0.5) {
    SafeStop(swingup ? "the swing-up did not reach the bar within its horizon" : "the swing did not reach the bar (timeout)",
             Outcome::kMissedBar, k.t);
  }
  return voltage;
}

double Supervisor::OnClosing(const Tick& k, const SensorReading& reading, StepReport& report) noexcept {
  const double voltage = (k.in_swingup ? *swingup_law_ : *k.ladder).Voltage(k.x, k.sign);
  if (reading.gripper_closed[k.free_arm]) {
    Enter(Phase::kSettle, k.t);
    estimator_.BeginStill();
    report.event = TaskEvent::kGrasped;
  } else if (k.elapsed > o_.close_timeout) {
    SafeStop("the gripper closed on no bar", Outcome::kMissedBar, k.t);
  }
  return voltage;
}

double Supervisor::OnSettle(const Tick& k, StepReport& report) noexcept {
  if (!k.Lasted(o_.settle_time)) return 0.0;
  // The arm that caught is the new pivot, on the bar ahead; the old pivot, now behind, is the free hand.
  pivot_ = k.free_arm;
  ++bar_;
  estimator_.SetPivot(pivot_);
  estimator_.Rezero(TwoBarPose(bar_));
  if (k.in_swingup) {
    swingup_done_ = true;
  } else {
    ++rungs_completed_;
  }
  report.event = TaskEvent::kSwapArms;
  if (rungs_completed_ >= o_.rungs) {
    outcome_ = Outcome::kCompleted;
    reason_ = "all rungs completed";
    Enter(Phase::kDone, k.t);
  } else {
    grippers_open_[1 - pivot_] = true;
    Enter(Phase::kRelease, k.t);
  }
  return 0.0;
}

Command Supervisor::Finish(const Tick& k, double voltage, const SensorReading& reading, StepReport& report) noexcept {
  const model::Limits& limits = config_.model.limits;
  if (!std::isfinite(voltage)) {
    voltage = 0.0;
    SafeStop("the law produced a non-finite voltage", Outcome::kSafeStop, k.t);
  }
  if (phase_ == Phase::kSafeStop || phase_ == Phase::kDone) voltage = 0.0;
  // The drive's torque–speed line, as the plant's actuator applies it (Limits::Available).
  voltage = std::clamp(voltage, -limits.Available(-1.0, k.x[3]), limits.Available(1.0, k.x[3]));
  peak_voltage_ = std::max(peak_voltage_, std::abs(voltage));

  // The elbow acceleration the controller's model expects under this command, for the next
  // estimator update (zero while both hands hold: the arm cannot move).
  predicted_elbow_accel_ =
      Swinging(phase_) ? model::ForwardDynamics(PivotModel(), k.x, voltage, k.sign)[1] : 0.0;
  if (!std::isfinite(predicted_elbow_accel_)) predicted_elbow_accel_ = 0.0;

  Command c;
  c.sequence = ++sequence_;
  c.echoed_sensor = reading.sequence;
  c.voltage = voltage;
  c.gripper_open[0] = grippers_open_[0];
  c.gripper_open[1] = grippers_open_[1];
  c.enable = phase_ != Phase::kSafeStop && phase_ != Phase::kDone;
  report.phase = phase_;
  report.estimate = k.x;
  report.pivot_arm = pivot_;
  const world::Point pivot = config_.ladder.Bar(bar_), target = config_.ladder.Bar(bar_ + 1);
  report.pivot_x = pivot.x;
  report.pivot_y = pivot.y;
  report.target_x = target.x;
  report.target_y = target.y;
  return c;
}

Command Supervisor::Step(double t, const SensorReading& reading, bool fresh, StepReport& report) noexcept {
  report.event = TaskEvent::kNone;
  ReadSensors(t, reading, fresh);

  Tick k;
  k.t = t;
  k.elapsed = t - phase_start_;
  k.x = estimator_.estimate();
  k.sign = SignOf(k.x);
  k.ladder = LadderLaw();
  k.rung_omega = LadderRung().omega;
  k.free_arm = 1 - pivot_;
  k.in_swingup = o_.start == TaskStart::kHanging && !swingup_done_;
  if ((phase_ == Phase::kRelease || phase_ == Phase::kSwing) && k.sign.isZero()) k.sign = BreakawaySign(k);
  MonitorSafety(k);
  // Capture: the estimated gripper, moved on by its estimated velocity over the gripper's
  // closing time, within the capture tolerance of the bar ahead (its offset from the pivot).
  const model::Vector2 target = model::AsVector(world::SwingFrom(config_.ladder, bar_).TargetOffset());
  const model::Vector2 gripper = model::GripperPosition(PivotModel(), k.x.head<2>());
  const model::Vector2 velocity = model::GripperVelocity(PivotModel(), k.x);
  report.gripper_distance = (gripper - target).norm();
  report.gripper_speed = k.gripper_speed = velocity.norm();
  k.closing_distance = (gripper + o_.gripper_close_time * velocity - target).norm();

  double voltage = 0.0;
  switch (phase_) {
    case Phase::kCalibrate: voltage = OnCalibrate(k, report); break;
    case Phase::kRelease: voltage = OnRelease(k, report); break;
    case Phase::kKick: voltage = OnKick(k, report); break;
    case Phase::kSwing:
    case Phase::kSwingUp: voltage = OnSwing(k, report); break;
    case Phase::kClosing: voltage = OnClosing(k, reading, report); break;
    case Phase::kSettle: voltage = OnSettle(k, report); break;
    case Phase::kDone:
    case Phase::kSafeStop: break;
  }
  return Finish(k, voltage, reading, report);
}

}  // namespace brachio::runtime
