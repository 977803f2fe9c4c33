// `brachio study FILE [-o DIR]`: run a sweep described in a study file.
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "brachio/common/error.h"
#include "brachio/design/swingup.h"
#include "brachio/study/study.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {
struct StudyOptions {
  std::string file;
  std::string output;
  long max_rollouts = design::kDefaultMaxRollouts;
  std::string command_line;
};

int Run(const StudyOptions& o) {
  const study::Study s = study::LoadStudy(o.file);
  if (o.max_rollouts < 1) throw InputError("--max-rollouts", "", fmt::format("{}: expected at least 1", o.max_rollouts));
  const study::StudyWork work = study::EstimateWork(s);
  if (work.rollouts > o.max_rollouts) {
    throw InputError(o.file, "parameters",
                     fmt::format("{} rollouts, about {:.0f} s, is more than the bound of {}; raise it with --max-rollouts",
                                 work.rollouts, work.seconds, o.max_rollouts));
  }
  const std::string dir = o.output.empty() ? "out/" + s.name : o.output;
  const study::Progress progress = [](int done, int total, const std::string& label) { DrawProgress(done, total, label); };
  const study::StudyResult r = study::RunStudy(s, dir, o.command_line, progress);
  std::cout << fmt::format("brachio study {}: {} points, {} converged, {:.2f} s\n", s.name, r.points, r.converged,
                           r.wall_seconds);
  for (const auto& w : r.written) std::cout << fmt::format("  wrote {}\n", w);
  return r.converged == r.points ? 0 : 1;
}
}  // namespace

Runner AddStudyCommand(CLI::App& app, const std::string& command_line) {
  auto o = std::make_shared<StudyOptions>();
  o->command_line = command_line;
  CLI::App* cmd = app.add_subcommand("study", "Run a sweep described in a study file (studies/*.yaml)");
  cmd->add_option("FILE", o->file, "study file")->required();
  cmd->add_option("-o,--output", o->output, "output folder (default: out/<study name>)");
  cmd->add_option("--max-rollouts", o->max_rollouts, "refuse studies of more rollouts than this")->capture_default_str();
  return [o] { return Run(*o); };
}

}  // namespace brachio::cli
