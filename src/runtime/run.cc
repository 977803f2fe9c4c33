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
#include "brachio/common/stop_signals.h"
#include "brachio/common/version.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/hash.h"
#include "brachio/runtime/realtime.h"
#include "brachio/runtime/run_log.h"
#include "brachio/world/ladder.h"
#include "world/ladder_yaml.h"

namespace brachio::runtime {
namespace {

// The per-tick CSV and its manifest, trustworthy after a crash: the log is a streamed record
// output (io/atomic_file.h: a regular file written in place under its lock, so that a second
// run into it is refused before anything is touched; a device or FIFO written directly). The
// manifest of this run is written beside a regular-file log before the first tick (marked
// incomplete) and replaced atomically at the end, so no stale manifest of another run is ever
// left beside the log; rows are buffered and written in whole rows only (one write() per
// batch), so a killed run leaves a CSV that ends on a complete row, and a full disk one that
// ends on the last batch written (said in the result's log_lost and the manifest).
class RunLog {
 public:
  RunLog(const std::string& path, nlohmann::json manifest) : path_(path), manifest_(std::move(manifest)) {
    if (path_.empty()) return;
    lock_ = io::OutputLock(path_, /*create=*/true);  // first: a log another run is writing is refused untouched
    const io::OutputTarget target = io::ResolveOutput(path_);
    if (target.kind == io::OutputTarget::Kind::kReplace) manifest_path_ = path_ + ".json";
    manifest_["complete"] = false;
    manifest_["outcome"] = "running";
    // The manifest first: a crash from here on leaves one that describes this run.
    bool manifest_written = false;
    try {
      if (!manifest_path_.empty()) io::WriteFileAtomically(manifest_path_, manifest_.dump(2) + "\n");
      manifest_written = true;
      stream_.Open(path_, io::RecordStream::Start::kNew);
    } catch (...) {
      std::error_code ignored;
      if (manifest_written && !manifest_path_.empty()) std::filesystem::remove(manifest_path_, ignored);
      if (lock_.created()) std::filesystem::remove(target.path, ignored);  // the empty log the lock made
      throw;
    }
    // Room for a batch and the row that completes it, so that buffering rows never allocates
    // (the header is appended into it, not assigned over it).
    pending_.reserve(kBatch + 4096);
    pending_ += LogHeader();
    pending_ += '\n';
    Flush();
  }
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  bool open() const noexcept { return stream_.open(); }
  std::string& buffer() noexcept { return pending_; }
  // The row of task time t (s) is in the buffer; the complete rows buffered so far are written
  // when there are enough of them or `now`.
  void RowDone(double t, bool now) noexcept {
    pending_t_ = t;
    ++pending_rows_;
    if (now || pending_.size() >= kBatch) Flush();
  }
  void Flush() noexcept {
    if (!pending_.empty() && stream_.Write(pending_)) {
      rows_ += pending_rows_;
      last_t_ = pending_t_;
    }
    pending_rows_ = 0;
    pending_.clear();  // after a failed write the rows are dropped: the run goes on, the log ends whole
  }
  // The final manifest, atomically over the incomplete one. Returns what the log lost ("" when
  // it is whole): "<path>: disk full after N rows; the log ends at t = T s".
  std::string Finish(nlohmann::json results) {
    if (!stream_.open()) return "";
    Flush();
    stream_.Sync();
    std::string lost;
    if (stream_.failed()) {
      const std::string where =
          rows_ > 0 ? fmt::format("the log ends at t = {} s", FormatNumber(last_t_)) : "the log holds no row";
      lost = stream_.Lost(rows_, "rows", where).text();
      results["log_lost"] = lost;
    }
    stream_.Close();
    if (manifest_path_.empty()) return lost;
    for (const auto& [key, value] : results.items()) manifest_[key] = value;
    manifest_["complete"] = true;
    try {
      io::WriteFileAtomically(manifest_path_, manifest_.dump(2) + "\n");
    } catch (const InputError& e) {
      lost += (lost.empty() ? "" : "; ") + std::string("the manifest was not completed: ") + e.text();
    }
    return lost;
  }

