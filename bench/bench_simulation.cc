// Benchmarks of the simulation hot path: the right-hand side, the control law, and whole
// closed-loop runs. Run: ./build/bench/brachio_bench (Release build). Report medians:
//   ./build/bench/brachio_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <sstream>

#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/report.h"
#include "brachio/sim/simulator.h"
#include "sim/hybrid_system_internal.h"
#include "swingup_rollout.h"

namespace {

using brachio::control::LawVoltage;
using brachio::control::TargetDynamics;
using brachio::control::TargetDynamicsLaw;
using brachio::model::State;

constexpr double kOmega = 3.36;  // the paper's ω for 0.6 m

void BM_ForwardDynamics(benchmark::State& state) {
  const auto p = brachio::model::LoadModel("table1").parameters;
  State x(-0.6, -1.8, 0.7, 2.1);
  const brachio::model::Vector2 s(1.0, 1.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(brachio::model::ForwardDynamics(p, x, 1.3, s));
  }
}
BENCHMARK(BM_ForwardDynamics);

void BM_SwingUpLawVoltage(benchmark::State& state) {
  const auto p = brachio::model::LoadModel("swingup-tuned").parameters;
  const TargetDynamicsLaw law(p, TargetDynamics::SwingUp(kOmega, 0.47, 1.1));
  State x(-0.6, -1.8, 0.7, 2.1);
  const brachio::model::Vector2 s(1.0, 1.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(law.Voltage(x, s));
  }
}
BENCHMARK(BM_SwingUpLawVoltage);

// The full right-hand side CVODES calls: law voltage + dynamics + energy accounts.
void BM_RightHandSide(benchmark::State& state) {
  const auto p = brachio::model::LoadModel("swingup-tuned").parameters;
  const LawVoltage source(TargetDynamicsLaw(p, TargetDynamics::SwingUp(kOmega, 0.47, 1.1)));
  brachio::sim::SimulationOptions options;
  options.bars = {{0.6, 0.0}, {-0.6, 0.0}};
  brachio::sim::internal::HybridSystem system(p, source, options, {{true, true}});
  system.mode.sign = brachio::model::Vector2(1.0, 1.0);
  double y[6] = {-0.6, -1.8, 0.7, 2.1, 0.0, 0.0};
  double ydot[6];
  for (auto _ : state) {
    benchmark::DoNotOptimize(y);
    system.Rhs(0.1, y, ydot);
    benchmark::DoNotOptimize(ydot);
  }
}
BENCHMARK(BM_RightHandSide);

// The 15 s closed-loop swing-up of swingup_rollout.h at an output rate (range 0) and with a
// method (range 1). Reports simulated seconds per wall second.
void BM_SwingUp15s(benchmark::State& state) {
  brachio::bench::SwingUpRollout rollout;
  rollout.options.output_rate = static_cast<double>(state.range(0));
  rollout.options.integrator.method = static_cast<brachio::sim::OdeMethod>(state.range(1));
  state.SetLabel(brachio::sim::OdeMethodName(rollout.options.integrator.method));
  brachio::sim::SimulationStatistics stats;
  for (auto _ : state) {
    const auto result = rollout.Run();
    stats = result.stats;
    benchmark::DoNotOptimize(result.final_state);
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(15.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["steps"] = static_cast<double>(stats.steps);
  state.counters["rhs"] = static_cast<double>(stats.rhs_evaluations);
  state.counters["resets"] = static_cast<double>(stats.resets);
  state.counters["fail"] = static_cast<double>(stats.failures);
}
BENCHMARK(BM_SwingUp15s)
    ->ArgsProduct({{0, 500}, {0, 2, 3, 4, 5}})
    ->ArgNames({"output_hz", "method"})
    ->Unit(benchmark::kMillisecond);

// The same 15 s swing-up (dopri5) at an output rate (range 0), its samples going where
// `brachio simulate` sends them (range 1): 0 kept in memory (SimulationResult::trajectory), 1
// handed to a sink that drops them (simulate without -o or --plot), 2 streamed as CSV text
// (simulate -o, into memory here rather than a file).
void BM_SwingUp15sOutput(benchmark::State& state) {
  struct Dropping final : brachio::sim::SampleSink {
    void Consume(const brachio::sim::Sample*, std::size_t) override {}
  };
  brachio::bench::SwingUpRollout rollout;
  rollout.options.output_rate = static_cast<double>(state.range(0));
  const int where = static_cast<int>(state.range(1));
  state.SetLabel(where == 0 ? "in memory" : where == 1 ? "dropped" : "CSV text");
  for (auto _ : state) {
    Dropping dropping;
    std::ostringstream text;
    brachio::sim::TrajectoryCsvWriter csv(rollout.model.parameters, text, "bench");
    brachio::sim::SampleSink* sink = where == 1 ? static_cast<brachio::sim::SampleSink*>(&dropping) : &csv;
    const auto result = where == 0 ? rollout.Run()
                                   : brachio::sim::Simulate(rollout.model.parameters, rollout.source, rollout.x0,
                                                            rollout.options, *sink);
    benchmark::DoNotOptimize(result.final_state);
  }
}
BENCHMARK(BM_SwingUp15sOutput)
    ->ArgsProduct({{0, 100, 1000}, {0, 1, 2}})
    ->ArgNames({"output_hz", "to"})
    ->Unit(benchmark::kMillisecond);

// The paper's ladder swing on table1 from the 0.6 m start until capture.
void BM_LadderSwing(benchmark::State& state) {
  const auto model = brachio::model::LoadModel("table1");
  const LawVoltage source(TargetDynamicsLaw(model.parameters, TargetDynamics::Ladder(kOmega)));
  brachio::sim::SimulationOptions options;
  options.t_final = 1.5;
  options.bars = {{0.6, 0.0}};
  options.output_rate = 0.0;
  const State x0 = brachio::model::LadderStartState(model.parameters, 0.6);
  for (auto _ : state) {
    const auto result = brachio::sim::Simulate(model.parameters, source, x0, options);
    benchmark::DoNotOptimize(result.final_state);
  }
}
BENCHMARK(BM_LadderSwing)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
