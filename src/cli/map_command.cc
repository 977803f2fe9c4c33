// `brachio map swingup`: a grid of swing-up gains evaluated in parallel.
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "brachio/common/exit_status.h"
#include "brachio/common/error.h"
#include "brachio/common/stop_signals.h"
#include "brachio/design/problem.h"
#include "brachio/design/swingup_report.h"
#include "brachio/io/csv.h"
#include "brachio/io/plot.h"
#include "brachio/study/capture_map.h"
#include "brachio/study/distributed.h"
#include "bounded_work.h"
#include "cli_util.h"
#include "commands.h"
#include "design_flags.h"

namespace brachio::cli {
namespace {

struct MapFlags {
  DesignFlags problem;  // the swing-up problem's flags (spacing, models, kick, ...)
  std::string ke_grid;
  std::string ratio_grid;
  int threads = 2;
  long max_rollouts = design::kDefaultMaxRollouts;
  std::string results;
};

// An A:B:N grid of a positive gain.
std::vector<double> ParsePositiveGrid(const std::string& text, const std::string& flag, Unit unit) {
  const std::vector<double> grid = ParseGrid(text, flag, 1000, unit);
  if (!(grid.front() > 0.0)) throw InputError(flag, "", fmt::format("'{}': the grid must start above 0", text));
  return grid;
}

int RunMap(const MapFlags& o) {
  const DesignFlags& f = o.problem;
  const auto ke = ParsePositiveGrid(o.ke_grid, "--ke", Unit::kSecondPerRadian2);
  const auto ratio = ParsePositiveGrid(o.ratio_grid, "--energy-ratio", Unit::kDimensionless);
  if (o.threads < 1 || o.threads > 256) throw InputError("-j", "", fmt::format("{}: expected 1 to 256 threads", o.threads));
  if (o.max_rollouts < 1) throw InputError("--max-rollouts", "", fmt::format("{}: expected at least 1", o.max_rollouts));
  RequireOutputDirectory(f.output, "--output");
  RequireOutputDirectory(f.plot, "--plot");
  if (!f.plot.empty()) {
    io::TerminalFor(f.plot, "--plot");
    if (!io::GnuplotAvailable()) throw InputError("--plot", "", "gnuplot is not installed (Debian package gnuplot-nox)");
  }
  design::DesignProblem p;
  p.kind = design::ProblemKind::kSwingUp;
  p.ke = ke.front();
  p.energy_ratio = ratio.front();
  FieldFlags flags(p.Origin());
  p = ApplyFlags(p, f, flags);
  return flags.Translate([&]() -> int {
    design::Validate(p);
    const design::ProblemModels m = design::LoadModels(p);
    double ladder_omega = 0.0;
    const design::SwingUpProblem base = design::SwingUpProblemOf(p, m, ladder_omega);
    // Bounded work: a grid beyond the bound is refused with what it would cost.
    const long rollouts = static_cast<long>(ke.size() * ratio.size());
    if (rollouts > o.max_rollouts) {
      throw InputError("--ke/--energy-ratio", "",
                       fmt::format("{} x {} = {} rollouts, about {:.0f} s on {} threads ({:.1f} ms each), is more than the "
                                   "bound of {}; raise it with --max-rollouts",
                                   ke.size(), ratio.size(), rollouts,
                                   static_cast<double>(rollouts) * design::EstimatedRolloutSeconds(base) / o.threads,
                                   o.threads, 1e3 * design::EstimatedRolloutSeconds(base), o.max_rollouts));
    }
    const design::MapProgress progress = [](std::size_t done, std::size_t total) {
      DrawProgress(static_cast<long>(done), static_cast<long>(total));  // at most every 50 ms (study::RunItems)
    };
    RequireOutputDirectory(o.results, "--results");
    StopOnSignals stop;  // SIGINT, SIGTERM, SIGHUP: the cells in flight finish, then the map stops
    study::WorkHooks hooks;
    hooks.stop = &stop.flag();
    hooks.estimate = [](const study::WorkEstimate& e) { PrintEstimate("map swingup", {"rollout", "rollouts"}, e); };
    study::WorkEnd work;
    const design::CaptureMap map =
        study::EvaluateCaptureMapDistributed(base, ke, ratio, o.threads, progress, o.results, hooks, &work);
    if (!work.here) return kExitCompleted;  // an MPI rank other than 0: its cells went to rank 0
    if (work.stopped()) {
      PrintStopped({"rollout", "rollouts"}, work, rollouts, o.results);
      return kExitTaskFailed;
    }
    const long resumed = work.resumed;
    if (!f.plot.empty()) {
      design::PlotCaptureMap(map, f.plot,
                             fmt::format("swing-up capture map: {} at d = {} m, omega {:.4f} rad/s, kick {}", m.plant.name,
                                         base.spacing, base.omega,
                                         base.kick.IsPulse() ? fmt::format("{} V x {} s", base.kick.voltage, base.kick.duration)
                                                             : fmt::format("{} rad/s", base.kick.speed)));
    }
    io::WriteCsv(f.output, design::CaptureMapTable(map));  // after the figure, which can fail
    std::size_t captured = 0, consistent = 0;
    for (const auto& c : map.cells) {
      captured += c.captured;
      consistent += c.capture_consistent;
    }
    if (f.json) {
      std::cout << nlohmann::json({{"rollouts", map.cells.size()}, {"wall_seconds", map.wall_seconds}, {"threads", o.threads}, {"ranks", study::Place().size}, {"resumed", resumed},
                                   {"ranks", study::Place().size}, {"resumed", resumed}, {"captured", captured}, {"capture_consistent", consistent}, {"omega", base.omega},
                                   {"spacing", base.spacing}, {"model", m.plant.name}, {"output", f.output}})
                       .dump(2)
                << "\n";
    } else {
      std::cout << fmt::format("brachio map swingup: {} x {} designs on {} at d = {} m: {} capture, {} capture-consistent; "
                               "{:.2f} s on {} threads\n  wrote {}\n",
                               ke.size(), ratio.size(), m.plant.name, base.spacing, captured, consistent, map.wall_seconds,
                               o.threads, f.output);
      if (!f.plot.empty()) std::cout << fmt::format("  wrote {}\n", f.plot);
    }
    return kExitCompleted;
  });
}

}  // namespace

Runner AddMapCommand(CLI::App& app) {
  auto o = std::make_shared<MapFlags>();
  CLI::App* map = app.add_subcommand("map", "Capture maps");
  map->require_subcommand(1);
  CLI::App* cmd = map->add_subcommand("swingup", "Evaluate a grid of swing-up gains in parallel");
  DesignFlags& f = o->problem;
  cmd->add_option("--spacing", f.spacing, "distance to the target bar, m (default 0.6)")->type_name(QuantityTypeName(Unit::kMeter));
  cmd->add_option("--model", f.model, "plant model: preset name or YAML path (default table1)");
  cmd->add_option("--controller-model", f.controller_model, "model the law cancels (default: the plant's)");
  AddQuantityOption(cmd, "--tolerance", f.tolerance, Unit::kMeter, "capture tolerance, m (default 0.02)");
  cmd->add_flag("--json", f.json, "print JSON");
  AddSwingUpFlags(cmd, f, /*gains=*/false);
  cmd->add_option("--ke", o->ke_grid, "grid A:B:N of K_e, s/rad^2")->required();
  cmd->add_option("--energy-ratio", o->ratio_grid, "grid A:B:N of R")->required();
  cmd->add_option("-j,--threads", o->threads, "worker threads")->capture_default_str();
  cmd->add_option("--max-rollouts", o->max_rollouts, "refuse grids of more rollouts than this")->capture_default_str();
  cmd->add_option("--results", o->results, "append each finished cell here; started again, skip what it holds");
  cmd->add_option("-o,--output", f.output, "write the map CSV here")->required();
  cmd->add_option("--plot", f.plot, "write heat maps (.svg or .png) here");
  return [o] { return RunMap(*o); };
}

}  // namespace brachio::cli
