// The integration methods compared on the same rollout at the same tolerances: wall time
// (median of repeated runs), steps, right-hand sides, and the error against a reference run
// at rtol = atol = 1e-13 (the final state's largest component, and the largest event-time
// difference over the events both runs have). The rollout is BM_SwingUp15s's, from
// swingup_rollout.h.
//
//   build/bench/brachio_bench_methods [REPEATS]     (default 21)
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <vector>

#include "swingup_rollout.h"

int main(int argc, char** argv) {
  using namespace brachio;
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 21;
  bench::SwingUpRollout rollout;
  sim::SimulationOptions& o = rollout.options;
  o.integrator.method = sim::OdeMethod::kAdams;
  o.integrator.rtol = o.integrator.atol = 1e-13;
  const sim::SimulationResult reference = rollout.Run();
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
        r = rollout.Run();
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
