// Benchmarks of ladder design: one cold solve (scan, pre-check, Newton, checks), one warm-started
// solve (continuation step), and the 66-spacing family 0.3–0.95 m.
#include <benchmark/benchmark.h>

#include "brachio/design/ladder.h"
#include "brachio/model/model_io.h"

namespace {

brachio::design::LadderProblem Problem(const char* model, double spacing) {
  const auto m = brachio::model::LoadModel(model);
  brachio::design::LadderProblem p;
  p.plant = p.controller = m.parameters;
  p.limits = m.limits;
  p.spacing = spacing;
  return p;
}

// Arg 0: a cold solve (outward scan from the pendulum-based estimate). Arg 1: a warm start
// from the neighbouring spacing's answer, 0.01 m away, as in a family.
void BM_LadderSolve(benchmark::State& state) {
  const auto p = Problem("table1", 0.6);
  brachio::design::LadderOptions o;
  if (state.range(0) == 1) o.omega_guess = 3.3425;
  int simulations = 0;
  for (auto _ : state) {
    const auto d = brachio::design::DesignLadder(p, o);
    simulations = d.report.simulations;
    benchmark::DoNotOptimize(d.omega);
  }
  state.counters["simulations"] = simulations;
}
BENCHMARK(BM_LadderSolve)->Arg(0)->Arg(1)->ArgName("warm")->Unit(benchmark::kMillisecond);

void BM_LadderFamily66(benchmark::State& state) {
  const auto p = Problem("table1", 0.6);
  std::vector<double> spacings;
  for (int i = 0; i < 66; ++i) spacings.push_back(0.3 + 0.01 * i);
  for (auto _ : state) {
    const auto family = brachio::design::DesignLadderFamily(p, spacings, {});
    benchmark::DoNotOptimize(family.back().omega);
  }
}
BENCHMARK(BM_LadderFamily66)->Unit(benchmark::kMillisecond);

}  // namespace
