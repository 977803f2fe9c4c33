// `brachio verify CONFIG --uncertainty U.yaml`: the config's success probability over sampled
// robots, each run through the runtime stack (Supervisor + SimulatedRobot, lock-step).
#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "brachio/common/exit_status.h"
#include "brachio/common/error.h"
#include "brachio/common/stop_signals.h"
#include "brachio/config/controller_config.h"
#include "brachio/io/atomic_file.h"
#include "brachio/runtime/start_pose.h"
#include "brachio/runtime/supervisor.h"
#include "brachio/study/distributed.h"
#include "brachio/study/verify.h"
#include "bounded_work.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct VerifyFlags {
  std::string config;
  std::string uncertainty;
  std::string model;
  int samples = 100;
  std::int64_t first_sample = 0;
  std::string start = "ceiling";
  int rungs = 3;
  int threads = 1;
  bool json = false;
  std::string output;
  std::string results;
};

std::string Cell(double v) { return std::isfinite(v) ? fmt::format("{}", v) : ""; }

// The samples CSV, one row per sample in index order: what was drawn, what happened.
std::string SamplesCsvHeader(const study::Uncertainty& u) {
  std::string text = "index,seed";
  for (const std::string& name : study::DrawnNames(u)) text += "," + name;
  return text + ",outcome,reason,rungs_completed,miss,peak_voltage,peak_elbow_speed,duration,packets_lost\n";
}

std::string SamplesCsvRow(const study::SampleOutcome& s) {
  std::string text = fmt::format("{},{}", s.index, s.seed);
  for (double v : s.values) text += "," + Cell(v);
  return text + fmt::format(",{},\"{}\",{},{},{},{},{},{}\n", runtime::OutcomeName(s.outcome), s.reason, s.rungs_completed,
                            Cell(s.miss), Cell(s.peak_voltage), Cell(s.peak_elbow_speed), Cell(s.duration), s.packets_lost);
}

// Runs the verification, streaming the samples CSV into --output (on rank 0) as the samples
// come; stopped, the CSV is not written. Stops on SIGINT, SIGTERM and SIGHUP.
study::VerifyResult RunStreamed(const VerifyFlags& o, const config::ControllerConfig& cfg, const model::RobotModel& plant,
                                const study::Uncertainty& u, study::VerifyOptions v) {
  StopOnSignals stop;
  v.hooks.stop = &stop.flag();
  v.hooks.estimate = [](const study::WorkEstimate& e) { PrintEstimate("verify", {"sample", "samples"}, e); };
  const auto progress = [&o](long done, long total) {
    if (!o.json) DrawProgress(done, total);
  };
  study::VerifyResult r;
  if (o.output.empty() || study::Place().rank != 0) return study::Verify(cfg, plant, u, v, progress);
  StreamOutput(o.output, [&](std::ostream& out) {
    out << SamplesCsvHeader(u);
    v.on_sample = [&out](const study::SampleOutcome& s) { out << SamplesCsvRow(s); };
    r = study::Verify(cfg, plant, u, v, progress);
    return !r.work.stopped();
  });
  return r;
}

