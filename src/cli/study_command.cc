// `brachio study FILE [-o DIR]`: run a sweep described in a study file, on threads and MPI
// ranks, resumable from the results file in its output folder.
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "brachio/common/exit_status.h"
#include "brachio/common/error.h"
#include "brachio/common/stop_signals.h"
#include "brachio/design/swingup.h"
#include "brachio/study/distributed.h"
#include "brachio/study/study.h"
#include "bounded_work.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {
struct StudyOptions {
  std::string file;
  std::string output;
  long max_rollouts = design::kDefaultMaxRollouts;
  int threads = 0;
  std::string command_line;
};

int Run(const StudyOptions& o) {
  const study::Study s = study::LoadStudy(o.file);
  if (o.max_rollouts < 1) throw InputError("--max-rollouts", "", fmt::format("{}: expected at least 1", o.max_rollouts));
  if (o.threads < 0 || o.threads > 256) throw InputError("-j", "", fmt::format("{}: expected 1 to 256 threads", o.threads));
  const study::StudyWork work = study::EstimateWork(s);
  if (work.rollouts > o.max_rollouts) {
    throw InputError(o.file, work.fields.empty() ? "parameters" : work.fields,
                     fmt::format("{} rollouts, about {:.0f} s, is more than the bound of {}; raise it with --max-rollouts",
                                 work.rollouts, work.seconds, o.max_rollouts));
  }
  const std::string dir = o.output.empty() ? "out/" + s.name : o.output;
  const study::Progress progress = [](int done, int total, const std::string& label) { DrawProgress(done, total, label); };
  StopOnSignals stop;  // SIGINT, SIGTERM, SIGHUP: the items in flight finish, then the study stops
  study::WorkHooks hooks;
  hooks.stop = &stop.flag();
  hooks.estimate = [&s](const study::WorkEstimate& e) {
    PrintEstimate("study " + s.name, {"work item", "work items"}, e);
  };
  const study::StudyResult r = study::RunStudy(s, dir, o.command_line, progress, o.threads, hooks);
  if (!r.work.here) return 0;  // an MPI rank other than 0: its items went to rank 0
  if (r.work.stopped()) {
    PrintStopped({"work item", "work items"}, r.work, r.items, dir + "/" + study::kResultsName);
    return kExitTaskFailed;
  }
  std::cout << fmt::format("brachio study {}: {} points, {} converged, {:.2f} s on {} rank{}", s.name, r.points, r.converged,
                           r.wall_seconds, study::Place().size, study::Place().size == 1 ? "" : "s");
  if (r.work.resumed > 0) {
    std::cout << fmt::format(", {} work items resumed from {}/{}", r.work.resumed, dir, study::kResultsName);
  }
  std::cout << "\n";
  for (const auto& w : r.written) std::cout << fmt::format("  wrote {}\n", w);
  return r.converged == r.points ? kExitCompleted : kExitTaskFailed;
}
}  // namespace

Runner AddStudyCommand(CLI::App& app, const std::string& command_line) {
  auto o = std::make_shared<StudyOptions>();
  o->command_line = command_line;
  CLI::App* cmd = app.add_subcommand("study", "Run a sweep described in a study file (studies/*.yaml)");
  cmd->add_option("FILE", o->file, "study file")->required();
  cmd->add_option("-o,--output", o->output, "output folder (default: out/<study name>)");
  cmd->add_option("-j,--threads", o->threads, "worker threads per process (default: the study's)");
  cmd->add_option("--max-rollouts", o->max_rollouts, "refuse studies of more rollouts than this")->capture_default_str();
  return [o] { return Run(*o); };
}

}  // namespace brachio::cli
