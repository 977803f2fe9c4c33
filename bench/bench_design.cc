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
  p.SetLevel(spacing);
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

#include "brachio/design/swingup.h"

namespace {

brachio::design::SwingUpProblem SwingUp() {
  const auto m = brachio::model::LoadModel("swingup-tuned");
  brachio::design::SwingUpProblem p;
  p.plant = p.controller = m.parameters;
  p.limits = m.limits;
  p.omega = 3.3353577233;  // the ladder design for 0.6 m on this model
  p.kick.speed = 0.5;
  return p;
}

// One 15 s swing-up rollout with capture events on both neighbouring bars, at rtol 1e-9. The
// design (K_e 0.2, R 1.1) never captures, so the whole horizon is integrated.
void BM_SwingUpRollout(benchmark::State& state) {
  brachio::design::SwingUpProblem p = SwingUp();
  p.ke = 0.03;
  p.energy_ratio = 0.95;
  double t_end = 0.0;
  for (auto _ : state) {
    const auto e = brachio::design::EvaluateSwingUp(p);
    t_end = e.t_end;
    benchmark::DoNotOptimize(e.min_miss);
  }
  state.counters["simulated_s"] = t_end;
}
BENCHMARK(BM_SwingUpRollout)->Unit(benchmark::kMillisecond);

// The 100 × 100 capture map over K_e 0.01–1.5, R 0.9–1.3 on range(0) threads.
void BM_CaptureMap100x100(benchmark::State& state) {
  const brachio::design::SwingUpProblem p = SwingUp();
  std::vector<double> ke, ratio;
  for (int i = 0; i < 100; ++i) {
    ke.push_back(0.01 + 1.49 * i / 99.0);
    ratio.push_back(0.9 + 0.4 * i / 99.0);
  }
  for (auto _ : state) {
    const auto map = brachio::design::EvaluateCaptureMap(p, ke, ratio, static_cast<int>(state.range(0)), nullptr);
    benchmark::DoNotOptimize(map.cells.size());
  }
}
BENCHMARK(BM_CaptureMap100x100)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
