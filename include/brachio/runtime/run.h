#pragma once
/// @file Running a task: the control loop around a Supervisor and a RobotInterface, the run log.
///
/// As fast as possible (simulation, lock-step links) or on the wall clock: absolute deadlines
/// every control period with the last stretch spun (runtime/realtime.h), SCHED_FIFO and locked
/// memory when permitted (said when not), optional CPU pinning, overruns counted, tick jitter
/// (wake-up lateness) reported as p50/p99/max. A tick never waits for the robot past its reply
/// timeout (a fraction of the period in real time): a reading not there runs the tick on the
/// estimator's prediction. The log is a CSV line per tick written in whole rows, so that a killed
/// run still leaves a log ending on a complete row; its JSON manifest is written before the first
/// tick (complete: false) and replaced at the end (complete: true), so no manifest of an earlier
/// run is ever left beside a new log.

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/runtime/realtime.h"
#include "brachio/runtime/robot_interface.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/supervisor.h"

namespace brachio::runtime {

struct RunOptions {
  bool realtime = false;      ///< pace ticks on the wall clock
  RealtimeOptions scheduling; ///< spin before each deadline, CPU pinning, SCHED_FIFO (real time only)
  double max_time = 120.0;    ///< s, a hard end (safe stop) whatever happens
  std::string log_path;       ///< CSV per tick ("" for none); manifest at log_path + ".json"
  std::string command_line;   ///< recorded in the manifest
  std::uint64_t seed = 1;     ///< recorded in the manifest
  /// The manifest's config_hash: SHA-256 of the config file's bytes (as `sha256sum` prints it);
  /// empty: of the config's YAML text as ConfigToYaml writes it.
  std::string config_sha256;
  /// Non-zero → safe stop at the next tick, the reason StopSignalReason(value): a stop signal's
  /// number (SIGINT, SIGTERM, SIGHUP: StopOnSignals::flag()), or any other value for an
  /// operator's stop.
  const std::atomic<int>* interrupt = nullptr;
};

/// One swing of a task, from its events: ladder swings from the open command of the rear
/// gripper, the swing-up from the start of the kick. Recorded when its law starts; times in s
/// of task time, NaN for a capture call or grasp that did not happen.
struct SwingRecord {
  bool swingup = false;
  double start = 0.0;      ///< open command (ladder) or kick start (swing-up)
  double law_on = 0.0;     ///< the law starts
  double close = 0.0;      ///< capture called: the close command goes out
  double grasped = 0.0;    ///< the gripper's switch reports it closed on the bar
  /// The free gripper's speed, m/s: as the controller estimated it when it called the capture,
  /// and as the robot measured it when the gripper closed on the bar (a simulated robot's truth;
  /// NaN for a robot that does not report it, or a grasp that did not happen).
  double close_speed = 0.0;
  double capture_speed = 0.0;
};

struct RunResult {
  Outcome outcome = Outcome::kRunning;
  std::string reason;
  int rungs_completed = 0;
  long ticks = 0;
  long overruns = 0;
  double jitter_p50_us = 0.0, jitter_p99_us = 0.0, jitter_max_us = 0.0;
  long packets_lost = 0;      ///< readings the robot sent that never arrived (RobotInterface::ReadingsLost)
  long ticks_without_reading = 0;  ///< ticks that ran on the estimator's prediction
  long packets_rejected = 0;  ///< reported by the link (UDP), 0 in simulation
  double peak_voltage = 0.0;
  double duration = 0.0;      ///< s of task time
  double wall_seconds = 0.0;
  bool realtime_scheduling = false;  ///< SCHED_FIFO was granted
  std::string scheduling_note;
  std::vector<SwingRecord> swings;  ///< in order, the unfinished last one included
  bool fallen = false;        ///< the simulated robot lost both grips (RunSimulatedTask only)
  /// What the log lost when a write failed ("run.csv: disk full after 1234 rows; the log ends at
  /// t = 2.468 s"); "" when the log is whole (or there is none).
  std::string log_lost;
};

/// Runs the configured supervisor against the robot until done, safe stop or max_time.
/// Throws InputError only for an unwritable log path, or one another process is writing
/// (checked before anything moves).
RunResult RunTask(Supervisor& supervisor, const config::ControllerConfig& config, RobotInterface& robot,
                  const RunOptions& options);

/// The whole task in simulation: a Supervisor configured with `config` and `task`, against a
/// SimulatedRobot of `plant` on the task's bars (TaskBars) with `robot` options. Throws
/// InputError for a config the task cannot run, or a plant that cannot stand in its start pose
/// or reach its bars (RequirePlantFits, naming `plant_source`).
RunResult RunSimulatedTask(const config::ControllerConfig& config, const SupervisorOptions& task,
                           const model::RobotModel& plant, const SimulatedRobotOptions& robot, const RunOptions& options,
                           const std::string& plant_source = "plant");

}  // namespace brachio::runtime