 private:
  static constexpr std::size_t kBatch = 32 * 1024;
  std::string path_;
  std::string manifest_path_;  // "" for a device or FIFO log: no file to put beside it
  nlohmann::json manifest_;
  io::OutputLock lock_;
  io::RecordStream stream_;
  std::string pending_;
  long pending_rows_ = 0;
  double pending_t_ = 0.0;
  long rows_ = 0;       // data rows written whole (the header not counted)
  double last_t_ = 0.0; // s, the last row written whole
};

// The task's bars as points {x, y} in the world frame (world/ladder.h: bar 0 at the origin), m,
// as configs write listed bars: the config's ladder as far as the task goes (bars 0 to rungs + 1).
nlohmann::json TaskBarsJson(const config::ControllerConfig& config, const SupervisorOptions& task) {
  const std::size_t rungs = static_cast<std::size_t>(std::max(task.rungs, 0));
  return world::LadderJson(world::Ladder::FromBars(config.ladder.TaskBars(rungs)))["bars"];
}

// The manifest's fields known before the first tick: the tool, its revision, the command, the
// seed, the config's hash, the mode, and the task (its start, rungs and bars).
nlohmann::json StartManifest(const config::ControllerConfig& config, const SupervisorOptions& task,
                             const RunOptions& options) {
  const std::string config_sha256 =
      options.config_sha256.empty() ? io::Sha256Hex(config::ConfigToYaml(config)) : options.config_sha256;
  return {{"tool", fmt::format("brachio {}", Version())}, {"git_revision", GitRevision()},
          {"command", options.command_line}, {"seed", options.seed},
          {"config_hash", config_sha256}, {"config_hash_algorithm", "sha256"},
          {"realtime", options.realtime}, {"start", NameOf(task.start)}, {"rungs", task.rungs},
          {"bars", TaskBarsJson(config, task)}};
}

// The loop's scheduling (real time: SCHED_FIFO and the rest, said in the result's note; the
// returned setup is held for the whole loop) and its jitter buffer, reserved for every tick the
// run can have so that recording never allocates inside the loop.
RealtimeSetup PrepareLoop(const config::ControllerConfig& config, const RunOptions& options, RunResult& result,
                          std::vector<double>& jitter) {
  RealtimeSetup setup;
  if (options.realtime) {
    setup = PrepareRealtime(options.scheduling);
    result.realtime_scheduling = setup.fifo;
    result.scheduling_note = setup.note;
    jitter.reserve(static_cast<std::size_t>(std::min(options.max_time * config.control_rate, 1e7)) + 16);
  } else {
    result.scheduling_note = "as fast as possible (no real-time pacing)";
  }
  return setup;
}

// The swing records, from the tick's events. `swings` is reserved beforehand: a swing beyond its
// capacity is not recorded, so that recording never allocates inside the loop.
class SwingRecorder {
 public:
  explicit SwingRecorder(std::vector<SwingRecord>& swings) : swings_(swings) {}

  // The tick at t (s) reported `report`; `running`: the task goes on after it. A grasp's speed is
  // the robot's, when it reports its truth.
  void Record(const StepReport& report, double t, bool running, const RobotInterface& robot) noexcept {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const TaskEvent event = report.event;
    switch (event) {
      case TaskEvent::kOpenRearGripper:
      case TaskEvent::kKick:
        open_time_ = t;
        break;
      case TaskEvent::kSwapArms:
        if (running) open_time_ = t;  // the next rung's release starts
        break;
      case TaskEvent::kLadderLawOn:
      case TaskEvent::kSwingUpLawOn:
        if (swings_.size() < swings_.capacity()) {
          swings_.push_back({event == TaskEvent::kSwingUpLawOn, open_time_, t, nan, nan, nan, nan});
        }
        break;
      case TaskEvent::kCaptureCloseGripper:
        if (!swings_.empty()) {
          swings_.back().close = t;
          swings_.back().close_speed = report.gripper_speed;
        }
        break;
      case TaskEvent::kGrasped:
        if (!swings_.empty()) {
          swings_.back().grasped = t;
          RobotTruth truth;
          if (robot.Truth(truth) && truth.grasps > grasps_) {
            swings_.back().capture_speed = truth.grasp_speed;
            grasps_ = truth.grasps;
          }
        }
        break;
      case TaskEvent::kNone:
        break;
    }
  }

