#include "brachio/runtime/run.h"

#include <fmt/format.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <functional>
#include <nlohmann/json.hpp>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/common/version.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/hash.h"
#include "brachio/runtime/run_log.h"

namespace brachio::runtime {
namespace {

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

double Now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

RunResult RunTask(Supervisor& supervisor, const config::ControllerConfig& config, RobotInterface& robot,
                  const RunOptions& options) {
  RunResult result;
  std::ofstream log;
  if (!options.log_path.empty()) {
    log.open(options.log_path, std::ios::trunc);
    if (!log) throw InputError(options.log_path, "", fmt::format("cannot write the run log ({})", std::strerror(errno)));
    log << LogHeader() << "\n";
  }
  const double period = 1.0 / config.control_rate;
  if (options.realtime) {
    sched_param param{};
    param.sched_priority = 80;
    result.realtime_scheduling = sched_setscheduler(0, SCHED_FIFO, &param) == 0;
    const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    result.scheduling_note = fmt::format("SCHED_FIFO {}, memory {}", result.realtime_scheduling ? "granted" : "not permitted",
                                         locked ? "locked" : "not locked (not permitted)");
  } else {
    result.scheduling_note = "as fast as possible (no real-time pacing)";
  }
  std::vector<double> jitter;
  if (options.realtime) {
    jitter.reserve(static_cast<std::size_t>(std::min(options.max_time * config.control_rate, 1e7)) + 16);
  }

  const auto wall_start = std::chrono::steady_clock::now();
  Command command;  // the first exchange sends a zero, enabled-off command
  SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  double start = Now();
  double deadline = start;
  RobotTruth truth;
  // Every swing the task can have (the swing-up, the rungs), so that recording them never
  // allocates inside the loop.
  result.swings.reserve(static_cast<std::size_t>(supervisor.options().rungs) + 2);
  double open_time = 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (long tick = 0;; ++tick) {
    const double t = static_cast<double>(tick) * period;
    if (options.realtime) {
      deadline = start + static_cast<double>(tick) * period;
      timespec ts{};
      ts.tv_sec = static_cast<time_t>(deadline);
      ts.tv_nsec = static_cast<long>((deadline - static_cast<double>(ts.tv_sec)) * 1e9);
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      jitter.push_back(1e6 * (Now() - deadline));
    }
    if (options.interrupt && options.interrupt->load()) supervisor.Interrupt(t);
    if (t > options.max_time && supervisor.outcome() == Outcome::kRunning) supervisor.Stop("the task's time limit (--max-time) was reached", t);
    StepReport report;
    command = supervisor.Step(t, reading, fresh, report);
    result.ticks = tick + 1;
    switch (report.event) {
      case TaskEvent::kOpenRearGripper:
      case TaskEvent::kKick:
        open_time = t;
        break;
      case TaskEvent::kSwapArms:
        if (supervisor.outcome() == Outcome::kRunning) open_time = t;  // the next rung's release starts
        break;
      case TaskEvent::kLadderLawOn:
      case TaskEvent::kSwingUpLawOn:
        if (result.swings.size() < result.swings.capacity()) {
          result.swings.push_back({report.event == TaskEvent::kSwingUpLawOn, open_time, t, nan, nan});
        }
        break;
      case TaskEvent::kCaptureCloseGripper:
        if (!result.swings.empty()) result.swings.back().close = t;
        break;
      case TaskEvent::kGrasped:
        if (!result.swings.empty()) result.swings.back().grasped = t;
        break;
      case TaskEvent::kNone:
        break;
    }
    if (log.is_open()) {
      const bool have_truth = robot.Truth(truth);
      log << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}", t, PhaseName(report.phase),
                         TaskEventName(report.event), command.voltage, command.gripper_open[0] ? 1 : 0,
                         command.gripper_open[1] ? 1 : 0, reading.gyro_rate, reading.elbow_counts,
                         reading.gripper_closed[0] ? 1 : 0, reading.gripper_closed[1] ? 1 : 0, fresh ? 1 : 0,
                         report.estimate[0], report.estimate[1], report.estimate[2], report.estimate[3],
                         report.gripper_distance, report.pivot_arm, report.pivot_x, report.target_x);
      if (have_truth) {
        log << fmt::format(",{},{},{},{},{},{}\n", truth.q[0], truth.q[1], truth.q[2], truth.q[3], truth.pivot_arm,
                           truth.pivot_x);
      } else {
        log << ",,,,,,\n";
      }
      if (tick % 25 == 0 || report.event != TaskEvent::kNone) log.flush();
    }
    if (supervisor.outcome() != Outcome::kRunning) {
      robot.Exchange(command, reading);  // deliver the final (zero, disabled) command
      result.duration = t;
      break;
    }
    fresh = robot.Exchange(command, reading);
    if (!fresh) ++result.packets_lost;
    if (options.realtime && Now() > deadline + period) ++result.overruns;
  }
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  result.outcome = supervisor.outcome();
  result.reason = supervisor.reason();
  result.rungs_completed = supervisor.rungs_completed();
  result.peak_voltage = supervisor.peak_voltage();
  if (!jitter.empty()) {
    result.jitter_p50_us = Percentile(jitter, 0.5);
    result.jitter_p99_us = Percentile(jitter, 0.99);
    result.jitter_max_us = *std::max_element(jitter.begin(), jitter.end());
  }
  if (log.is_open()) {
    log.flush();
    const std::string config_sha256 =
        options.config_sha256.empty() ? io::Sha256Hex(config::ConfigToYaml(config)) : options.config_sha256;
    const nlohmann::json manifest = {
        {"tool", fmt::format("brachio {}", Version())}, {"git_revision", GitRevision()},
        {"command", options.command_line},            {"seed", options.seed},
        {"config_hash", config_sha256},               {"config_hash_algorithm", "sha256"},
        {"outcome", OutcomeName(result.outcome)},     {"reason", result.reason},
        {"rungs_completed", result.rungs_completed},  {"ticks", result.ticks},
        {"overruns", result.overruns},                {"packets_lost", result.packets_lost},
        {"peak_voltage", result.peak_voltage},        {"duration", result.duration},
        {"scheduling", result.scheduling_note},
    };
    io::WriteFileAtomically(options.log_path + ".json", manifest.dump(2) + "\n");
  }
  return result;
}

RunResult RunSimulatedTask(const config::ControllerConfig& config, const SupervisorOptions& task,
                           const model::RobotModel& plant, const SimulatedRobotOptions& robot, const RunOptions& options) {
  Supervisor supervisor;
  supervisor.Configure(config, task);
  SimulatedRobot simulated(plant.parameters, TaskBars(config, task.start, task.rungs),
                           task.start == TaskStart::kCeiling ? StartPose::kCeiling : StartPose::kHanging, robot);
  RunResult result = RunTask(supervisor, config, simulated, options);
  result.fallen = simulated.fallen();
  return result;
}

}  // namespace brachio::runtime