int RunVerify(const VerifyFlags& o) {
  const config::ControllerConfig cfg = config::LoadConfig(o.config);
  const study::Uncertainty u = study::LoadUncertainty(o.uncertainty);
  study::VerifyOptions v;
  v.start = runtime::ParseStartPose(o.start, "--start");
  if (o.samples < 1 || o.samples > 10000000) throw InputError("--samples", "", fmt::format("{}: expected 1 to 10,000,000", o.samples));
  if (o.rungs < 1 || o.rungs > 1000) throw InputError("--rungs", "", fmt::format("{}: expected 1 to 1000", o.rungs));
  if (o.threads < 1 || o.threads > 256) throw InputError("-j", "", fmt::format("{}: expected 1 to 256 threads", o.threads));
  RequireOutputDirectory(o.output, "--output");
  v.samples = o.samples;
  if (o.first_sample < 0 || o.first_sample > 1000000000000LL) throw InputError("--first-sample", "", "expected 0 to 1e12");
  v.first_sample = static_cast<std::uint64_t>(o.first_sample);
  v.rungs = o.rungs;
  v.threads = o.threads;
  RequireOutputDirectory(o.results, "--results");
  v.results_path = o.results;
  // The robot's nominal model: --model, else the one a robust design recorded (its own model is
  // the compensated one the law uses), else the config's.
  std::string plant_from = "the config's model";
  model::RobotModel plant = cfg.model;
  if (!o.model.empty()) {
    plant = LoadModelFor("--model", o.model);
    plant_from = "--model";
  } else if (!cfg.provenance.nominal_robot.empty()) {
    plant = LoadModelFor(o.config + ": provenance.nominal_robot", cfg.provenance.nominal_robot);
    plant_from = "the config's provenance.nominal_robot";
  }
  // A task the config cannot fly (--rungs beyond a listed ladder, --start hanging without a
  // swing-up) is refused naming the flags, and a plant that cannot hold the start pose or reach
  // the bars, before any sample moves.
  FieldFlags flags(runtime::kTaskSource);
  flags.Map("rungs", "--rungs");
  flags.Map("start", "--start");
  flags.Translate([&] {
    runtime::SupervisorOptions task;
    task.start = v.start;
    task.rungs = v.rungs;
    runtime::Supervisor().Configure(cfg, task);
  });
  runtime::RequirePlantFits(cfg, v.rungs, plant,
                            !o.model.empty() ? "--model"
                            : cfg.provenance.nominal_robot.empty() ? o.config
                                                                   : o.config + ": provenance.nominal_robot");
  const study::VerifyResult r = RunStreamed(o, cfg, plant, u, v);
  if (!r.work.here) return 0;  // an MPI rank other than 0: its samples went to rank 0
  if (r.work.stopped()) {
    PrintStopped({"sample", "samples"}, r.work, o.samples, o.results);
    return kExitTaskFailed;
  }
  const std::string percentiles_from =
      r.percentile_samples == r.samples ? "every sample" : fmt::format("a subsample of {} chosen by index", r.percentile_samples);
  nlohmann::json failures = nlohmann::json::object();
  for (const auto& [reason, count] : r.failures) failures[reason] = count;
  const auto percentiles = [](const study::Percentiles& p) {
    return nlohmann::json({{"p50", p.p50}, {"p95", p.p95}, {"max", p.max}});
  };
  const nlohmann::json percentiles_of = {{"samples", r.percentile_samples}, {"from", percentiles_from}};
  if (o.json) {
    std::cout << nlohmann::json({{"config", o.config},
                                 {"uncertainty", o.uncertainty},
                                 {"uncertainty_sha256", u.sha256},
                                 {"start", o.start},
                                 {"rungs", o.rungs},
                                 {"mode", "lock-step, simulated robot"},
                                 {"robot_model", plant.name},
                                 {"samples", r.samples},
                                 {"first_sample", o.first_sample},
                                 {"successes", r.successes},
                                 {"success_probability", r.success_probability},
                                 {"ci_low", r.interval.low},
                                 {"ci_high", r.interval.high},
                                 {"failures", failures},
                                 {"worst_miss", std::isfinite(r.worst_miss) ? nlohmann::json(r.worst_miss) : nlohmann::json(nullptr)},
                                 {"peak_voltage", percentiles(r.peak_voltage)},
                                 {"peak_elbow_speed", percentiles(r.peak_elbow_speed)},
                                 {"percentiles_of", percentiles_of},
                                 {"resumed", r.work.resumed},
                                 {"threads", o.threads},
                                 {"ranks", study::Place().size},
                                 {"wall_seconds", r.wall_seconds},
                                 {"output", o.output.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.output)}})
                     .dump(2)
              << "\n";
    return 0;
  }
  std::cout << fmt::format("brachio verify: {} on {} samples of {} from index {} ({} rungs from the {}; lock-step, simulated robot)\n",
                           o.config, r.samples, o.uncertainty, o.first_sample, o.rungs, o.start);
  std::cout << fmt::format("  robot       {} around {} ({})\n", u.name, plant.name, plant_from);
  std::cout << fmt::format("  success     {} of {}: p = {:.3f}, 95 % interval [{:.3f}, {:.3f}] (Wilson)\n", r.successes,
                           r.samples, r.success_probability, r.interval.low, r.interval.high);
  for (const auto& [reason, count] : r.failures) std::cout << fmt::format("  failed      {:>5}  {}\n", count, reason);
  if (std::isfinite(r.worst_miss)) std::cout << fmt::format("  worst miss  {:.4f} m from the bar\n", r.worst_miss);
  std::cout << fmt::format("  peaks       |v_r| p50 {:.2f} p95 {:.2f} max {:.2f} V; |theta2_dot| p50 {:.2f} p95 {:.2f} max {:.2f} rad/s\n",
                           r.peak_voltage.p50, r.peak_voltage.p95, r.peak_voltage.max, r.peak_elbow_speed.p50,
                           r.peak_elbow_speed.p95, r.peak_elbow_speed.max);
  if (r.percentile_samples < r.samples) std::cout << fmt::format("              (p50 and p95 of {}; max of every sample)\n", percentiles_from);
  std::cout << fmt::format("  time        {:.2f} s on {} thread{} x {} rank{} ({:.0f} samples/s)\n", r.wall_seconds, o.threads,
                           o.threads == 1 ? "" : "s", study::Place().size, study::Place().size == 1 ? "" : "s", r.wall_seconds > 0 ? static_cast<double>(r.samples) / r.wall_seconds : 0.0);
  if (r.work.resumed > 0) std::cout << fmt::format("  resumed     {} samples from {}\n", r.work.resumed, o.results);
  if (!o.output.empty()) std::cout << fmt::format("  wrote       {}\n", o.output);
  return 0;
}

}  // namespace

Runner AddVerifyCommand(CLI::App& app) {
  auto o = std::make_shared<VerifyFlags>();
  CLI::App* cmd = app.add_subcommand("verify", "Success probability of a config over sampled robots, through the runtime");
  cmd->add_option("config", o->config, "controller config (YAML)")->required();
  cmd->add_option("--uncertainty", o->uncertainty, "uncertainty file (YAML)")->required();
  cmd->add_option("--model", o->model, "the robot's nominal model (default: the config's)");
  cmd->add_option("--samples", o->samples, "number of sampled robots")->capture_default_str();
  cmd->add_option("--first-sample", o->first_sample, "index of the first sample (a robust design used 0 ..)")->capture_default_str();
  cmd->add_option("--start", o->start, "ceiling or hanging")->capture_default_str();
  cmd->add_option("--rungs", o->rungs, "rungs each task must complete")->capture_default_str();
  cmd->add_option("-j,--threads", o->threads, "worker threads")->capture_default_str();
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->add_option("-o,--output", o->output, "write one CSV row per sample here");
  cmd->add_option("--results", o->results, "append each finished sample here; started again, skip what it holds");
  return [o] { return RunVerify(*o); };
}

}  // namespace brachio::cli
