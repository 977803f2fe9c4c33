// `brachio design swingup` and `brachio map swingup`: swing-up gains that capture the next bar.
#include <fmt/format.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>

#include "brachio/common/error.h"
#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/swingup.h"
#include "brachio/design/swingup_report.h"
#include "brachio/io/csv.h"
#include "brachio/io/plot.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct SwingUpOptions {
  double spacing = 0.6;
  std::string model = "table1";
  std::string controller_model;
  std::optional<double> omega;
  std::optional<double> ke;
  std::optional<double> energy_ratio;
  bool search = false;
  std::string objective = "time";
  std::optional<double> kick_speed;
  std::optional<double> kick_voltage;
  std::optional<double> kick_duration;
  double tolerance = 0.02;
  double horizon = 15.0;
  std::string side = "either";
  std::string ke_range = "0.01:1.5";
  std::string ratio_range = "0.9:1.3";
  unsigned seed = 1;
  bool json = false;
  std::string output;
  // map only
  std::string ke_grid;
  std::string ratio_grid;
  int threads = 2;
  std::string plot;
  std::string command_line;
};

// A:B bounds with 0 < A < B.
std::vector<double> ParseBounds(const std::string& text, const std::string& flag) {
  const std::vector<double> parts = ParseNumberList(text, ':', flag, "A:B with 0 < A < B");
  if (parts.size() != 2 || !(parts[0] > 0.0) || !(parts[1] > parts[0])) {
    throw InputError(flag, "", fmt::format("'{}': expected A:B with 0 < A < B", text));
  }
  return parts;
}

// An A:B:N grid of a positive gain.
std::vector<double> ParsePositiveGrid(const std::string& text, const std::string& flag) {
  const std::vector<double> grid = ParseGrid(text, flag, 1000);
  if (!(grid.front() > 0.0)) throw InputError(flag, "", fmt::format("'{}': the grid must start above 0", text));
  return grid;
}

// The problem from the flags; ω defaults to the ladder design for the same spacing and model.
design::SwingUpProblem MakeProblem(const SwingUpOptions& o, model::RobotModel& plant, model::RobotModel& controller,
                                   double& ladder_omega) {
  plant = LoadModelFor("--model", o.model);
  controller = o.controller_model.empty() ? plant : LoadModelFor("--controller-model", o.controller_model);
  design::SwingUpProblem p;
  p.plant = plant.parameters;
  p.controller = controller.parameters;
  p.limits = plant.limits;
  p.spacing = o.spacing;
  p.tolerance = o.tolerance;
  p.horizon = o.horizon;
  p.side = design::ParseCaptureSide(o.side, "--side");
  if (o.kick_voltage || o.kick_duration) {
    if (o.kick_speed) throw InputError("--kick-speed", "", "give either --kick-speed or --kick-voltage/--kick-duration");
    if (!o.kick_voltage || !o.kick_duration) {
      throw InputError(o.kick_voltage ? "--kick-duration" : "--kick-voltage", "", "missing: a pulse needs both --kick-voltage V and --kick-duration T");
    }
    if (!(*o.kick_duration > 0.0)) throw InputError("--kick-duration", "", "must be > 0 s");
    p.kick.voltage = *o.kick_voltage;
    p.kick.duration = *o.kick_duration;
  } else {
    p.kick.speed = o.kick_speed ? *o.kick_speed : 0.5;
  }
  if (o.ke) p.ke = *o.ke;
  if (o.energy_ratio) p.energy_ratio = *o.energy_ratio;
  const double reach = plant.parameters.l1 + plant.parameters.l2;
  if (!(o.spacing > 0.0 && o.spacing < reach)) {
    throw InputError("--spacing", "", fmt::format("{} m is unreachable: expected 0 < d < l1 + l2 = {} m",
                                                  FormatNumber(o.spacing), FormatNumber(reach)));
  }
  // The ladder ω to continue with, and the swing-up ω unless given.
  design::LadderProblem ladder;
  ladder.plant = plant.parameters;
  ladder.controller = controller.parameters;
  ladder.limits = plant.limits;
  ladder.spacing = o.spacing;
  const design::LadderDesign ld = design::DesignLadder(ladder, {});
  ladder_omega = ld.report.converged() ? ld.omega : 0.0;
  if (o.omega) {
    p.omega = *o.omega;
  } else if (ld.report.converged()) {
    p.omega = ld.omega;
  } else {
    throw InputError("--omega", "", fmt::format("no ladder design for d = {} m on {} ({}); give --omega", o.spacing,
                                                plant.name, ld.report.message));
  }
  design::ValidateSwingUp(p);
  return p;
}

