// Benchmarks of the runtime: the supervisor's control step, and the real-time loop's jitter.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/model/model_io.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/runtime/realtime.h"
#include "brachio/sim/held_voltage_plant.h"
#include "brachio/sim/simulator.h"
#include "brachio/runtime/run.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/supervisor.h"

namespace {

brachio::config::ControllerConfig LadderConfig() {
  const auto m = brachio::model::LoadModel("table1");
  brachio::config::ControllerConfig c;
  c.model = m;
  c.ladder = brachio::world::Ladder::Regular(0.6);
  c.rungs.push_back({3.3587702432, brachio::config::RungArm::kEither});  // the ladder design for 0.6 m on table1
  c.provenance.tool = "bench";
  return c;
}

// A long ladder task in simulation (10,000 rungs over 200 bars), started over when it ends.
struct LadderTask {
  LadderTask() : config(LadderConfig()) {
    options.rungs = 10000;  // does not finish within a benchmark
    for (int i = 0; i < 200; ++i) bars.push_back({0.6 * i, 0.0});
    Restart();
  }
  void Restart() {
    robot = std::make_unique<brachio::runtime::SimulatedRobot>(config.model.parameters, bars,
                                                               brachio::runtime::StartPose::kCeiling,
                                                               brachio::runtime::SimulatedRobotOptions{});
    supervisor.Configure(config, options);
    tick = 0;
    fresh = robot->Exchange(command, reading);
  }
  brachio::runtime::Command Step() {
    brachio::runtime::StepReport report;
    return supervisor.Step(0.002 * static_cast<double>(tick++), reading, fresh, report);
  }
  bool Done() const { return supervisor.outcome() != brachio::runtime::Outcome::kRunning; }

  brachio::config::ControllerConfig config;
  brachio::runtime::SupervisorOptions options;
  std::vector<brachio::world::Point> bars;
  brachio::runtime::Supervisor supervisor;
  std::unique_ptr<brachio::runtime::SimulatedRobot> robot;
  brachio::runtime::Command command;
  brachio::runtime::SensorReading reading;
  bool fresh = false;
  long tick = 0;
};

// Supervisor::Step during swings: the robot is advanced outside the timed region.
void BM_SupervisorStep(benchmark::State& state) {
  LadderTask task;
  for (auto _ : state) {
    // Manual timing: only the step is timed (PauseTiming itself costs about a microsecond).
    const auto begin = std::chrono::steady_clock::now();
    task.command = task.Step();
    benchmark::DoNotOptimize(task.command.voltage);
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
    task.fresh = task.robot->Exchange(task.command, task.reading);
    if (task.Done()) task.Restart();
  }
}
BENCHMARK(BM_SupervisorStep)->UseManualTime();

// The runtime stack in simulation, a whole tick: Supervisor::Step and the simulated robot's
// Exchange (the plant over 2 ms with the voltage held, sensors, grippers), as `brachio run
// --robot sim` does in lock-step without a log. Ticks per second of one core.
void BM_RuntimeTickSim(benchmark::State& state) {
  LadderTask task;
  long restarts = 0;
  for (auto _ : state) {
    task.command = task.Step();
    task.fresh = task.robot->Exchange(task.command, task.reading);
    if (task.Done()) {
      state.PauseTiming();
      task.Restart();
      ++restarts;
      state.ResumeTiming();
    }
  }
  state.counters["ticks_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["rungs"] = static_cast<double>(task.supervisor.rungs_completed());
  state.counters["restarts"] = static_cast<double>(restarts);
}
BENCHMARK(BM_RuntimeTickSim);

// The plant's part of a tick, 2 ms with a held voltage, on a 1 s swing of the ladder law's
// voltages recorded beforehand: arg 0 through sim::Simulate per tick with CVODES Adams (a new
// integrator each tick: how the simulated robot ran before HeldVoltagePlant); arg 1
// HeldVoltagePlant with Adams (one integrator, re-initialised each tick); arg 2
// HeldVoltagePlant with Dopri5 (the default).
void BM_PlantTick(benchmark::State& state) {
  const auto c = LadderConfig();
  const auto& p = c.model.parameters;
  const brachio::control::LawVoltage law(brachio::control::TargetDynamicsLaw(p, brachio::control::TargetDynamics::Ladder(3.3587702432)));
  std::vector<double> volts;
  {
    brachio::model::State x = brachio::model::LadderStartState(p, 0.6);
    brachio::sim::HeldVoltagePlant plant(p, {});
    for (int k = 0; k < 500; ++k) {
      volts.push_back(law.Voltage(0.0, x, brachio::model::VelocitySign(x)));
      plant.Advance(x, volts.back(), 0.002);
    }
  }
  const int mode = static_cast<int>(state.range(0));
  brachio::sim::IntegratorOptions io;
  io.rtol = io.atol = 1e-8;
  io.method = mode == 2 ? brachio::sim::OdeMethod::kDopri5 : brachio::sim::OdeMethod::kAdams;
  brachio::sim::HeldVoltagePlant plant(p, io);
  brachio::model::State x = brachio::model::LadderStartState(p, 0.6);
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == volts.size()) {
      k = 0;
      x = brachio::model::LadderStartState(p, 0.6);
    }
    if (mode == 0) {
      const brachio::control::StepVoltage held(volts[k]);
      brachio::sim::SimulationOptions so;
      so.t_final = 0.002;
      so.output_rate = 0.0;
      so.integrator = io;
      so.stop_at_joint_limit = false;
      x = brachio::sim::Simulate(p, held, x, so).final_state;
    } else {
      plant.Advance(x, volts[k], 0.002);
    }
    ++k;
    benchmark::DoNotOptimize(x);
  }
  state.SetLabel(mode == 0 ? "Simulate per tick, adams" : mode == 1 ? "HeldVoltagePlant, adams" : "HeldVoltagePlant, dopri5");
}
BENCHMARK(BM_PlantTick)->Arg(0)->Arg(1)->Arg(2)->ArgName("way");

