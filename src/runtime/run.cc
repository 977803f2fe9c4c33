#include "brachio/runtime/run.h"

#include <fmt/format.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <functional>
#include <nlohmann/json.hpp>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/common/version.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/hash.h"
#include "brachio/runtime/realtime.h"
#include "brachio/runtime/run_log.h"

namespace brachio::runtime {
namespace {

// The per-tick CSV and its manifest, trustworthy after a crash: the manifest of this run is
// written before the first tick (marked incomplete) and replaced atomically at the end, so no
// stale manifest of another run is ever left beside the log; rows are buffered and written with
// whole rows only (one write() per batch), so a killed run leaves a CSV that ends on a complete
// row.
class RunLog {
 public:
  RunLog(const std::string& path, nlohmann::json manifest) : path_(path), manifest_(std::move(manifest)) {
    if (path_.empty()) return;
    manifest_["complete"] = false;
    manifest_["outcome"] = "running";
    // The manifest first: a crash from here on leaves one that describes this run.
    io::WriteFileAtomically(path_ + ".json", manifest_.dump(2) + "\n");
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      const int error = errno;
      std::error_code ignored;
      std::filesystem::remove(path_ + ".json", ignored);
      throw InputError(path_, "", fmt::format("cannot write the run log ({})", std::strerror(error)));
    }
    pending_.reserve(kBatch + 4096);
    pending_ = LogHeader() + "\n";
    Flush();
  }
  ~RunLog() {
    if (fd_ >= 0) ::close(fd_);
  }
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  bool open() const noexcept { return fd_ >= 0; }
  std::string& buffer() noexcept { return pending_; }
  // Writes the complete rows buffered so far, when there are enough of them or `now`.
  void RowDone(bool now) noexcept {
    if (now || pending_.size() >= kBatch) Flush();
  }
  void Flush() noexcept {
    std::size_t done = 0;
    while (done < pending_.size()) {
      const ssize_t n = ::write(fd_, pending_.data() + done, pending_.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;  // disk full or a broken file: the rows are dropped, the run goes on
      done += static_cast<std::size_t>(n);
    }
    pending_.clear();
  }
  // The final manifest, atomically over the incomplete one.
  void Finish(const nlohmann::json& results) {
    if (fd_ < 0) return;
    Flush();
    ::fsync(fd_);
    for (const auto& [key, value] : results.items()) manifest_[key] = value;
    manifest_["complete"] = true;
    io::WriteFileAtomically(path_ + ".json", manifest_.dump(2) + "\n");
  }

 private:
  static constexpr std::size_t kBatch = 32 * 1024;
  std::string path_;
  nlohmann::json manifest_;
  int fd_ = -1;
  std::string pending_;
};

}  // namespace

RunResult RunTask(Supervisor& supervisor, const config::ControllerConfig& config, RobotInterface& robot,
                  const RunOptions& options) {
  RunResult result;
  const std::string config_sha256 =
      options.config_sha256.empty() ? io::Sha256Hex(config::ConfigToYaml(config)) : options.config_sha256;
  RunLog log(options.log_path, {{"tool", fmt::format("brachio {}", Version())}, {"git_revision", GitRevision()},
                                {"command", options.command_line}, {"seed", options.seed},
                                {"config_hash", config_sha256}, {"config_hash_algorithm", "sha256"},
                                {"realtime", options.realtime}});
  const double period = 1.0 / config.control_rate;
  RealtimeSetup setup;  // held for the whole loop (the CPU idle-state request)
  if (options.realtime) {
    setup = PrepareRealtime(options.scheduling);
    result.realtime_scheduling = setup.fifo;
    result.scheduling_note = setup.note;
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
  const double start = MonotonicNow();
  RobotTruth truth;
  // Every swing the task can have (the swing-up, the rungs), so that recording them never
  // allocates inside the loop.
  result.swings.reserve(static_cast<std::size_t>(supervisor.options().rungs) + 2);
  double open_time = 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (long tick = 0;; ++tick) {
    const double t = static_cast<double>(tick) * period;
    const double deadline = start + t;
    if (options.realtime) jitter.push_back(1e6 * SleepUntil(deadline, options.scheduling.spin));
    if (options.interrupt && options.interrupt->load()) supervisor.Interrupt(t);
    if (t > options.max_time && supervisor.outcome() == Outcome::kRunning) supervisor.Stop("the task's time limit (--max-time) was reached", t);
    StepReport report;
    command = supervisor.Step(t, reading, fresh, report);
    result.ticks = tick + 1;
    if (!fresh) ++result.ticks_without_reading;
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
    if (log.open()) {
      const bool have_truth = robot.Truth(truth);
      std::string& row = log.buffer();
      // A value that is not finite (a NaN reading from the robot) is an empty cell.
      const auto cell = [&row](double v) {
        row += ',';
        if (std::isfinite(v)) fmt::format_to(std::back_inserter(row), "{}", v);
      };
      fmt::format_to(std::back_inserter(row), "{},{},{}", t, PhaseName(report.phase), TaskEventName(report.event));
      cell(command.voltage);
      fmt::format_to(std::back_inserter(row), ",{},{}", command.gripper_open[0] ? 1 : 0, command.gripper_open[1] ? 1 : 0);
      cell(reading.gyro_rate);
      fmt::format_to(std::back_inserter(row), ",{},{},{},{}", reading.elbow_counts, reading.gripper_closed[0] ? 1 : 0,
                     reading.gripper_closed[1] ? 1 : 0, fresh ? 1 : 0);
      for (int i = 0; i < 4; ++i) cell(report.estimate[i]);
      cell(report.gripper_distance);
      fmt::format_to(std::back_inserter(row), ",{}", report.pivot_arm);
      cell(report.pivot_x);
      cell(report.target_x);
      if (have_truth) {
        for (int i = 0; i < 4; ++i) cell(truth.q[i]);
        fmt::format_to(std::back_inserter(row), ",{}", truth.pivot_arm);
        cell(truth.pivot_x);
        row += '\n';
      } else {
        row += ",,,,,,\n";
      }
      log.RowDone(tick % 25 == 0 || report.event != TaskEvent::kNone);
    }
    if (supervisor.outcome() != Outcome::kRunning) {
      robot.Exchange(command, reading);  // deliver the final (zero, disabled) command
      result.duration = t;
      break;
    }
    fresh = robot.Exchange(command, reading);
    // The tick's work (step, log, exchange) must end before the next deadline.
    if (options.realtime && MonotonicNow() > deadline + period) ++result.overruns;
  }
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  result.outcome = supervisor.outcome();
  result.reason = supervisor.reason();
  result.rungs_completed = supervisor.rungs_completed();
  result.peak_voltage = supervisor.peak_voltage();
  result.packets_lost = robot.ReadingsLost();
  const JitterSummary j = SummarizeJitter(std::move(jitter));
  result.jitter_p50_us = j.p50_us;
  result.jitter_p99_us = j.p99_us;
  result.jitter_max_us = j.max_us;
  log.Finish({{"outcome", OutcomeName(result.outcome)}, {"reason", result.reason},
              {"rungs_completed", result.rungs_completed}, {"ticks", result.ticks},
              {"overruns", result.overruns}, {"packets_lost", result.packets_lost},
              {"ticks_without_reading", result.ticks_without_reading},
              {"jitter_p50_us", result.jitter_p50_us}, {"jitter_p99_us", result.jitter_p99_us},
              {"jitter_max_us", result.jitter_max_us}, {"peak_voltage", result.peak_voltage},
              {"duration", result.duration}, {"scheduling", result.scheduling_note}});
  return result;
}

RunResult RunSimulatedTask(const config::ControllerConfig& config, const SupervisorOptions& task,
                           const model::RobotModel& plant, const SimulatedRobotOptions& robot, const RunOptions& options) {
  Supervisor supervisor;
  supervisor.Configure(config, task);
  SimulatedRobot simulated(plant.parameters, TaskBars(config, task.start, task.rungs), task.start, robot);
  RunResult result = RunTask(supervisor, config, simulated, options);
  result.fallen = simulated.fallen();
  return result;
}

}  // namespace brachio::runtime