void PrintEvaluation(const design::SwingUpEvaluation& e, const model::Limits& limits) {
  if (e.captured) {
    std::cout << fmt::format("  capture          {} bar at t = {:.4f} s after {} swing{}, gripper speed {:.3f} m/s{}\n",
                             e.side > 0 ? "front" : "rear", e.capture_time, e.swings, e.swings == 1 ? "" : "s",
                             e.capture_speed, e.capture_consistent ? "" : "  (NOT capture-consistent: a limit is exceeded)");
  } else {
    std::cout << fmt::format("  capture          none within {:.3g} s{}; closest approach {:.4f} m at t = {:.3f} s\n", e.t_end,
                             e.joint_limit_reached ? " (stopped at the theta2 limit)" : "", e.min_miss, e.min_miss_time);
  }
  std::cout << fmt::format("  peaks            |v_r| {:.3f} V (limit {}{}), |theta2_dot| {:.3f} rad/s (limit {:.3f}{})\n",
                           e.peak_voltage, limits.voltage, e.voltage_exceeded ? ", EXCEEDED" : "", e.peak_elbow_speed,
                           limits.elbow_speed, e.elbow_speed_exceeded ? ", EXCEEDED" : "");
}

int RunDesign(const SwingUpOptions& o) {
  model::RobotModel plant, controller;
  double ladder_omega = 0.0;
  if (o.search && (o.ke || o.energy_ratio)) throw InputError("--search", "", "give either --search or --ke/--energy-ratio");
  if (!o.search && !o.ke) throw InputError("--ke", "", "missing: give --ke K [--energy-ratio R] or --search");
  RequireOutputDirectory(o.output, "--output");
  design::SwingUpSearchOptions so;
  so.objective = design::ParseSwingUpObjective(o.objective, "--objective");
  const auto ke_range = ParseBounds(o.ke_range, "--ke-range");
  const auto ratio_range = ParseBounds(o.ratio_range, "--ratio-range");
  so.ke_min = ke_range[0];
  so.ke_max = ke_range[1];
  so.ratio_min = ratio_range[0];
  so.ratio_max = ratio_range[1];
  so.seed = o.seed;

  SwingUpOptions resolved = o;
  if (!o.output.empty() && (o.side == "either" || o.side == "front")) resolved.side = "front";
  const design::SwingUpProblem p = MakeProblem(resolved, plant, controller, ladder_omega);
  if (!o.output.empty()) {
    // What is designed is what runs: the runtime kicks with a voltage pulse and swings toward
    // the bar ahead, so a config is designed that way.
    if (!p.kick.IsPulse()) {
      throw InputError("--output", "", "a config needs a voltage-pulse kick the runtime can apply: add --kick-voltage V --kick-duration T");
    }
    if (p.side != design::CaptureSide::kFront) throw InputError("--side", "", "a config swings toward the bar ahead: use --side front");
  }
  design::SwingUpDesign d;
  if (o.search) {
    d = design::SearchSwingUp(p, so);
  } else {
    const auto start = std::chrono::steady_clock::now();
    d.ke = p.ke;
    d.energy_ratio = p.energy_ratio;
    d.evaluation = design::EvaluateSwingUp(p);
    d.rollouts = 1;
    d.report.status = d.evaluation.capture_consistent ? design::SolverStatus::kConverged : design::SolverStatus::kNoSolution;
    d.report.message = d.evaluation.capture_consistent ? "the design captures the bar within the limits"
                                                       : "the design is not capture-consistent";
    d.report.residual = d.evaluation.min_miss;
    d.report.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  const bool ok = d.report.converged();
  if (o.json) {
    nlohmann::json j = design::SwingUpEvaluationJson(d.evaluation);
    j["ke"] = d.ke;
    j["energy_ratio"] = d.energy_ratio;
    j["omega"] = p.omega;
    j["ladder_omega"] = ladder_omega;
    j["spacing"] = p.spacing;
    j["model"] = plant.name;
    j["status"] = design::SolverStatusName(d.report.status);
    j["message"] = d.report.message;
    j["solve_seconds"] = d.report.solve_seconds;
    j["rollouts"] = d.rollouts;
    if (o.search) {
      j["objective"] = o.objective;
      j["refined"] = d.refined;
      j["exact_capture_time"] = d.refined ? nlohmann::json(d.exact_capture_time) : nlohmann::json(nullptr);
      j["exact_capture_error"] = d.refined ? nlohmann::json(d.exact_capture_error) : nlohmann::json(nullptr);
      j["margin"] = d.margin;
      j["global"] = {{"status", design::SolverStatusName(d.global.status)}, {"evaluations", d.global.iterations}, {"message", d.global.message}};
      j["local"] = {{"status", design::SolverStatusName(d.local.status)}, {"evaluations", d.local.iterations}, {"message", d.local.message}};
      j["refinement"] = {{"status", design::SolverStatusName(d.refinement.status)}, {"iterations", d.refinement.iterations}, {"message", d.refinement.message}};
    }
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << fmt::format("brachio design swingup: d = {} m on {} ({}), omega {:.6f} rad/s, kick {}\n", p.spacing, plant.name,
                             o.search ? "search, objective " + o.objective : "one design", p.omega,
                             p.kick.IsPulse() ? fmt::format("{} V for {} s", p.kick.voltage, p.kick.duration)
                                              : fmt::format("theta_dot = {} rad/s", p.kick.speed));
    std::cout << fmt::format("  gains            K_e = {:.6g} s/rad^2, R = {:.6g} (E* = {:.4f} rad^2/s^2)\n", d.ke, d.energy_ratio,
                             d.energy_ratio * control::NominalPseudoEnergy(p.omega));
    PrintEvaluation(d.evaluation, plant.limits);
    if (o.search) {
      std::cout << fmt::format("  search           global {} evaluations, local {}, {} rollouts in all\n", d.global.iterations,
                               d.local.iterations, d.rollouts);
      std::cout << fmt::format("  refinement       {}\n", d.refinement.message);
      if (d.refined) {
        std::cout << fmt::format("  exact capture    t_c = {:.6f} s, gripper {:.2e} m from the bar\n", d.exact_capture_time,
                                 d.exact_capture_error);
      }
      if (so.objective == design::SwingUpObjective::kMargin) {
        std::cout << fmt::format("  margin           {:.3f} of the (K_e, R) box to the nearest failing design probed\n", d.margin);
      }
    }
    std::cout << fmt::format("  status           {}: {} ({:.3f} s)\n", design::SolverStatusName(d.report.status), d.report.message,
                             d.report.solve_seconds);
  }
  if (!ok) return 1;
  if (!o.output.empty()) {
    if (!(ladder_omega > 0.0)) throw InputError("--output", "", "no ladder omega to continue with for this spacing");
    config::ControllerConfig c;
    c.model = controller;
    c.law = config::LawKind::kSwingUp;
    c.swingup = {p.omega, d.ke, d.energy_ratio, p.pumping, p.kick.voltage, p.kick.duration};
    c.rungs.push_back({p.spacing, ladder_omega});
    c.capture_tolerance = p.tolerance;
    c.provenance = config::MakeProvenance(o.command_line);
    c.provenance.solver_status = design::SolverStatusName(d.report.status);
    c.provenance.residual = d.report.residual;
    c.provenance.condition = o.search ? "swingup-search-" + o.objective : "swingup-evaluation";
    config::SaveConfig(o.output, c);
    if (!o.json) std::cout << fmt::format("  wrote            {}\n", o.output);
  }
  return 0;
}

int RunMap(const SwingUpOptions& o) {
  model::RobotModel plant, controller;
  double ladder_omega = 0.0;
  if (o.ke_grid.empty()) throw InputError("--ke", "", "missing: expected a grid A:B:N");
  if (o.ratio_grid.empty()) throw InputError("--energy-ratio", "", "missing: expected a grid A:B:N");
  const auto ke = ParsePositiveGrid(o.ke_grid, "--ke");
  const auto ratio = ParsePositiveGrid(o.ratio_grid, "--energy-ratio");
  if (o.threads < 1 || o.threads > 256) throw InputError("-j", "", fmt::format("{}: expected 1 to 256 threads", o.threads));
  if (o.output.empty()) throw InputError("--output", "", "missing: -o map.csv");
  RequireOutputDirectory(o.output, "--output");
  RequireOutputDirectory(o.plot, "--plot");
  if (!o.plot.empty()) {
    io::TerminalFor(o.plot, "--plot");
    if (!io::GnuplotAvailable()) throw InputError("--plot", "", "gnuplot is not installed (Debian package gnuplot-nox)");
  }
  SwingUpOptions base = o;
  base.ke = ke.front();
  base.energy_ratio = ratio.front();
  const design::SwingUpProblem p = MakeProblem(base, plant, controller, ladder_omega);
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const design::MapProgress progress = [tty](std::size_t done, std::size_t total) {
    if (!tty || (done % 50 != 0 && done != total)) return;
    const std::size_t width = 30, filled = total ? done * width / total : width;
    std::fprintf(stderr, "\r[%s%s] %zu/%zu", std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), done, total);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
  const design::CaptureMap map = design::EvaluateCaptureMap(p, ke, ratio, o.threads, progress);
  if (!o.plot.empty()) {
    design::PlotCaptureMap(map, o.plot, fmt::format("swing-up capture map: {} at d = {} m, omega {:.4f} rad/s, kick {}", plant.name,
                                                    p.spacing, p.omega,
                                                    p.kick.IsPulse() ? fmt::format("{} V x {} s", p.kick.voltage, p.kick.duration)
                                                                     : fmt::format("{} rad/s", p.kick.speed)));
  }
  io::WriteCsv(o.output, design::CaptureMapTable(map));  // after the figure, which can fail
  std::size_t captured = 0, consistent = 0;
  for (const auto& c : map.cells) {
    captured += c.captured;
    consistent += c.capture_consistent;
  }
  if (o.json) {
    std::cout << nlohmann::json({{"rollouts", map.cells.size()}, {"wall_seconds", map.wall_seconds}, {"threads", o.threads},
                                 {"captured", captured}, {"capture_consistent", consistent}, {"omega", p.omega},
                                 {"spacing", p.spacing}, {"model", plant.name}, {"output", o.output}})
                     .dump(2)
              << "\n";
  } else {
    std::cout << fmt::format("brachio map swingup: {} x {} designs on {} at d = {} m: {} capture, {} capture-consistent; "
                             "{:.2f} s on {} threads\n  wrote {}\n",
                             ke.size(), ratio.size(), plant.name, p.spacing, captured, consistent, map.wall_seconds, o.threads,
                             o.output);
    if (!o.plot.empty()) std::cout << fmt::format("  wrote {}\n", o.plot);
  }
  return 0;
}

void AddCommonOptions(CLI::App* cmd, SwingUpOptions& o) {
  cmd->add_option("--spacing", o.spacing, "distance to the target bar, m")->capture_default_str();
  cmd->add_option("--model", o.model, "plant model: preset name or YAML path")->capture_default_str();
  cmd->add_option("--controller-model", o.controller_model, "model the law cancels (default: the plant's)");
  cmd->add_option("--omega", o.omega, "target frequency, rad/s (default: the ladder design for this spacing)");
  cmd->add_option("--kick-speed", o.kick_speed, "ideal elbow impulse leaving theta_dot = S rad/s (default 0.5)");
  cmd->add_option("--kick-voltage", o.kick_voltage, "voltage pulse V before the law starts");
  cmd->add_option("--kick-duration", o.kick_duration, "length of the pulse, s");
  cmd->add_option("--tolerance", o.tolerance, "capture tolerance, m")->capture_default_str();
  cmd->add_option("--horizon", o.horizon, "longest swing-up simulated, s")->capture_default_str();
  cmd->add_option("--side", o.side, "either | front | rear bar counts for capture")->capture_default_str();
  cmd->add_flag("--json", o.json, "print JSON");
}

}  // namespace

