// `brachio formats`: the reference of every file format brachio reads and writes, each table
// made from the format's own field description (docs/formats.md is this command's output).
#include <iostream>
#include <string>

#include "brachio/config/controller_config.h"
#include "brachio/design/problem.h"
#include "brachio/ident/identify.h"
#include "brachio/ident/motion_log.h"
#include "brachio/model/model_io.h"
#include "brachio/study/study.h"
#include "brachio/study/uncertainty.h"
#include "commands.h"

namespace brachio::cli {
namespace {

// Each format: its heading, what it is, and its table from the library.
struct Format {
  const char* title;
  const char* about;
  std::string (*table)();
};

const Format kFormats[] = {
    {"Robot model", "A preset name (`table1`, `acromonk`, ...) or a YAML file: `problems/models/`.",
     model::ModelFormatReference},
    {"Controller config", "What the runtime controller executes: written by `brachio design`, read by `config check`, "
                          "`simulate --config`, `run` and `verify`.",
     config::ConfigFormatReference},
    {"Design problem", "What `brachio design FILE` designs: `problems/paper-ladder-0.6.yaml`.",
     design::ProblemFormatReference},
    {"Study", "A sweep run by `brachio study`: `studies/`.", study::StudyFormatReference},
    {"Uncertainty", "The robot's uncertainty for robust design and verification: `problems/uncertainty-paper.yaml`; bars "
                     "displaced from where the config says (the `ladder` section): `problems/uncertainty-ladder.yaml`.",
     study::UncertaintyFormatReference},
    {"Column map", "How `brachio identify` reads a foreign CSV log: `problems/acromonk-columns.yaml`.",
     ident::ColumnMapFormatReference},
    {"Priors", "What is known of a robot's parameters before `brachio identify` fits them (`--priors FILE`): priors "
               "with their standard deviations and fixed parameters.",
     ident::PriorsFormatReference},
};

std::string Reference() {
  std::string out =
      "# brachio file formats\n\n"
      "Written by `brachio formats` from each format's one field description, the one its parser, writer and\n"
      "checks use: regenerate this page with `build/brachio formats > docs/formats.md` (a test compares them).\n"
      "Every number is written with its unit (`0.6 m`, `170 deg` for an angle, `30 %` for a fraction where said);\n"
      "the unit column gives the SI unit brachio writes, and any unit of the same dimension is read (`60 cm`,\n"
      "`600 g`, `500 ms`; docs/conventions.md, \"Units\"). Unknown and repeated keys are refused. A field's path is dotted (`timing.watchdog`); `[]` marks a list's\n"
      "elements. `required` fields have no default; the default of an optional field is what a file that omits\n"
      "it gets.\n";
  for (const Format& f : kFormats) out += std::string("\n## ") + f.title + "\n\n" + f.about + "\n\n" + f.table();
  return out;
}

}  // namespace

Runner AddFormatsCommand(CLI::App& app) {
  app.add_subcommand("formats", "print the reference of every file format (Markdown, docs/formats.md)");
  return [] {
    std::cout << Reference();
    return 0;
  };
}

}  // namespace brachio::cli
