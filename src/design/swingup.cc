#include "brachio/design/swingup.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include "brachio/common/error.h"
#include "brachio/control/voltage_source.h"
#include "brachio/sim/simulator.h"

namespace brachio::design {

void ValidateSwingUp(const SwingUpProblem& p) {
  const char* source = kSwingUpProblemSource;
  model::RequireReachable(p.plant, p.spacing, source, "spacing");
  const auto positive = [&](double v, const char* field, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) throw InputError(source, field, fmt::format("{} must be > 0, got {}", what, FormatNumber(v)));
  };
  positive(p.omega, "omega", "omega (rad/s)");
  positive(p.ke, "ke", "K_e");
  positive(p.energy_ratio, "energy_ratio", "R");
  if (!(p.tolerance > 0.0 && p.tolerance <= 0.2)) {
    throw InputError(source, "tolerance", fmt::format("{} m: expected a capture tolerance in (0, 0.2] m", FormatNumber(p.tolerance)));
  }
  if (!(p.horizon > 0.0 && p.horizon <= 600.0)) {
    throw InputError(source, "horizon", fmt::format("{} s: expected 0 < horizon <= 600 s", FormatNumber(p.horizon)));
  }
  if (!(p.limit_margin > 0.0 && p.limit_margin <= 1.0)) {
    throw InputError(source, "limit_margin", fmt::format("{}: expected 0 < margin <= 1", FormatNumber(p.limit_margin)));
  }
  if (p.kick.IsPulse()) {
    if (!std::isfinite(p.kick.voltage) || p.kick.voltage == 0.0) {
      throw InputError(source, "kick.voltage", "must be a non-zero finite voltage (its sign picks the swing direction)");
    }
    if (!(p.kick.duration < p.horizon)) throw InputError(source, "kick.duration", "must be shorter than the horizon");
  } else if (!std::isfinite(p.kick.speed) || p.kick.speed == 0.0) {
    throw InputError(source, "kick.speed", "must be a non-zero finite rate in rad/s (its sign picks the swing direction)");
  }
}

std::shared_ptr<const control::VoltageSource> SwingUpSource(const SwingUpProblem& p, double ke, double ratio,
                                                            model::State& x0) {
  std::shared_ptr<const control::VoltageSource> source = std::make_shared<control::LawVoltage>(
      control::TargetDynamicsLaw(p.controller, control::TargetDynamics::SwingUp(p.omega, ke, ratio, p.pumping)));
  x0 = model::State::Zero();
  if (p.kick.IsPulse()) return std::make_shared<control::PulseThen>(p.kick.voltage, p.kick.duration, source);
  x0 = sim::ApplyElbowImpulse(p.plant, x0, p.kick.speed);
  return source;
}

sim::SimulationResult SimulateSwingUp(const SwingUpProblem& p, double output_rate, std::vector<int>* side_of_bar) {
  model::State x0;
  const std::shared_ptr<const control::VoltageSource> source = SwingUpSource(p, p.ke, p.energy_ratio, x0);
  sim::SimulationOptions o;
  o.t_final = p.horizon;
  o.integrator.rtol = o.integrator.atol = p.rtol;
  o.output_rate = output_rate;
  o.capture_tolerance = p.tolerance;
  o.theta2_limit = p.limits.theta2;
  std::vector<int> sides;
  if (p.side != CaptureSide::kRear) {
    o.bars.emplace_back(p.spacing, 0.0);
    sides.push_back(1);
  }
  if (p.side != CaptureSide::kFront) {
    o.bars.emplace_back(-p.spacing, 0.0);
    sides.push_back(-1);
  }
  if (side_of_bar) *side_of_bar = sides;
  return sim::Simulate(p.plant, *source, x0, o);
}

SwingUpProblem SwingUpProblemFor(const model::RobotModel& robot, double spacing, double omega) {
  model::ValidateForTargetDynamics(robot.parameters, robot.source);
  SwingUpProblem p;
  p.plant = p.controller = robot.parameters;
  p.limits = robot.limits;
  p.spacing = spacing;
  p.omega = omega;
  return p;
}

SwingUpEvaluation EvaluateSwingUp(const SwingUpProblem& p) {
  SwingUpEvaluation e;
  std::vector<int> side_of_bar;
  const sim::SimulationResult r = SimulateSwingUp(p, p.output_rate, &side_of_bar);
  e.ok = r.ok();
  e.t_end = r.t_end;
  e.steps = r.stats.steps;
  e.message = r.message;
  e.min_miss = std::numeric_limits<double>::infinity();
  for (std::size_t b = 0; b < side_of_bar.size(); ++b) {
    if (r.closest_approach[b] < e.min_miss) {
      e.min_miss = r.closest_approach[b];
      e.min_miss_time = r.closest_approach_time[b];
    }
  }
  if (const sim::Event* c = r.FirstCapture()) {
    e.captured = true;
    e.capture_time = c->t;
    e.side = side_of_bar[static_cast<std::size_t>(c->index)];
    e.capture_speed = c->gripper_velocity.norm();
  }
  // Swings: turning points of θ (θ̇ changes sign) before the capture, plus the catching swing.
  int turning = 0;
  double previous = 0.0;
  for (const sim::Sample& s : r.trajectory) {
    const double rate = model::PolarRate(s.x);
    if (previous != 0.0 && rate != 0.0 && (rate > 0.0) != (previous > 0.0)) ++turning;
    if (rate != 0.0) previous = rate;
  }
  e.swings = e.captured ? turning + 1 : turning;
  e.peak_voltage = r.peak_voltage;
  e.peak_elbow_speed = r.peak_elbow_speed;
  e.voltage_exceeded = r.peak_voltage > p.limit_margin * p.limits.voltage;
  e.elbow_speed_exceeded = r.peak_elbow_speed > p.limit_margin * p.limits.elbow_speed;
  e.joint_limit_reached = r.status == sim::SimulationStatus::kJointLimit;
  e.too_fast = e.captured && e.capture_speed > p.max_capture_speed;
  e.capture_consistent = e.ok && e.captured && !e.voltage_exceeded && !e.elbow_speed_exceeded && !e.too_fast;
  return e;
}

double EstimatedRolloutSeconds(const SwingUpProblem& p) noexcept { return 4.2e-3 * p.horizon / 15.0; }

CaptureMap EvaluateCaptureMap(const SwingUpProblem& base, const std::vector<double>& ke,
                              const std::vector<double>& energy_ratio, int threads, const MapProgress& progress) {
  const auto start = std::chrono::steady_clock::now();
  CaptureMap map;
  map.ke = ke;
  map.energy_ratio = energy_ratio;
  const std::size_t total = ke.size() * energy_ratio.size();
  map.cells.resize(total);
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  auto worker = [&] {
    for (std::size_t k = next++; k < total; k = next++) {
      SwingUpProblem p = base;
      p.ke = ke[k / energy_ratio.size()];
      p.energy_ratio = energy_ratio[k % energy_ratio.size()];
      map.cells[k] = EvaluateSwingUp(p);  // each simulation owns its integrator
      const std::size_t finished = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(finished, total);
      }
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(total)));
  std::vector<std::thread> pool;
  for (int i = 1; i < n; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  map.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return map;
}

}  // namespace brachio::design
