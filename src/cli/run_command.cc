// `brachio run CONFIG --robot sim`: execute a controller config with the runtime controller.
#include <fmt/format.h>

#include <atomic>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <memory>
#include <optional>

#include "brachio/common/error.h"
#include "brachio/common/exit_status.h"
#include "brachio/common/stop_signals.h"
#include "brachio/config/controller_config.h"
#include "brachio/runtime/run.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/start_pose.h"
#include "brachio/runtime/supervisor.h"
#include "brachio/runtime/udp_link.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct RunCommandOptions {
  std::string config;
  std::string robot = "sim";
  std::string model;
  std::string start = "ceiling";
  std::optional<int> rungs;
  std::string log;
  std::int64_t seed = 1;
  bool json = false;
  bool realtime = false;
  double spin = 3e-4;
  int cpu = -1;
  bool allow_cpu_idle = false;
  std::optional<double> kick_voltage;
  std::optional<double> kick_duration;
  double max_time = 120.0;
  std::optional<double> link_timeout;
  double cable_drag = 0.0;
  std::string command_line;
};

// Every grasp of the task, in order: which swing, the free gripper's speed as it closed on the bar
// (the simulated robot's; null for a robot that does not report it) and as the controller
// estimated it at the capture call, m/s.
nlohmann::json GraspsJson(const runtime::RunResult& r) {
  nlohmann::json grasps = nlohmann::json::array();
  int rung = 0;
  for (const runtime::SwingRecord& w : r.swings) {
    if (!w.swingup) ++rung;
    if (!std::isfinite(w.grasped)) continue;
    grasps.push_back({{"swing", w.swingup ? nlohmann::json("swingup") : nlohmann::json(rung)},
                      {"capture_speed", std::isfinite(w.capture_speed) ? nlohmann::json(w.capture_speed) : nlohmann::json(nullptr)},
                      {"estimated_speed", std::isfinite(w.close_speed) ? nlohmann::json(w.close_speed) : nlohmann::json(nullptr)}});
  }
  return grasps;
}

// The grasps as one line: "rung 1 0.844 m/s, rung 2 0.816 m/s; estimated at the capture call
// 1.251, 1.252 m/s" (a speed the robot does not report: "not measured").
std::string GraspsText(const runtime::RunResult& r) {
  std::string measured, estimated;
  int rung = 0;
  for (const runtime::SwingRecord& w : r.swings) {
    if (!w.swingup) ++rung;
    if (!std::isfinite(w.grasped)) continue;
    if (!measured.empty()) measured += ", ";
    measured += w.swingup ? std::string("swing-up") : fmt::format("rung {}", rung);
    measured += std::isfinite(w.capture_speed) ? fmt::format(" {:.3f} m/s", w.capture_speed) : std::string(" not measured");
    if (std::isfinite(w.close_speed)) estimated += fmt::format("{}{:.3f}", estimated.empty() ? "" : ", ", w.close_speed);
  }
  if (measured.empty()) return "none";
  return estimated.empty() ? measured : fmt::format("{}; estimated at the capture call {} m/s", measured, estimated);
}

// The --json summary on stdout: the outcome, the loop's timing, the link's counts (null in
// process; `link_timeout` in s), every grasp's speed and what ran.
void PrintJsonSummary(const RunCommandOptions& o, const runtime::RunResult& r, const runtime::UdpRobot* link,
                      double link_timeout) {
  std::cout << nlohmann::json({{"rungs_completed", r.rungs_completed}, {"outcome", runtime::OutcomeName(r.outcome)},
                               {"reason", r.reason}, {"ticks", r.ticks}, {"overruns", r.overruns},
                               {"jitter_p50_us", r.jitter_p50_us}, {"jitter_p99_us", r.jitter_p99_us},
                               {"jitter_max_us", r.jitter_max_us}, {"packets_lost", r.packets_lost},
                               {"ticks_without_reading", r.ticks_without_reading},
                               {"link_timeout", link ? nlohmann::json(link_timeout) : nlohmann::json(nullptr)},
                               {"link", link ? nlohmann::json({{"sent", link->statistics().sent},
                                                               {"received", link->statistics().received},
                                                               {"lost", link->statistics().lost},
                                                               {"superseded", link->statistics().superseded},
                                                               {"stale_ticks", link->statistics().stale_ticks},
                                                               {"rejected", link->statistics().rejected},
                                                               {"out_of_order", link->statistics().out_of_order},
                                                               {"first_sequence", link->statistics().first_sequence},
                                                               {"last_sequence", link->statistics().last_sequence}})
                                             : nlohmann::json(nullptr)},
                               {"packets_rejected", r.packets_rejected}, {"peak_voltage", r.peak_voltage},
                               {"duration", r.duration}, {"wall_seconds", r.wall_seconds}, {"seed", o.seed},
                               {"robot", o.robot}, {"start", o.start}, {"scheduling", r.scheduling_note},
                               {"fallen", r.fallen}, {"grasps", GraspsJson(r)}})
                   .dump(2)
            << "\n";
}

