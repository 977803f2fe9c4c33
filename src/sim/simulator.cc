#include "brachio/sim/simulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "brachio/common/error.h"
#include "brachio/sim/friction.h"
#include "brachio/sim/hybrid_system.h"

namespace brachio::sim {

const char* EventKindName(EventKind kind) noexcept {
  switch (kind) {
    case EventKind::kCapture: return "capture";
    case EventKind::kClosestApproach: return "closest_approach";
    case EventKind::kStick: return "stick";
    case EventKind::kSlip: return "slip";
    case EventKind::kJointLimit: return "joint_limit";
  }
  return "unknown";
}

const char* SimulationStatusName(SimulationStatus status) noexcept {
  switch (status) {
    case SimulationStatus::kCompleted: return "completed";
    case SimulationStatus::kCaptured: return "captured";
    case SimulationStatus::kJointLimit: return "joint_limit";
    case SimulationStatus::kIntegratorFailure: return "integrator_failure";
    case SimulationStatus::kEventLimit: return "event_limit";
  }
  return "unknown";
}

const Event* SimulationResult::FirstCapture() const noexcept {
  for (const Event& e : events) {
    if (e.kind == EventKind::kCapture) return &e;
  }
  return nullptr;
}

State ApplyElbowImpulse(const model::Parameters& p, const State& x, double theta_dot) noexcept {
  const model::Matrix2 n = model::InverseMassMatrix(p, x[1]);
  const double gain = n(0, 1) + 0.5 * n(1, 1);  // θ̇ per unit elbow impulse, eq. (6)
  const double impulse = (theta_dot - model::PolarRate(x)) / gain;
  State out = x;
  out[2] += impulse * n(0, 1);
  out[3] += impulse * n(1, 1);
  return out;
}

namespace {

using internal::HybridSystem;
using internal::kGuardsPerBar;
using internal::kJointGuards;
using internal::kLimitGuards;
using internal::kStateSize;

void ValidateOptions(const SimulationOptions& o) {
  if (!(o.t_final > 0.0) || !std::isfinite(o.t_final)) {
    throw InputError("--duration", "", fmt::format("must be > 0 s, got {}", FormatNumber(o.t_final)));
  }
  if (!(o.integrator.rtol > 0.0) || !(o.integrator.atol > 0.0)) {
    throw InputError("--rtol/--atol", "", "tolerances must be > 0");
  }
  if (!(o.output_rate >= 0.0) || !std::isfinite(o.output_rate)) {
    throw InputError("--output-rate", "", fmt::format("must be >= 0 Hz, got {}", FormatNumber(o.output_rate)));
  }
  if (!(o.capture_tolerance > 0.0)) {
    throw InputError("--tolerance", "",
                     fmt::format("must be > 0 m, got {}", FormatNumber(o.capture_tolerance)));
  }
  if (!(o.theta2_limit >= 0.0)) throw InputError("theta2_limit", "", "must be >= 0 rad");
  if (o.t_final * o.output_rate > 1e7) {
    throw InputError("--output-rate", "", fmt::format("{} s at {} Hz is more than 1e7 samples; lower the rate or the duration",
                                                       FormatNumber(o.t_final), FormatNumber(o.output_rate)));
  }
  if (o.max_steps < 1) throw InputError("max_steps", "", "must be >= 1");
}

}  // namespace

SimulationResult Simulate(const model::Parameters& plant, const control::VoltageSource& source,
                          const State& x0, const SimulationOptions& options) {
  ValidateOptions(options);
  const auto wall_start = std::chrono::steady_clock::now();
  SimulationResult result;
  const std::array<bool, 2> relevant = FrictionRelevantJoints(plant, source);
  HybridSystem system(plant, source, options, relevant);
  const int n_bars = static_cast<int>(options.bars.size());
  const int n_guards = kJointGuards + kLimitGuards + kGuardsPerBar * n_bars;

  double y[kStateSize] = {x0[0], x0[1], x0[2], x0[3], 0.0, 0.0};
  auto state_of = [](const double* v) { return State(v[0], v[1], v[2], v[3]); };

  // Initial mode: joints at rest are undecided; the others slip with sgn q̇.
  {
    FrictionMode initial;
    std::array<bool, 2> undecided{{false, false}};
    for (int i = 0; i < 2; ++i) {
      initial.sign[i] = relevant[i] ? (x0[2 + i] > 0.0 ? 1.0 : (x0[2 + i] < 0.0 ? -1.0 : 0.0)) : 0.0;
      undecided[i] = relevant[i] && x0[2 + i] == 0.0;
    }
    const ModeResolution r = ResolveMode(plant, source, 0.0, x0, relevant, initial, undecided, {{false, false}});
    system.mode = r.mode;
    if (!r.consistent) ++result.stats.inconsistent_modes;
  }

  auto voltage_at = [&](double t, const double* v) {
    return source.Voltage(t, state_of(v), system.mode.sign);
  };
  auto push_sample = [&](double t, const double* v) {
    Sample s;
    s.t = t;
    s.x = state_of(v);
    s.voltage = voltage_at(t, v);
    result.trajectory.push_back(s);
    result.peak_voltage = std::max(result.peak_voltage, std::abs(s.voltage));
    result.peak_elbow_speed = std::max(result.peak_elbow_speed, std::abs(v[3]));
  };
  auto distance_to = [&](int b, const double* v) {
    return (model::GripperPosition(plant, Vector2(v[0], v[1])) - options.bars[static_cast<std::size_t>(b)]).norm();
  };

  result.closest_approach.resize(static_cast<std::size_t>(n_bars));
  result.closest_approach_time.assign(static_cast<std::size_t>(n_bars), 0.0);
  for (int b = 0; b < n_bars; ++b) result.closest_approach[static_cast<std::size_t>(b)] = distance_to(b, y);

  std::unique_ptr<CvodesIntegrator> integrator;
  try {
    integrator = std::make_unique<CvodesIntegrator>(kStateSize, n_guards, system, options.integrator);
    integrator->Reset(0.0, y);
    if (options.sensitivity_parameter) {
      const double s0[kStateSize] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};  // x0 does not depend on p
      integrator->EnableSensitivity(options.sensitivity_parameter, options.sensitivity_scale, s0);
      result.sensitivity_valid = true;
    }
  } catch (const std::runtime_error& e) {
    result.status = SimulationStatus::kIntegratorFailure;
    result.message = e.what();
    return result;
  }

