// brachio: gait design workbench for two-link brachiating robots. Parses, calls the library,
// prints. Bad input prints one `error:` line and exits 2.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "brachio/common/error.h"
#include "brachio/common/version.h"
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"brachio: target-dynamics gait design for two-link brachiating robots", "brachio"};
  app.set_version_flag("--version", fmt::format("brachio {} ({})", brachio::Version(), brachio::GitRevision()));
  app.require_subcommand(1);
  brachio::cli::Runner runner;
  const brachio::cli::Runner model = brachio::cli::AddModelCommand(app);
  const brachio::cli::Runner simulate = brachio::cli::AddSimulateCommand(app);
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
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  try {
    for (const CLI::App* sub : app.get_subcommands()) {
      if (sub->get_name() == "model") return model();
      if (sub->get_name() == "simulate") return simulate();
    }
  } catch (const brachio::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", e.what());
    return 1;
  }
  return 2;
}