// The 500 Hz loop paced on CLOCK_MONOTONIC with absolute deadlines for `range(0)` seconds:
// wake-up lateness p50/p99/max in µs (the control work itself is a step and a simulated tick).
void BM_RealtimeJitter(benchmark::State& state) {
  const auto c = LadderConfig();
  for (auto _ : state) {
    brachio::runtime::SupervisorOptions so;
    so.rungs = 10000;
    brachio::runtime::Supervisor supervisor;
    supervisor.Configure(c, so);
    std::vector<brachio::world::Point> bars;
    for (int i = 0; i < 400; ++i) bars.push_back({0.6 * i, 0.0});
    brachio::runtime::SimulatedRobot robot(c.model.parameters, bars, brachio::runtime::StartPose::kCeiling, {});
    brachio::runtime::RunOptions run;
    run.realtime = true;
    run.max_time = static_cast<double>(state.range(0));
    const auto r = brachio::runtime::RunTask(supervisor, c, robot, run);
    state.counters["jitter_p50_us"] = r.jitter_p50_us;
    state.counters["jitter_p99_us"] = r.jitter_p99_us;
    state.counters["jitter_max_us"] = r.jitter_max_us;
    state.counters["overruns"] = static_cast<double>(r.overruns);
    state.counters["ticks"] = static_cast<double>(r.ticks);
    state.counters["sched_fifo"] = r.realtime_scheduling ? 1 : 0;
  }
}
BENCHMARK(BM_RealtimeJitter)->Arg(60)->ArgName("seconds")->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

