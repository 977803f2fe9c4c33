#include "brachio/sim/simulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "brachio/common/error.h"
#include "brachio/sim/friction.h"
#include "hybrid_system_internal.h"

namespace brachio::sim {

const Event* SimulationResult::FirstCapture() const noexcept {
  for (const Event& e : events) {
    if (e.kind == EventKind::kCapture) return &e;
  }
  return nullptr;
}

State ApplyElbowImpulse(const model::Parameters& p, const State& x, double theta_dot) noexcept {
  const model::Matrix2 n = model::InverseMassMatrix(p, x[1]);
  // θ̇ changes by (n12 + n22/2) per unit elbow impulse, eq. (6).
  const double impulse = (theta_dot - model::PolarRate(x)) / model::PolarControlGain(p, x[1]);
  State out = x;
  out[2] += impulse * n(0, 1);
  out[3] += impulse * n(1, 1);
  return out;
}

namespace internal {

std::vector<GuardSlot> MakeGuardTable(int bars) {
  std::vector<GuardSlot> table;
  for (int joint = 0; joint < 2; ++joint) {
    table.push_back({GuardKind::kJoint, joint, 0});
    table.push_back({GuardKind::kJoint, joint, 1});
  }
  table.push_back({GuardKind::kTheta2Limit, 1, 0});
  table.push_back({GuardKind::kTheta2Limit, 1, 1});
  for (int b = 0; b < bars; ++b) {
    table.push_back({GuardKind::kClosestApproach, b, 0});
    table.push_back({GuardKind::kCapture, b, 0});
  }
  return table;
}

}  // namespace internal

// Errors name the option's field; the CLI says which flag set it.
void ValidateOptions(const SimulationOptions& o) {
  const std::string source = kSimulationOptionsSource;
  if (!(o.t_final > 0.0) || !std::isfinite(o.t_final)) {
    throw InputError(source, "t_final", fmt::format("must be > 0 s, got {}", FormatNumber(o.t_final)));
  }
  if (!(o.integrator.rtol > 0.0 && o.integrator.rtol < 1.0)) {
    throw InputError(source, "rtol", fmt::format("must be in (0, 1), got {}", FormatNumber(o.integrator.rtol)));
  }
  if (!(o.integrator.atol > 0.0) || !std::isfinite(o.integrator.atol)) {
    throw InputError(source, "atol", fmt::format("must be a finite number > 0, got {}", FormatNumber(o.integrator.atol)));
  }
  if (!(o.output_rate >= 0.0) || !std::isfinite(o.output_rate)) {
    throw InputError(source, "output_rate", fmt::format("must be >= 0 Hz, got {}", FormatNumber(o.output_rate)));
  }
  if (!(o.capture_tolerance > 0.0) || !std::isfinite(o.capture_tolerance)) {
    throw InputError(source, "capture_tolerance", fmt::format("must be > 0 m, got {}", FormatNumber(o.capture_tolerance)));
  }
  if (!(o.theta2_limit >= 0.0)) throw InputError(source, "theta2_limit", "must be >= 0 rad");
  if (o.t_final * o.output_rate > kMaxSamples) {
    const double samples = o.t_final * o.output_rate;
    throw InputError(source, "output_rate",
                     fmt::format("{} s at {} Hz is {:.3g} samples ({:.3g} GB in memory), more than the limit of "
                                 "{:.3g}; lower the rate or the duration",
                                 FormatNumber(o.t_final), FormatNumber(o.output_rate), samples,
                                 samples * static_cast<double>(kSampleBytes) * 1e-9, kMaxSamples));
  }
  if (o.max_steps < 1) throw InputError(source, "max_steps", "must be >= 1");
  if (o.sensitivity_parameters.size() > static_cast<std::size_t>(Integrator::kMaxSensitivities)) {
    throw InputError(source, "sensitivity_parameters", "at most 4 sensitivities");
  }
}

namespace {

using internal::GuardKind;
using internal::GuardSlot;
using internal::HybridSystem;
using internal::kStateSize;

State StateOf(const double* v) { return State(v[0], v[1], v[2], v[3]); }

// One run of Simulate: the integrator, the hybrid mode and the result being built. Execute()
// advances step by step; each guard that fires is handled by its kind (the guard table of
// hybrid_system_internal.h), and a mode change re-initialises the integrator with the saltation
// update of the sensitivities.
class HybridRun {
 public:
  HybridRun(const model::Parameters& plant, const control::VoltageSource& source, const State& x0,
            const SimulationOptions& options, SampleSink* sink)
      : plant_(plant), source_(source), options_(options), sink_(sink), relevant_(FrictionRelevantJoints(plant, source)),
        system_(plant, source, options, relevant_), n_bars_(static_cast<int>(options.bars.size())),
        n_sensitivities_(static_cast<int>(options.sensitivity_parameters.size())),
        flags_(system_.guards().size(), 0) {
    y_[0] = x0[0], y_[1] = x0[1], y_[2] = x0[2], y_[3] = x0[3], y_[4] = 0.0, y_[5] = 0.0;
  }

