// brachio: gait design workbench for two-link brachiating robots. Parses, calls the library,
// prints. Bad input prints one `error:` line and exits 2.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/common/exit_status.h"
#include "brachio/common/suggest.h"
#include "brachio/common/version.h"
#include "brachio/io/atomic_file.h"
#include "cli_util.h"
#include "brachio/study/distributed.h"
#include "commands.h"

namespace {

// The options that name a file a command writes: given as `-`, it goes to the standard output.
constexpr const char* kFileOutputs[] = {"output", "plot", "table", "log", "results", "mjcf", "urdf"};

// The file outputs of the command line given as `-`, by flag ("--output"), deepest command first.
std::vector<std::string> OutputsToStdout(const CLI::App& app) {
  std::vector<std::string> flags;
  for (const CLI::App* sub : app.get_subcommands()) {
    for (const std::string& f : OutputsToStdout(*sub)) flags.push_back(f);
  }
  for (const CLI::Option* o : app.get_options()) {
    if (o->count() == 0) continue;
    for (const char* name : kFileOutputs) {
      if (!o->check_lname(name)) continue;
      for (const std::string& value : o->results()) {
        if (value == "-") flags.push_back(std::string("--") + name);
      }
    }
  }
  return flags;
}

}  // namespace

namespace {

// `text` as the footer of `app`'s help and of every subcommand's, however deep.
void SetFooter(CLI::App& app, const char* text) {
  app.footer(text);
  for (CLI::App* sub : app.get_subcommands({})) SetFooter(*sub, text);
}

int Main(int argc, char** argv) {
  CLI::App app{"brachio: target-dynamics gait design for two-link brachiating robots", "brachio"};
  app.set_version_flag("--version", fmt::format("brachio {} ({})", brachio::Version(), brachio::GitRevision()));
  app.require_subcommand(1);
  std::string command_line = "brachio";
  for (int i = 1; i < argc; ++i) command_line += std::string(" ") + argv[i];
  // Every subcommand, in the order --help lists them.
  const std::vector<std::pair<std::string, brachio::cli::Runner>> commands = {
      {"model", brachio::cli::AddModelCommand(app, command_line)},
      {"simulate", brachio::cli::AddSimulateCommand(app)},
      {"design", brachio::cli::AddDesignCommand(app, command_line)},
      {"config", brachio::cli::AddConfigCommand(app)},
      {"map", brachio::cli::AddMapCommand(app)},
      {"study", brachio::cli::AddStudyCommand(app, command_line)},
      {"run", brachio::cli::AddRunCommand(app, command_line)},
      {"verify", brachio::cli::AddVerifyCommand(app)},
      {"identify", brachio::cli::AddIdentifyCommand(app, command_line)},
      {"animate", brachio::cli::AddAnimateCommand(app)},
      {"crosscheck", brachio::cli::AddCrosscheckCommand(app)},
      {"formats", brachio::cli::AddFormatsCommand(app)},
  };
  SetFooter(app, brachio::kExitStatusHelp);  // every --help ends with the exit status table
  const auto known = [&](const std::string& name) {
    for (const auto& c : commands) {
      if (c.first == name) return true;
    }
    return false;
  };
  if (argc > 1 && argv[1][0] != '-' && !known(argv[1])) {
    std::string names;
    for (const auto& c : commands) names += (names.empty() ? "" : ", ") + c.first;
    std::vector<std::string> command_names;
    for (const auto& c : commands) command_names.push_back(c.first);
    std::fprintf(stderr, "error: %s: unknown command%s (expected one of %s; see --help)\n",
                 brachio::cli::Printable(argv[1]).c_str(), brachio::DidYouMean(argv[1], command_names).c_str(),
                 names.c_str());
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::CallForVersion&) {
    std::cout << app.version() << "\n";
    return 0;
  } catch (const brachio::InputError& e) {
    // A flag's value refused by its parser (a quantity in the wrong unit).
    std::fprintf(stderr, "error: %s\n", brachio::cli::Printable(e.text()).c_str());
    return 2;
  } catch (const CLI::ParseError& e) {
    // Subcommand help arrives as CallForHelp from the subcommand too.
    if (e.get_exit_code() == 0) {
      for (const CLI::App* sub : app.get_subcommands()) {
        std::cout << sub->help();
        return 0;
      }
      std::cout << app.help();
      return 0;
    }
    std::fprintf(stderr, "error: %s\n", brachio::cli::Printable(brachio::cli::DescribeParseError(app, e)).c_str());
    return 2;
  }
  // `-o -`: the output's data alone on stdout, the command's own messages on stderr.
  const std::vector<std::string> to_stdout = OutputsToStdout(app);
  if (to_stdout.size() > 1) {
    std::fprintf(stderr, "error: %s: '-' (the standard output) is already taken by %s; name a file\n", to_stdout[1].c_str(),
                 to_stdout[0].c_str());
    return 2;
  }
  if (!to_stdout.empty()) brachio::io::SendSummaryToStderr();
  try {
    for (const CLI::App* sub : app.get_subcommands()) {
      for (const auto& c : commands) {
        if (c.first == sub->get_name()) return c.second();
      }
    }
  } catch (const brachio::InputError& e) {
    std::fprintf(stderr, "error: %s\n", brachio::cli::Printable(e.text()).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", brachio::cli::Printable(e.what()).c_str());
    return brachio::kExitInternal;
  }
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  // Under `mpirun -np N` (N > 1) every rank runs this; only `verify`, `map` and `study` share their work across
  // the ranks (study/distributed.h). Rank 0 speaks and writes; the others are silent, and leave
  // any other command to rank 0 alone.
  const brachio::study::JobPlace place = brachio::study::StartMpi(&argc, &argv);
  int code = 0;
  if (place.rank > 0) {
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr)) return 1;
    const bool shared =
        argc > 1 && (std::string(argv[1]) == "verify" || std::string(argv[1]) == "map" || std::string(argv[1]) == "study");
    code = shared ? Main(argc, argv) : 0;
  } else {
    code = Main(argc, argv);
  }
  brachio::study::EndMpi();
  return code;
}
