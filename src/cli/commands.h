#pragma once
// The `brachio` command's subcommands. Each registers its options on a CLI11 app and returns
// the function that runs it (exit code 0 success, 1 run failed, 2 bad input).

#include <CLI/CLI.hpp>
#include <functional>

namespace brachio::cli {

using Runner = std::function<int()>;

Runner AddModelCommand(CLI::App& app);
Runner AddSimulateCommand(CLI::App& app);

}  // namespace brachio::cli