  SimulationResult Execute() {
    const auto wall_start = std::chrono::steady_clock::now();
    if (!Start()) return std::move(result_);  // the integrator could not be set up: a status
    while (running_) Advance();
    Finish();
    result_.stats.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    return std::move(result_);
  }

 private:
  // Initial mode, closest approaches, the integrator and its sensitivities. False: setup failed.
  bool Start() {
    std::array<bool, 2> undecided{{false, false}};
    const FrictionMode initial = StartingMode(StateOf(y_), relevant_, undecided);
    const ModeResolution r = ResolveMode(plant_, source_, 0.0, StateOf(y_), relevant_, initial, undecided, {{false, false}});
    system_.mode = r.mode;
    if (!r.consistent) ++result_.stats.inconsistent_modes;

    result_.closest_approach.resize(static_cast<std::size_t>(n_bars_));
    result_.closest_approach_time.assign(static_cast<std::size_t>(n_bars_), 0.0);
    for (int b = 0; b < n_bars_; ++b) result_.closest_approach[static_cast<std::size_t>(b)] = DistanceTo(b, y_);
    if (!StartIntegrator()) return false;
    sample_period_ = options_.output_rate > 0.0 ? 1.0 / options_.output_rate : 0.0;
    // Room for the samples of a run to its end or for one batch, the smaller: a run that stops
    // early does not hold its whole duration's worth, and a longer one grows its trajectory (in
    // memory) or reuses the batch (with a sink).
    const double expected = options_.t_final * options_.output_rate + 2.0;
    const auto room = static_cast<std::size_t>(std::min(expected, static_cast<double>(kSampleBatch)));
    if (sink_) {
      batch_.reserve(room);
    } else {
      result_.trajectory.reserve(room);
    }
    result_.start_state = StateOf(y_);
    PushSample(0.0, y_);
    return true;
  }

  // The integrator for the options' method (CVODES Adams where the method carries no
  // sensitivities but they are asked for: ARKODE's), started at (0, x0) with zero sensitivities.
  // False, with the status and message set, if it cannot be set up or refuses the start.
  bool StartIntegrator() {
    try {
      integrator_ = MakeIntegrator(kStateSize, static_cast<int>(flags_.size()), system_, options_.integrator);
      if (n_sensitivities_ > 0 && !integrator_->SupportsSensitivities()) {
        IntegratorOptions adams = options_.integrator;
        adams.method = OdeMethod::kAdams;
        integrator_ = MakeIntegrator(kStateSize, static_cast<int>(flags_.size()), system_, adams);
      }
      if (!integrator_->Reset(0.0, y_)) {
        Fail(SimulationStatus::kIntegratorFailure, "integrator could not start: " + integrator_->LastError());
        return false;
      }
      if (n_sensitivities_ > 0) {
        const double zero[kStateSize * Integrator::kMaxSensitivities] = {};  // x0 does not depend on p
        integrator_->EnableSensitivities(options_.sensitivity_parameters.data(), n_sensitivities_, zero);
        result_.sensitivity_valid = true;
      }
    } catch (const std::exception& e) {
      result_.status = SimulationStatus::kIntegratorFailure;
      result_.message = e.what();
      return false;
    }
    return true;
  }

