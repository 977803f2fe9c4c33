// The integration methods compared on the same rollout at the same tolerances: wall time
// (median of repeated runs), steps, right-hand sides, and the error against a reference run
// at rtol = atol = 1e-13 (the final state's largest component, and the largest event-time
// difference over the events both runs have). The rollout is the 15 s swing-up of
// BM_SwingUp15s (swingup-tuned, K_e 0.47, R 1.1, kick θ̇ = 1 rad/s, both neighbouring bars
// watched, no early stop), whose stick-slip friction makes ~33 restarts.
//
//   build/bench/brachio_bench_methods [REPEATS]     (default 21)
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <vector>

#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"

int main(int argc, char** argv) {
  using namespace brachio;
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 21;
  const auto model = model::LoadModel("swingup-tuned");
  const control::LawVoltage source(
      control::TargetDynamicsLaw(model.parameters, control::TargetDynamics::SwingUp(3.36, 0.47, 1.1)));
  sim::SimulationOptions o;
  o.t_final = 15.0;
  o.bars = {{0.6, 0.0}, {-0.6, 0.0}};
  o.stop_at_capture = false;
  o.stop_at_joint_limit = false;
  o.output_rate = 0.0;
  const model::State x0 = sim::ApplyElbowImpulse(model.parameters, model::State::Zero(), 1.0);
  o.integrator.method = sim::OdeMethod::kAdams;
  o.integrator.rtol = o.integrator.atol = 1e-13;
  const sim::SimulationResult reference = sim::Simulate(model.parameters, source, x0, o);
  fmt::print("15 s swing-up rollout; reference: adams at 1e-13, {} steps, {} events\n", reference.stats.steps,
             reference.events.size());
  fmt::print("{:<18} {:>6} {:>9} {:>6} {:>7} {:>7} {:>11} {:>11}\n", "method", "tol", "median", "steps", "rhs",
             "resets", "final err", "event dt");
  for (const sim::OdeMethod method : {sim::OdeMethod::kDopri5, sim::OdeMethod::kAdams, sim::OdeMethod::kArkodeDopri5,
                                      sim::OdeMethod::kArkodeVerner65, sim::OdeMethod::kArkodeFehlberg78}) {
    for (const double tol : {1e-7, 1e-8, 1e-9, 1e-10}) {
      o.integrator.method = method;
      o.integrator.rtol = o.integrator.atol = tol;
      std::vector<double> ms;
      sim::SimulationResult r;
      for (int i = 0; i < repeats; ++i) {
        const auto start = std::chrono::steady_clock::now();
        r = sim::Simulate(model.parameters, source, x0, o);
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      }
      std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
      const double final_error = (r.final_state - reference.final_state).cwiseAbs().maxCoeff();
      double event_error = 0.0;
      const std::size_t common = std::min(r.events.size(), reference.events.size());
      for (std::size_t k = 0; k < common; ++k) event_error = std::max(event_error, std::abs(r.events[k].t - reference.events[k].t));
      fmt::print("{:<18} {:>6.0e} {:>6.2f} ms {:>6} {:>7} {:>7} {:>11.2e} {:>11.2e}{}\n", sim::OdeMethodName(method), tol,
                 ms[ms.size() / 2], r.stats.steps, r.stats.rhs_evaluations, r.stats.resets, final_error, event_error,
                 r.events.size() == reference.events.size() ? "" : fmt::format("  ({} events)", r.events.size()));
    }
  }
}
