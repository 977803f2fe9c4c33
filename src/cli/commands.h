#pragma once
// The `brachio` command's subcommands. Each registers its options on a CLI11 app and returns
// the function that runs it (exit code 0 success, 1 run failed, 2 bad input).

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace brachio::cli {

using Runner = std::function<int()>;

/// `model show|import|export`; `command_line` is recorded in an imported model's provenance.
Runner AddModelCommand(CLI::App& app, const std::string& command_line);
Runner AddCrosscheckCommand(CLI::App& app);
Runner AddSimulateCommand(CLI::App& app);
/// `design FILE`, `design ladder`, `design swingup`; `command_line` is recorded in the
/// provenance of the configs they write.
Runner AddDesignCommand(CLI::App& app, const std::string& command_line);
Runner AddConfigCommand(CLI::App& app);
Runner AddStudyCommand(CLI::App& app, const std::string& command_line);
Runner AddMapCommand(CLI::App& app);
Runner AddRunCommand(CLI::App& app, const std::string& command_line);
Runner AddAnimateCommand(CLI::App& app);
Runner AddVerifyCommand(CLI::App& app);
/// `identify LOG ... --model BASE`; `command_line` is recorded in the identified model's provenance.
Runner AddIdentifyCommand(CLI::App& app, const std::string& command_line);
/// `formats`: the file formats' reference.
Runner AddFormatsCommand(CLI::App& app);

}  // namespace brachio::cli