// The same deadlines with no work at all: what the machine itself allows (its wake-up latency,
// the hypervisor's preemptions), the floor under BM_RealtimeJitter's figures.
void BM_DeadlineLoopAlone(benchmark::State& state) {
  for (auto _ : state) {
    brachio::runtime::RealtimeOptions options;
    options.spin = 1e-6 * static_cast<double>(state.range(1));
    options.keep_cpus_awake = state.range(2) != 0;
    const brachio::runtime::RealtimeSetup setup = brachio::runtime::PrepareRealtime(options);
    const double period = 0.002;
    const long n = static_cast<long>(static_cast<double>(state.range(0)) / period);
    std::vector<double> lateness;
    lateness.reserve(static_cast<std::size_t>(n));
    long overruns = 0;
    const double start = brachio::runtime::MonotonicNow();
    for (long k = 0; k < n; ++k) {
      const double deadline = start + static_cast<double>(k) * period;
      lateness.push_back(1e6 * brachio::runtime::SleepUntil(deadline, options.spin));
      if (brachio::runtime::MonotonicNow() > deadline + period) ++overruns;
    }
    const auto j = brachio::runtime::SummarizeJitter(std::move(lateness));
    state.counters["jitter_p50_us"] = j.p50_us;
    state.counters["jitter_p99_us"] = j.p99_us;
    state.counters["jitter_max_us"] = j.max_us;
    state.counters["overruns"] = static_cast<double>(overruns);
    state.counters["ticks"] = static_cast<double>(n);
    state.counters["sched_fifo"] = setup.fifo ? 1 : 0;
    state.counters["cpus_awake"] = setup.cpus_awake ? 1 : 0;
  }
}
// Arguments: seconds, the spun last stretch before each deadline in µs (0: sleep only), and
// whether the CPUs are held out of their idle states (1, the runtime's default) or not (0).
BENCHMARK(BM_DeadlineLoopAlone)
    ->ArgsProduct({{10, 60}, {0, 300}, {0, 1}})
    ->ArgNames({"seconds", "spin_us", "awake"})->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

// How long the machine itself stops a thread that never sleeps: in each 2 ms window the
// thread (SCHED_FIFO when granted) reads CLOCK_MONOTONIC in a tight loop for 1 ms and records
// the largest step between two reads; it sleeps the other 1 ms (so the kernel's real-time
// throttling never applies). A step of milliseconds here cannot be a wake-up latency or the
// guest's scheduler (nothing of equal priority runs); it is the host taking the virtual CPU.
// This bounds what any deadline loop on the machine can achieve.
void BM_MachineStalls(benchmark::State& state) {
  for (auto _ : state) {
    brachio::runtime::RealtimeOptions options;
    options.keep_cpus_awake = state.range(1) != 0;
    const brachio::runtime::RealtimeSetup setup = brachio::runtime::PrepareRealtime(options);
    const double period = 0.002;
    const long n = static_cast<long>(static_cast<double>(state.range(0)) / period);
    std::vector<double> worst;  // the largest step in each window, µs
    worst.reserve(static_cast<std::size_t>(n));
    long over_100us = 0;
    long over_1ms = 0;
    const double start = brachio::runtime::MonotonicNow();
    for (long k = 0; k < n; ++k) {
      const double window = start + static_cast<double>(k) * period;
      brachio::runtime::SleepUntil(window, 0.0);
      double last = brachio::runtime::MonotonicNow();
      double largest = 0;
      while (last < window + 0.5 * period) {
        const double now = brachio::runtime::MonotonicNow();
        largest = std::max(largest, now - last);
        last = now;
      }
      worst.push_back(1e6 * largest);
      if (largest > 1e-4) ++over_100us;
      if (largest > 1e-3) ++over_1ms;
    }
    const auto j = brachio::runtime::SummarizeJitter(std::move(worst));
    state.counters["stall_p99_us"] = j.p99_us;
    state.counters["stall_max_us"] = j.max_us;
    state.counters["windows"] = static_cast<double>(n);
    state.counters["windows_over_100us"] = static_cast<double>(over_100us);
    state.counters["windows_over_1ms"] = static_cast<double>(over_1ms);
    state.counters["sched_fifo"] = setup.fifo ? 1 : 0;
    state.counters["cpus_awake"] = setup.cpus_awake ? 1 : 0;
  }
}
BENCHMARK(BM_MachineStalls)->ArgsProduct({{10, 60}, {0, 1}})->ArgNames({"seconds", "awake"})->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

}  // namespace