Runner AddSwingUpDesignCommand(CLI::App& design, const std::string& command_line) {
  auto o = std::make_shared<SwingUpOptions>();
  o->command_line = command_line;
  CLI::App* cmd = design.add_subcommand("swingup", "Evaluate or search swing-up gains (K_e, E*) for capture");
  AddCommonOptions(cmd, *o);
  cmd->add_option("--ke", o->ke, "energy-pumping gain K_e, s/rad^2");
  cmd->add_option("--energy-ratio", o->energy_ratio, "R, E* = R * E*_nom (default 1.1)");
  cmd->add_flag("--search", o->search, "search (K_e, R): NLopt global + local, then Ipopt exact capture");
  cmd->add_option("--objective", o->objective, "time | margin")->capture_default_str();
  cmd->add_option("--ke-range", o->ke_range, "search bounds A:B on K_e")->capture_default_str();
  cmd->add_option("--ratio-range", o->ratio_range, "search bounds A:B on R")->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of the search")->capture_default_str();
  cmd->add_option("-o,--output", o->output, "write the controller config (YAML) here");
  return [o] { return RunDesign(*o); };
}

Runner AddMapCommand(CLI::App& app) {
  auto o = std::make_shared<SwingUpOptions>();
  CLI::App* map = app.add_subcommand("map", "Capture maps");
  map->require_subcommand(1);
  CLI::App* cmd = map->add_subcommand("swingup", "Evaluate a grid of swing-up gains in parallel");
  AddCommonOptions(cmd, *o);
  cmd->add_option("--ke", o->ke_grid, "grid A:B:N of K_e")->required();
  cmd->add_option("--energy-ratio", o->ratio_grid, "grid A:B:N of R")->required();
  cmd->add_option("-j,--threads", o->threads, "worker threads")->capture_default_str();
  cmd->add_option("-o,--output", o->output, "write the map CSV here")->required();
  cmd->add_option("--plot", o->plot, "write heat maps (.svg or .png) here");
  return [o] { return RunMap(*o); };
}

}  // namespace brachio::cli