  // One integrator step, the samples inside it, and whatever the step ended on.
  void Advance() {
    const double t_stop = std::min(options_.t_final, source_.NextBreakpoint(t_));
    double t_new = t_;
    double y_new[kStateSize];
    const StepOutcome outcome = integrator_->Step(t_stop, &t_new, y_new);
    if (outcome == StepOutcome::kFailure) {
      Fail(SimulationStatus::kIntegratorFailure,
           fmt::format("integrator failed at t = {} s: {}", t_new, integrator_->LastError()));
      std::copy(y_new, y_new + kStateSize, y_);
      t_ = t_new;
      return;
    }
    SampleWithin(t_new, y_new);
    result_.peak_voltage = std::max(result_.peak_voltage, std::abs(system_.Voltage(t_new, y_new)));
    result_.peak_elbow_speed = std::max(result_.peak_elbow_speed, std::abs(y_new[3]));
    t_ = t_new;
    std::copy(y_new, y_new + kStateSize, y_);

    change_ = ModeChange{};
    if (outcome == StepOutcome::kRoot) {
      integrator_->RootsFound(flags_.data());
      const std::vector<GuardSlot>& guards = system_.guards();
      for (std::size_t k = 0; k < guards.size(); ++k) {
        if (flags_[k]) OnGuard(guards[k]);
      }
    } else if (outcome == StepOutcome::kStopTime) {
      if (t_ >= options_.t_final) {
        result_.status = SimulationStatus::kCompleted;
        running_ = false;
      } else {
        // A breakpoint of the voltage source: the input may jump, so restart the integrator
        // and re-decide any stuck joint (its cone test depends on the voltage).
        change_.reset = true;
        for (int i = 0; i < 2; ++i) change_.undecided[i] = system_.mode.stuck[i];
      }
    }
    if (change_.reset && running_) ChangeMode();
    if (!running_) return;
    if (integrator_->Steps() > options_.max_steps) {
      Fail(SimulationStatus::kIntegratorFailure,
           fmt::format("step budget of {} steps exhausted at t = {} s", options_.max_steps, t_));
    } else if (static_cast<long>(result_.events.size()) > options_.max_events) {
      Fail(SimulationStatus::kEventLimit, fmt::format("more than {} events by t = {} s", options_.max_events, t_));
    }
  }

  // The handler of one fired guard, by its kind.
  void OnGuard(const GuardSlot& guard) {
    switch (guard.kind) {
      case GuardKind::kJoint: {
        const int i = guard.index;
        if (change_.undecided[i]) return;  // its other slot fired too
        change_.undecided[i] = true;
        change_.no_stick[i] = system_.mode.stuck[i];  // a stuck joint fired: it left the cone
        y_[2 + i] = 0.0;                              // the velocity is zero at this event
        change_.reset = true;
        return;
      }
      case GuardKind::kTheta2Limit: {
        Event& e = Record(EventKind::kJointLimit, 1);
        e.direction = guard.side == 0 ? 1.0 : -1.0;
        if (options_.stop_at_joint_limit) {
          result_.status = SimulationStatus::kJointLimit;
          result_.message = fmt::format("theta2 reached its limit {} rad at t = {} s", e.direction * options_.theta2_limit, t_);
          running_ = false;
        }
        return;
      }
      case GuardKind::kClosestApproach:
        RecordApproach(Record(EventKind::kClosestApproach, guard.index));
        return;
      case GuardKind::kCapture:
        RecordApproach(Record(EventKind::kCapture, guard.index));
        if (options_.stop_at_capture && running_) {
          result_.status = SimulationStatus::kCaptured;
          result_.message = fmt::format("captured bar {} at t = {} s", guard.index, t_);
          running_ = false;
        }
        return;
    }
  }

  // An event at the current time and state (before the velocities an event zeroes).
  Event& Record(EventKind kind, int index) {
    Event e;
    e.kind = kind;
    e.t = t_;
    e.index = index;
    e.state = step_state_;
    e.gripper_velocity = model::GripperVelocity(plant_, step_state_);
    if (kind == EventKind::kCapture || kind == EventKind::kClosestApproach) e.distance = DistanceTo(index, y_);
    result_.events.push_back(e);
    return result_.events.back();
  }

  void RecordApproach(const Event& e) {
    const auto b = static_cast<std::size_t>(e.index);
    if (e.distance < result_.closest_approach[b]) {
      result_.closest_approach[b] = e.distance;
      result_.closest_approach_time[b] = e.t;
    }
  }