// The text summary on stdout: what ran on which robot, the outcome, the rungs, the loop's timing,
// the link's counts (over UDP; `link_timeout` in s) and the log written.
void PrintTextSummary(const RunCommandOptions& o, const runtime::RunResult& r, const runtime::UdpRobot* link,
                      double link_timeout, const std::string& plant_name, int rungs) {
  std::cout << fmt::format("brachio run: {} on {} from {} ({} rungs asked)\n", o.config,
                           link ? "the robot at " + o.robot : "the simulated " + plant_name, o.start, rungs);
  std::cout << fmt::format("  outcome    {}: {} after {:.3f} s ({} ticks)\n", runtime::OutcomeName(r.outcome), r.reason,
                           r.duration, r.ticks);
  std::cout << fmt::format("  rungs      {} completed; peak |v_r| {:.3f} V\n", r.rungs_completed, r.peak_voltage);
  std::cout << fmt::format("  grasps     speed as the gripper closed on the bar: {}\n", GraspsText(r));
  std::cout << fmt::format("  loop       {}; {} overruns; jitter p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us\n",
                           r.scheduling_note, r.overruns, r.jitter_p50_us, r.jitter_p99_us, r.jitter_max_us);
  if (link) {
    const runtime::UdpLinkStatistics& s = link->statistics();
    std::cout << fmt::format("  link       {} sent, {} received, {} lost, {} rejected, {} out of order, {} superseded; "
                             "{} ticks without a reading (reply timeout {} ms)\n",
                             s.sent, s.received, s.lost, s.rejected, s.out_of_order, s.superseded, r.ticks_without_reading,
                             1e3 * link_timeout);
  }
  if (!o.log.empty()) std::cout << fmt::format("  wrote      {} and {}.json\n", o.log, o.log);
}

int Run(const RunCommandOptions& o) {
  std::string config_sha256;
  const config::ControllerConfig cfg = config::LoadConfig(o.config, &config_sha256);
  runtime::SupervisorOptions so;
  so.start = runtime::ParseStartPose(o.start, "--start");
  so.rungs = o.rungs ? *o.rungs : runtime::DefaultRungs(cfg);
  // The kick the swing-up was designed with, unless overridden (checked as the config's own).
  FieldFlags flags(runtime::kTaskSource);
  if (o.rungs) flags.Map("rungs", "--rungs");  // a default rung count is no flag of the user's
  flags.Map("start", "--start");
  if (o.kick_voltage || o.kick_duration) {
    const config::Kick* designed = cfg.swingup ? config::KickOf(*cfg.swingup) : nullptr;
    config::Kick kick = designed ? *designed : config::Kick{};
    if (o.kick_voltage) kick.voltage = *o.kick_voltage;
    if (o.kick_duration) kick.duration = *o.kick_duration;
    so.kick = kick;
    flags.Map(fmt::format("law.{}.kick.voltage", cfg.LawKind()), "--kick-voltage");
    flags.Map(fmt::format("law.{}.kick.duration", cfg.LawKind()), "--kick-duration");
  }
  const bool udp = o.robot.rfind("udp://", 0) == 0;
  if (!udp && o.robot != "sim") throw InputError("--robot", "", fmt::format("'{}': expected sim or udp://HOST:PORT", o.robot));
  if (udp) runtime::ParseUdpAddress(o.robot, "--robot");
  // A tick never waits for the robot past its period: in real time the reply timeout is half a
  // period unless given; a lock-step run waits up to 20 ms for each reply.
  const double period = 1.0 / cfg.control_rate;
  const double link_timeout = o.link_timeout ? *o.link_timeout : (o.realtime ? 0.5 * period : 0.02);
  if (!(link_timeout > 0.0 && link_timeout <= 1.0)) throw InputError("--link-timeout", "", "must be in (0, 1] s");
  if (o.realtime && !(link_timeout < period)) {
    throw InputError("--link-timeout", "",
                     fmt::format("{} s: in real time a reply timeout must be shorter than the control period ({} s)",
                                 FormatNumber(link_timeout), FormatNumber(period)));
  }
  if (o.seed < 0) throw InputError("--seed", "", fmt::format("{}: expected an integer >= 0", o.seed));
  if (!(o.spin >= 0.0 && o.spin < period)) {
    throw InputError("--spin", "", fmt::format("{} s: expected 0 <= spin < the control period ({} s)", FormatNumber(o.spin),
                                               FormatNumber(period)));
  }
  if (o.cpu < -1 || o.cpu > 1023) throw InputError("--cpu", "", fmt::format("{}: expected a CPU number (0, 1, ...) or -1", o.cpu));
  if (!(o.max_time > 0.0 && o.max_time <= 86400.0)) throw InputError("--max-time", "", "must be > 0 s and at most a day (86400 s)");
  RequireOutputDirectory(o.log, "--log");
  runtime::Supervisor supervisor;
  flags.Translate([&] { supervisor.Configure(cfg, so); });  // everything is checked before anything moves

  const model::RobotModel plant = o.model.empty() ? cfg.model : LoadModelFor("--model", o.model);
  std::unique_ptr<runtime::UdpRobot> link;
  runtime::SimulatedRobotOptions ro = runtime::SimulatedRobotOptionsFor(cfg, plant, static_cast<std::uint64_t>(o.seed));
  if (udp) {
    if (!o.model.empty()) throw InputError("--model", "", "the robot behind a UDP link has its own model; drop --model");
    link = std::make_unique<runtime::UdpRobot>(o.robot, link_timeout);
  } else {
    if (!(o.cable_drag >= 0.0 && o.cable_drag <= 10.0)) throw InputError("--cable-drag", "", "must be in [0, 10] N*m*s/rad");
    ro.cable_drag = o.cable_drag;
  }
  runtime::RunOptions run;
  run.realtime = o.realtime;
  run.max_time = o.max_time;
  run.log_path = o.log;
  run.command_line = o.command_line;
  run.seed = static_cast<std::uint64_t>(o.seed);
  run.scheduling.spin = o.spin;
  run.scheduling.cpu = o.cpu;
  run.scheduling.keep_cpus_awake = !o.allow_cpu_idle;
  run.config_sha256 = config_sha256;
  runtime::RunResult r;
  {
    // Ctrl-C, SIGTERM (a service manager) and SIGHUP (a closed session) stop the task safely: the
    // disable command goes out and the manifest is completed with the signal as the reason.
    const StopOnSignals stop;
    run.interrupt = &stop.flag();
    r = link ? runtime::RunTask(supervisor, cfg, *link, run)
             : runtime::RunSimulatedTask(cfg, so, plant, ro, run, o.model.empty() ? o.config : "--model");
  }
  if (link) r.packets_rejected = link->statistics().rejected + link->statistics().out_of_order;

  if (o.json) {
    PrintJsonSummary(o, r, link.get(), link_timeout);
  } else {
    PrintTextSummary(o, r, link.get(), link_timeout, plant.name, so.rungs);
  }
  if (!r.log_lost.empty()) {  // an output not written whole: as an unwritable output, exit 2
    std::fprintf(stderr, "error: %s\n", Printable(r.log_lost).c_str());
    return kExitBadInput;
  }
  return r.outcome == runtime::Outcome::kCompleted ? kExitCompleted : kExitTaskFailed;
}

}  // namespace

