// A synthetic log with a known answer, for tests and the notebooks (identify.h).

#include <cmath>
#include <random>

#include "brachio/control/voltage_source.h"
#include "brachio/ident/identify.h"
#include "brachio/sim/simulator.h"

namespace brachio::ident {

MotionLog SyntheticSwingLog(const model::Parameters& plant, double duration, double noise, unsigned seed) {
  MotionLog log;
  log.path = "synthetic-" + std::to_string(seed);
  log.format = "synthetic";
  log.input_unit = InputUnit::kVolt;
  std::vector<double> times, volts;
  for (double t = 0.0; t <= duration + 1e-9; t += 0.002) {
    times.push_back(t);
    volts.push_back(3.0 * std::sin(2 * M_PI * 0.7 * t) + 2.0 * std::sin(2 * M_PI * 1.9 * t + 1.0) +
                    1.0 * std::sin(2 * M_PI * 3.3 * t + 2.0));
  }
  const control::TableVoltage source(times, volts, "synthetic");
  sim::SimulationOptions o;
  o.t_final = duration;
  o.output_rate = 1000.0;
  o.stop_at_capture = false;
  o.stop_at_joint_limit = false;
  o.integrator.rtol = 1e-10;
  o.integrator.atol = 1e-11;
  const sim::SimulationResult r = sim::Simulate(plant, source, model::State::Zero(), o);
  if (!r.ok()) return log;  // empty: the caller checks
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise);
  std::uniform_int_distribution<int> skip(3, 5);
  for (std::size_t i = 0; i < r.trajectory.size(); i += static_cast<std::size_t>(skip(rng))) {
    const sim::Sample& s = r.trajectory[i];
    log.t.push_back(s.t);
    log.theta1.push_back(s.x[0] + gauss(rng));
    log.theta2.push_back(s.x[1] + gauss(rng));
    log.theta1_dot.push_back(s.x[2] + 20 * gauss(rng));
    log.theta2_dot.push_back(s.x[3] + 20 * gauss(rng));
    log.input.push_back(s.voltage);
  }
  log.segments = {{0, log.t.size()}};
  return log;
}

}  // namespace brachio::ident