 private:
  std::vector<SwingRecord>& swings_;
  double open_time_ = 0.0;  // s, the current swing's open command or kick start
  int grasps_ = 0;          // the robot's grasps already recorded
};

// The tick's row into the log's buffer, with the robot's truth when it has one; the buffered
// rows are written every 25 ticks and at every event.
void LogTick(RunLog& log, const RobotInterface& robot, long tick, const TickRecord& record) {
  RobotTruth truth;
  TickRecord with_truth = record;
  with_truth.truth = robot.Truth(truth) ? &truth : nullptr;
  AppendLogRow(with_truth, log.buffer());
  log.RowDone(record.t, tick % 25 == 0 || record.report.event != TaskEvent::kNone);
}

// The control loop: a tick every period (on the wall clock in real time) until the supervisor
// ends the task, then the final (zero, disabled) command delivered. Fills the result's tick
// counts, overruns, swings, duration and wall time, and `jitter` (us, real time only).
void RunLoop(Supervisor& supervisor, RobotInterface& robot, const RunOptions& options, double period, RunLog& log,
             std::vector<double>& jitter, RunResult& result) {
  // Every swing the task can have (the swing-up, the rungs), so that recording them never
  // allocates inside the loop.
  result.swings.reserve(static_cast<std::size_t>(supervisor.options().rungs) + 2);
  SwingRecorder swings(result.swings);
  const auto wall_start = std::chrono::steady_clock::now();
  Command command;  // the first exchange sends a zero, enabled-off command
  SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  const double start = MonotonicNow();
  for (long tick = 0;; ++tick) {
    const double t = static_cast<double>(tick) * period;
    const double deadline = start + t;
    if (options.realtime) jitter.push_back(1e6 * SleepUntil(deadline, options.scheduling.spin));
    if (const int stop = options.interrupt ? options.interrupt->load() : 0; stop != 0) {
      supervisor.Interrupt(t, StopSignalReason(stop));
    }
    if (t > options.max_time && supervisor.outcome() == Outcome::kRunning) supervisor.Stop("the task's time limit (--max-time) was reached", t);
    StepReport report;
    command = supervisor.Step(t, reading, fresh, report);
    result.ticks = tick + 1;
    if (!fresh) ++result.ticks_without_reading;
    swings.Record(report, t, supervisor.outcome() == Outcome::kRunning, robot);
    if (log.open()) LogTick(log, robot, tick, {t, report, command, reading, fresh, nullptr});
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
}

// The result's totals from the supervisor, the robot and the tick jitter, and the log's final
// manifest.
void FinishRun(const Supervisor& supervisor, const RobotInterface& robot, std::vector<double> jitter, RunLog& log,
               RunResult& result) {
  result.outcome = supervisor.outcome();
  result.reason = supervisor.reason();
  result.rungs_completed = supervisor.rungs_completed();
  result.peak_voltage = supervisor.peak_voltage();
  result.packets_lost = robot.ReadingsLost();
  const JitterSummary j = SummarizeJitter(std::move(jitter));
  result.jitter_p50_us = j.p50_us;
  result.jitter_p99_us = j.p99_us;
  result.jitter_max_us = j.max_us;
  result.log_lost = log.Finish({{"outcome", OutcomeName(result.outcome)}, {"reason", result.reason},
              {"rungs_completed", result.rungs_completed}, {"ticks", result.ticks},
              {"overruns", result.overruns}, {"packets_lost", result.packets_lost},
              {"ticks_without_reading", result.ticks_without_reading},
              {"jitter_p50_us", result.jitter_p50_us}, {"jitter_p99_us", result.jitter_p99_us},
              {"jitter_max_us", result.jitter_max_us}, {"peak_voltage", result.peak_voltage},
              {"duration", result.duration}, {"scheduling", result.scheduling_note}});
}

}  // namespace

void AppendLogRow(const TickRecord& tick, std::string& row) {
  for (std::size_t i = 0; i < kLogTable.size(); ++i) {
    if (i > 0) row += ',';
    const LogCell cell = kLogTable[i].cell(tick);
    switch (cell.kind) {
      case LogCell::Kind::kNumber:
        if (std::isfinite(cell.number)) fmt::format_to(std::back_inserter(row), "{}", cell.number);
        break;
      case LogCell::Kind::kInteger:
        fmt::format_to(std::back_inserter(row), "{}", cell.integer);
        break;
      case LogCell::Kind::kText:
        row += cell.text;
        break;
      case LogCell::Kind::kEmpty:
        break;
    }
  }
  row += '\n';
}

RunResult RunTask(Supervisor& supervisor, const config::ControllerConfig& config, RobotInterface& robot,
                  const RunOptions& options) {
  RunResult result;
  RunLog log(options.log_path, StartManifest(config, supervisor.options(), options));
  std::vector<double> jitter;
  const RealtimeSetup setup = PrepareLoop(config, options, result, jitter);  // held for the whole loop
  RunLoop(supervisor, robot, options, 1.0 / config.control_rate, log, jitter, result);
  FinishRun(supervisor, robot, std::move(jitter), log, result);
  return result;
}

RunResult RunSimulatedTask(const config::ControllerConfig& config, const SupervisorOptions& task,
                           const model::RobotModel& plant, const SimulatedRobotOptions& robot, const RunOptions& options,
                           const std::string& plant_source) {
  Supervisor supervisor;
  supervisor.Configure(config, task);
  RequirePlantFits(config, task.rungs, plant, plant_source);
  SimulatedRobot simulated(plant, TaskBars(config, task.rungs), task.start, robot);
  RunResult result = RunTask(supervisor, config, simulated, options);
  result.fallen = simulated.fallen();
  return result;
}

}  // namespace brachio::runtime