  // Picks the next friction mode, restarts the integrator there and carries the sensitivities
  // across with the saltation update.
  void ChangeMode() {
    const FrictionMode before = system_.mode;
    double s_before[kStateSize * Integrator::kMaxSensitivities] = {};
    double f_before[kStateSize] = {};
    const bool track = result_.sensitivity_valid && integrator_->Sensitivities(s_before);
    if (n_sensitivities_ > 0 && !track) result_.sensitivity_valid = false;
    if (track) system_.Rhs(t_, y_, f_before);
    if (change_.undecided[0] || change_.undecided[1]) {
      const ModeResolution r =
          ResolveMode(plant_, source_, t_, StateOf(y_), relevant_, before, change_.undecided, change_.no_stick);
      if (!r.consistent) ++result_.stats.inconsistent_modes;
      system_.mode = r.mode;
      for (int i = 0; i < 2; ++i) {
        if (system_.mode.stuck[i]) y_[2 + i] = 0.0;
        if (system_.mode.stuck[i] == before.stuck[i] && system_.mode.sign[i] == before.sign[i]) continue;
        Event e;
        e.kind = system_.mode.stuck[i] ? EventKind::kStick : EventKind::kSlip;
        e.t = t_;
        e.index = i;
        e.state = StateOf(y_);
        e.direction = system_.mode.sign[i];
        e.gripper_velocity = model::GripperVelocity(plant_, e.state);
        result_.events.push_back(e);
      }
    }
    resets_at_same_time_ = (t_ - last_reset_time_ <= 1e-12 * std::max(1.0, t_)) ? resets_at_same_time_ + 1 : 0;
    last_reset_time_ = t_;
    if (resets_at_same_time_ > 50) {
      Fail(SimulationStatus::kEventLimit, fmt::format("friction modes chatter at t = {} s (over 50 mode changes at one instant)", t_));
      return;
    }
    if (!integrator_->Reset(t_, y_)) {
      Fail(SimulationStatus::kIntegratorFailure,
           fmt::format("integrator could not restart at t = {} s: {}", t_, integrator_->LastError()));
      return;
    }
    ++result_.stats.resets;
    if (track) {
      // Saltation across the mode change: state continuous, right-hand side jumps.
      double f_after[kStateSize];
      system_.Rhs(t_, y_, f_after);
      double s_after[kStateSize * Integrator::kMaxSensitivities];
      std::copy(s_before, s_before + kStateSize * n_sensitivities_, s_after);
      for (int i = 0; i < 2; ++i) {
        if (!change_.undecided[i]) continue;
        const double rate = f_before[2 + i];
        if (before.stuck[i] || system_.mode.stuck[i] || rate == 0.0) {
          result_.sensitivity_valid = false;  // constrained motion: not handled
          continue;
        }
        for (int k = 0; k < n_sensitivities_; ++k) {
          double* sk = s_after + k * kStateSize;
          const double event_time_sensitivity = -s_before[k * kStateSize + 2 + i] / rate;
          for (int j = 0; j < kStateSize; ++j) sk[j] += (f_before[j] - f_after[j]) * event_time_sensitivity;
        }
      }
      RestartSensitivities(s_after);
    } else if (n_sensitivities_ > 0) {
      const double zero[kStateSize * Integrator::kMaxSensitivities] = {};
      RestartSensitivities(zero);
    }
  }

  // The sensitivities carried on from a mode change; a refusal ends the run as an integrator failure.
  void RestartSensitivities(const double* s) {
    if (integrator_->ResetSensitivities(s)) return;
    result_.sensitivity_valid = false;
    Fail(SimulationStatus::kIntegratorFailure,
         fmt::format("integrator could not restart the sensitivities at t = {} s: {}", t_, integrator_->LastError()));
  }

  // Trajectory samples inside the last step, from the dense output.
  void SampleWithin(double t_new, const double* y_new) {
    step_state_ = StateOf(y_new);
    double y_dense[kStateSize];
    while (sample_period_ > 0.0) {
      const double ts = static_cast<double>(next_sample_) * sample_period_;
      if (ts >= options_.t_final || ts > t_new) break;
      if (ts == t_new) {
        PushSample(ts, y_new);
      } else if (integrator_->Interpolate(ts, y_dense)) {
        PushSample(ts, y_dense);
      }
      ++next_sample_;
    }
  }

