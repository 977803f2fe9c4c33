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
#include "brachio/common/suggest.h"
#include "brachio/common/version.h"
#include "cli_util.h"
#include "brachio/study/distributed.h"
#include "commands.h"

namespace {

// The option called `name` on the command line's subcommands (deepest first), or nullptr.
const CLI::Option* FindOption(const CLI::App& app, const std::string& name) {
  for (const CLI::App* sub : app.get_subcommands()) {
    if (const CLI::Option* o = FindOption(*sub, name)) return o;
  }
  return app.get_option_no_throw(name);
}

// The subcommand the command line chose (the deepest), or the app itself.
const CLI::App& ChosenCommand(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands()) return ChosenCommand(*sub);
  return app;
}

// Every spelling of the options of `command` ("--tolerance", "-o", "--output").
std::vector<std::string> OptionNames(const CLI::App& command) {
  std::vector<std::string> names;
  for (const CLI::Option* o : command.get_options()) {
    for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
    for (const std::string& s : o->get_snames()) names.push_back("-" + s);
  }
  return names;
}

// What CLI11 could not place: the first unknown option (before any value it was given), with the
// chosen command's option nearest to it; else the first argument nothing takes.
std::string DescribeExtras(const CLI::App& app) {
  const CLI::App& command = ChosenCommand(app);
  const std::vector<std::string> extras = app.remaining(true);
  for (const std::string& arg : extras) {
    if (arg.size() < 2 || arg[0] != '-' || (arg[1] >= '0' && arg[1] <= '9') || arg[1] == '.') continue;
    const std::string option = arg.substr(0, arg.find('='));
    return option + ": unknown option" + brachio::DidYouMean(option, OptionNames(command)) + " (see --help)";
  }
  const std::string first = extras.empty() ? std::string("?") : extras.front();
  return "'" + first + "': unexpected argument (see --help)";
}

// CLI11's messages, in the project's `error: <flag>: <what>` form where they name a flag.
std::string DescribeParseError(const CLI::App& app, const CLI::ParseError& e) {
  const int code = e.get_exit_code();
  const std::string message = e.what();
  if (code == static_cast<int>(CLI::ExitCodes::RequiredError)) {
    // "--spacing is required": say what is expected.
    const auto space = message.find(' ');
    const std::string flag = message.substr(0, space);
    if (const CLI::Option* o = FindOption(app, flag)) {
      return flag + ": missing (required: " + o->get_description() + ")";
    }
  }
  if (code == static_cast<int>(CLI::ExitCodes::ExtrasError)) return DescribeExtras(app);
  if (code == static_cast<int>(CLI::ExitCodes::ConversionError)) {
    // "Could not convert: --omega = abc"
    const auto colon = message.find(": ");
    const auto equals = message.find(" = ");
    if (colon != std::string::npos && equals != std::string::npos && equals > colon) {
      const std::string flag = message.substr(colon + 2, equals - colon - 2);
      const CLI::Option* o = FindOption(app, flag);
      const bool integer = o && o->get_type_name().find("INT") != std::string::npos;
      return flag + ": '" + message.substr(equals + 3) + "' is not a valid value (expected " +
             (integer ? "an integer" : "a number") + ")";
    }
  }
  if (code == static_cast<int>(CLI::ExitCodes::ArgumentMismatch)) {
    const auto colon = message.find(": ");
    if (colon != std::string::npos) return message.substr(0, colon) + ": given more than once or with the wrong number of values";
  }
  return message;
}

}  // namespace

namespace {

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
    std::fprintf(stderr, "error: %s\n", brachio::cli::Printable(DescribeParseError(app, e)).c_str());
    return 2;
  }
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
    return 1;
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