Runner AddRunCommand(CLI::App& app, const std::string& command_line) {
  auto o = std::make_shared<RunCommandOptions>();
  o->command_line = command_line;
  CLI::App* cmd = app.add_subcommand("run", "Execute a controller config with the runtime controller (500 Hz)");
  cmd->add_option("CONFIG", o->config, "controller config (from brachio design)")->required();
  cmd->add_option("--robot", o->robot, "sim (the simulated robot) or udp://HOST:PORT (the hardware link)")->capture_default_str();
  AddQuantityOption(cmd, "--link-timeout", o->link_timeout, Unit::kSecond,
                  "udp: wait at most this long for a reply, s (default: half the control period in real time, 0.02 in lock-step)");
  cmd->add_option("--model", o->model, "plant model of the simulated robot (default: the config's model)");
  cmd->add_option("--start", o->start, "ceiling (both hands on) or hanging (one hand on)")->capture_default_str();
  cmd->add_option("--rungs", o->rungs, "ladder swings to complete (default: every swing of a listed ladder, 3 of a regular one)");
  cmd->add_option("--log", o->log, "write the per-tick log (CSV) here, and a manifest beside it");
  cmd->add_option("--seed", o->seed, "seed of the simulated sensors and grippers")->capture_default_str();
  AddQuantityOption(cmd, "--kick-voltage", o->kick_voltage, Unit::kVolt, "from hanging: kick pulse voltage, V (default: the config's)");
  AddQuantityOption(cmd, "--kick-duration", o->kick_duration, Unit::kSecond, "from hanging: kick pulse length, s (default: the config's)");
  AddQuantityOption(cmd, "--max-time", o->max_time, Unit::kSecond, "hard end of the task, s");
  AddQuantityOption(cmd, "--cable-drag", o->cable_drag, Unit::kNewtonMeterSecond, "sim: drag on the pivot the controller does not model, N*m*s/rad");
  cmd->add_flag("--realtime", o->realtime, "pace the loop on the wall clock at the control rate");
  AddQuantityOption(cmd, "--spin", o->spin, Unit::kSecond, "real time: busy-wait this long before each deadline, s");
  cmd->add_option("--cpu", o->cpu, "real time: pin the control loop to this CPU (-1: no pinning)")->capture_default_str();
  cmd->add_flag("--allow-cpu-idle", o->allow_cpu_idle,
                "real time: let the CPUs enter idle states (by default they are held off while the loop runs)");
  cmd->add_flag("--json", o->json, "print a JSON summary");
  return [o] { return Run(*o); };
}

}  // namespace brachio::cli