  const double sample_period = options.output_rate > 0.0 ? 1.0 / options.output_rate : 0.0;
  result.trajectory.reserve(static_cast<std::size_t>(options.t_final * options.output_rate) + 2);
  long next_sample = 1;
  push_sample(0.0, y);

  double t = 0.0;
  double last_reset_time = 0.0;
  int resets_at_same_time = 0;
  std::vector<int> flags(static_cast<std::size_t>(n_guards), 0);
  double y_new[kStateSize];
  double y_dense[kStateSize];
  bool running = true;

  while (running) {
    const double t_stop = std::min(options.t_final, source.NextBreakpoint(t));
    double t_new = t;
    const StepOutcome outcome = integrator->Step(t_stop, &t_new, y_new);
    if (outcome == StepOutcome::kFailure) {
      result.status = SimulationStatus::kIntegratorFailure;
      result.message = fmt::format("integrator failed at t = {} s: {}", t_new, integrator->LastError());
      std::copy(y_new, y_new + kStateSize, y);
      t = t_new;
      break;
    }
    // Trajectory samples inside the step come from the dense output.
    while (sample_period > 0.0) {
      const double ts = static_cast<double>(next_sample) * sample_period;
      if (ts >= options.t_final || ts > t_new) break;
      if (ts == t_new) {
        push_sample(ts, y_new);
      } else if (integrator->Interpolate(ts, y_dense)) {
        push_sample(ts, y_dense);
      }
      ++next_sample;
    }
    result.peak_voltage = std::max(result.peak_voltage, std::abs(voltage_at(t_new, y_new)));
    result.peak_elbow_speed = std::max(result.peak_elbow_speed, std::abs(y_new[3]));
    t = t_new;
    std::copy(y_new, y_new + kStateSize, y);

    bool reset = false;
    std::array<bool, 2> undecided{{false, false}};
    std::array<bool, 2> no_stick{{false, false}};
    if (outcome == StepOutcome::kRoot) {
      integrator->RootsFound(flags.data());
      const State x = state_of(y);
      const Vector2 p_dot = model::GripperVelocity(plant, x);
      for (int i = 0; i < 2; ++i) {
        if (!flags[2 * i] && !flags[2 * i + 1]) continue;
        undecided[i] = true;
        no_stick[i] = system.mode.stuck[i];  // a stuck joint fired: it left the cone
        y[2 + i] = 0.0;                      // the velocity is zero at this event
        reset = true;
      }
      for (int side = 0; side < 2; ++side) {
        if (!flags[kJointGuards + side]) continue;
        Event e;
        e.kind = EventKind::kJointLimit;
        e.t = t;
        e.index = 1;
        e.state = x;
        e.direction = side == 0 ? 1.0 : -1.0;
        e.gripper_velocity = p_dot;
        result.events.push_back(e);
        if (options.stop_at_joint_limit) {
          result.status = SimulationStatus::kJointLimit;
          result.message = fmt::format("theta2 reached its limit {} rad at t = {} s",
                                       e.direction * options.theta2_limit, t);
          running = false;
        }
      }
      for (int b = 0; b < n_bars; ++b) {
        const int base = kJointGuards + kLimitGuards + kGuardsPerBar * b;
        const auto bi = static_cast<std::size_t>(b);
        if (flags[base + 1]) {
          Event e;
          e.kind = EventKind::kClosestApproach;
          e.t = t;
          e.index = b;
          e.distance = distance_to(b, y);
          e.gripper_velocity = p_dot;
          e.state = x;
          result.events.push_back(e);
          if (e.distance < result.closest_approach[bi]) {
            result.closest_approach[bi] = e.distance;
            result.closest_approach_time[bi] = t;
          }
        }
        if (flags[base]) {
          Event e;
          e.kind = EventKind::kCapture;
          e.t = t;
          e.index = b;
          e.distance = distance_to(b, y);
          e.gripper_velocity = p_dot;
          e.state = x;
          result.events.push_back(e);
          if (e.distance < result.closest_approach[bi]) {
            result.closest_approach[bi] = e.distance;
            result.closest_approach_time[bi] = t;
          }
          if (options.stop_at_capture && running) {
            result.status = SimulationStatus::kCaptured;
            result.message = fmt::format("captured bar {} at t = {} s", b, t);
            running = false;
          }
        }
      }
    } else if (outcome == StepOutcome::kStopTime) {
      if (t >= options.t_final) {
        result.status = SimulationStatus::kCompleted;
        running = false;
      } else {
        // A breakpoint of the voltage source: the input may jump, so restart the integrator
        // and re-decide any stuck joint (its cone test depends on the voltage).
        reset = true;
        for (int i = 0; i < 2; ++i) undecided[i] = system.mode.stuck[i];
      }
    }

    if (reset && running) {
      const FrictionMode before = system.mode;
      double s_before[kStateSize] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
      double f_before[kStateSize] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
      const bool track = result.sensitivity_valid && integrator->Sensitivity(s_before);
      if (options.sensitivity_parameter && !track) result.sensitivity_valid = false;
      if (track) system.Rhs(t, y, f_before);
      if (undecided[0] || undecided[1]) {
        const ModeResolution r = ResolveMode(plant, source, t, state_of(y), relevant, before, undecided, no_stick);
        if (!r.consistent) ++result.stats.inconsistent_modes;
        system.mode = r.mode;
        for (int i = 0; i < 2; ++i) {
          if (system.mode.stuck[i]) y[2 + i] = 0.0;
          if (system.mode.stuck[i] == before.stuck[i] && system.mode.sign[i] == before.sign[i]) continue;
          Event e;
          e.kind = system.mode.stuck[i] ? EventKind::kStick : EventKind::kSlip;
          e.t = t;
          e.index = i;
          e.state = state_of(y);
          e.direction = system.mode.sign[i];
          e.gripper_velocity = model::GripperVelocity(plant, e.state);
          result.events.push_back(e);
        }
      }
      resets_at_same_time = (t - last_reset_time <= 1e-12 * std::max(1.0, t)) ? resets_at_same_time + 1 : 0;
      last_reset_time = t;
      if (resets_at_same_time > 50) {
        result.status = SimulationStatus::kEventLimit;
        result.message = fmt::format("friction modes chatter at t = {} s (over 50 mode changes at one instant)", t);
        break;
      }
      integrator->Reset(t, y);
      ++result.stats.resets;
      if (track) {
        // Saltation across the mode change: state continuous, right-hand side jumps.
        double f_after[kStateSize];
        system.Rhs(t, y, f_after);
        double s_after[kStateSize];
        std::copy(s_before, s_before + kStateSize, s_after);
        for (int i = 0; i < 2; ++i) {
          if (!undecided[i]) continue;
          if (before.stuck[i] || system.mode.stuck[i]) {
            result.sensitivity_valid = false;  // constrained motion: not handled
            continue;
          }
          const double rate = f_before[2 + i];
          if (rate == 0.0) {
            result.sensitivity_valid = false;
            continue;
          }
          const double event_time_sensitivity = -s_before[2 + i] / rate;
          for (int k = 0; k < kStateSize; ++k) s_after[k] += (f_before[k] - f_after[k]) * event_time_sensitivity;
        }
        integrator->ResetSensitivity(s_after);
      } else if (options.sensitivity_parameter) {
        const double zero[kStateSize] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        integrator->ResetSensitivity(zero);
      }
    }
    if (integrator->Steps() > options.max_steps) {
      result.status = SimulationStatus::kIntegratorFailure;
      result.message = fmt::format("step budget of {} steps exhausted at t = {} s", options.max_steps, t);
      break;
    }
    if (static_cast<long>(result.events.size()) > options.max_events) {
      result.status = SimulationStatus::kEventLimit;
      result.message = fmt::format("more than {} events by t = {} s", options.max_events, t);
      break;
    }
  }

  if (result.trajectory.empty() || result.trajectory.back().t != t) push_sample(t, y);
  result.t_end = t;
  result.final_state = state_of(y);
  result.actuator_work = y[4];
  result.friction_loss = y[5];
  for (int b = 0; b < n_bars; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    const double d = distance_to(b, y);
    if (d < result.closest_approach[bi]) {
      result.closest_approach[bi] = d;
      result.closest_approach_time[bi] = t;
    }
  }
  if (result.sensitivity_valid) {
    double s_end[kStateSize];
    if (integrator->Sensitivity(s_end)) {
      result.final_sensitivity = state_of(s_end);
    } else {
      result.sensitivity_valid = false;
    }
  }
  result.stats.steps = integrator->Steps();
  result.stats.failures = integrator->Failures();
  result.stats.rhs_evaluations = system.rhs_evaluations;
  result.stats.guard_evaluations = system.guard_evaluations;
  result.stats.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (result.status == SimulationStatus::kCompleted) result.message = "reached the end time";
  return result;
}

}  // namespace brachio::sim