  void PushSample(double t, const double* v) {
    Sample s;
    s.t = t;
    last_sample_t_ = t;
    s.x = StateOf(v);
    s.voltage = system_.Voltage(t, v);
    result_.peak_voltage = std::max(result_.peak_voltage, std::abs(s.voltage));
    result_.peak_elbow_speed = std::max(result_.peak_elbow_speed, std::abs(v[3]));
    ++result_.stats.samples;
    if (!sink_) {
      result_.trajectory.push_back(s);
      return;
    }
    batch_.push_back(s);
    if (batch_.size() == kSampleBatch) FlushSamples();
  }

  // Hands the batched samples to the sink, timing it.
  void FlushSamples() {
    if (batch_.empty()) return;
    const auto start = std::chrono::steady_clock::now();
    sink_->Consume(batch_.data(), batch_.size());
    batch_.clear();
    result_.stats.output_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  double DistanceTo(int b, const double* v) const {
    return (model::GripperPosition(plant_, Vector2(v[0], v[1])) - options_.bars[static_cast<std::size_t>(b)]).norm();
  }

  void Fail(SimulationStatus status, std::string message) {
    result_.status = status;
    result_.message = std::move(message);
    running_ = false;
  }

  // The last sample, the closest approaches at the end, the sensitivities and the counters.
  void Finish() {
    if (last_sample_t_ != t_) PushSample(t_, y_);
    if (sink_) FlushSamples();
    result_.t_end = t_;
    result_.final_state = StateOf(y_);
    result_.actuator_work = y_[4];
    result_.friction_loss = y_[5];
    for (int b = 0; b < n_bars_; ++b) {
      const auto bi = static_cast<std::size_t>(b);
      const double d = DistanceTo(b, y_);
      if (d < result_.closest_approach[bi]) {
        result_.closest_approach[bi] = d;
        result_.closest_approach_time[bi] = t_;
      }
    }
    if (result_.sensitivity_valid) {
      double s_end[kStateSize * Integrator::kMaxSensitivities];
      if (integrator_->Sensitivities(s_end)) {
        for (int k = 0; k < n_sensitivities_; ++k) result_.final_sensitivity.push_back(StateOf(s_end + k * kStateSize));
      } else {
        result_.sensitivity_valid = false;
      }
    }
    result_.stats.steps = integrator_->Steps();
    result_.stats.failures = integrator_->Failures();
    result_.stats.rhs_evaluations = system_.rhs_evaluations;
    result_.stats.guard_evaluations = system_.guard_evaluations;
    if (result_.status == SimulationStatus::kCompleted) result_.message = "reached the end time";
  }

  // What the guards of one step ask for.
  struct ModeChange {
    bool reset = false;
    std::array<bool, 2> undecided{{false, false}};
    std::array<bool, 2> no_stick{{false, false}};
  };

  const model::Parameters& plant_;
  const control::VoltageSource& source_;
  const SimulationOptions& options_;
  SampleSink* const sink_;  // null: the samples are kept in result_.trajectory
  std::vector<Sample> batch_;  // the samples not yet given to the sink
  double last_sample_t_ = -1.0;
  const std::array<bool, 2> relevant_;
  HybridSystem system_;
  const int n_bars_;
  const int n_sensitivities_;
  std::vector<int> flags_;
  std::unique_ptr<Integrator> integrator_;
  SimulationResult result_;
  double y_[kStateSize];
  State step_state_ = State::Zero();  // the state the last step ended at (events record it)
  double t_ = 0.0;
  double sample_period_ = 0.0;
  long next_sample_ = 1;
  bool running_ = true;
  ModeChange change_;
  double last_reset_time_ = 0.0;
  int resets_at_same_time_ = 0;
};

}  // namespace

SimulationResult Simulate(const model::Parameters& plant, const control::VoltageSource& source,
                          const State& x0, const SimulationOptions& options) {
  ValidateOptions(options);
  return HybridRun(plant, source, x0, options, nullptr).Execute();
}

SimulationResult Simulate(const model::Parameters& plant, const control::VoltageSource& source,
                          const State& x0, const SimulationOptions& options, SampleSink& sink) {
  ValidateOptions(options);
  return HybridRun(plant, source, x0, options, &sink).Execute();
}

}  // namespace brachio::sim
