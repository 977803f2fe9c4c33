// The `brachio` command end to end: each test runs the built binary in a fresh directory and
// looks at its exit code, stdout, stderr and the files it leaves behind.
//
// Project standard for bad input: exactly one stderr line `error: <file or flag>: ...`, exit
// code 2, and no output file (not even a temporary) left behind. Numerical failure is exit 1.
#include <gtest/gtest.h>

#include "cli_harness.h"
#include "brachio/model/model_io.h"
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using brachio::testing::Args;
using brachio::testing::Data;
using brachio::testing::Quote;
using brachio::testing::ReadText;
using brachio::testing::WriteText;
using RunResult = brachio::testing::CliResult;
using Result = brachio::testing::CliResult;







// The rows of a CSV file: header names and numeric rows (parsed with strtod).
using Csv = brachio::testing::CsvText;
using brachio::testing::ParseCsv;

class Cli : public brachio::testing::CliTest {
 protected:



  // Runs a command that must be rejected as bad input, with `-o run.csv` added.
  // `mentions` must appear in the error line (the flag or file it names, and the field).
  // Removes run.csv and temporaries afterwards, so that calls in one test are independent.
  RunResult ExpectBadInput(Args args, const std::vector<std::string>& mentions) {
    EXPECT_FALSE(fs::exists(work_ / "run.csv")) << "run.csv exists before the run";
    const RunResult r = CheckBadInput(std::move(args), mentions);
    std::error_code ignored;
    fs::remove(work_ / "run.csv", ignored);
    for (const auto& name : WorkFiles()) {
      if (name.find(".tmp-") != std::string::npos) fs::remove_all(work_ / name, ignored);
    }
    return r;
  }

  RunResult CheckBadInput(Args args, const std::vector<std::string>& mentions) {
    args.push_back("-o");
    args.push_back("run.csv");
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r;
    if (r.err.empty()) {
      ADD_FAILURE() << "stderr is empty\n" << r;
      return r;
    }
    EXPECT_EQ(r.err.back(), '\n') << r;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "stderr is not exactly one line\n" << r;
    EXPECT_TRUE(r.out.empty()) << "bad input printed on stdout\n" << r;
    for (const auto& m : mentions) EXPECT_NE(r.err.find(m), std::string::npos) << "'" << m << "' not in\n" << r;
    EXPECT_FALSE(fs::exists(work_ / "run.csv")) << "output file left behind\n" << r;
    for (const auto& name : WorkFiles()) {
      EXPECT_EQ(name.find(".tmp-"), std::string::npos) << "temporary file left behind: " << name << "\n" << r;
    }
    return r;
  }

  // A run that must succeed; returns the parsed JSON summary when `--json` is among the args.
  nlohmann::json ExpectSuccess(const Args& args) { return ExpectExit(0, args); }

  // A simulate run whose task failed (README, "Exit codes"): it missed its bar, exit 1, and
  // its --json summary (among the args) says so.
  nlohmann::json ExpectMissedBar(const Args& args) {
    const nlohmann::json j = ExpectExit(1, args);
    EXPECT_EQ(j.value("/task/outcome"_json_pointer, ""), "missed") << j.dump(2);
    return j;
  }

  // A run that ends with `exit_code` and leaves no temporary file; returns the parsed JSON
  // summary when `--json` is among the args.
  nlohmann::json ExpectExit(int exit_code, const Args& args) {
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, exit_code) << r;
    for (const auto& name : WorkFiles()) {
      EXPECT_EQ(name.find(".tmp-"), std::string::npos) << "temporary file left behind: " << name << "\n" << r;
    }
    nlohmann::json j;
    if (std::find(args.begin(), args.end(), "--json") != args.end()) {
      try {
        j = nlohmann::json::parse(r.out);
      } catch (const std::exception& e) {
        ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << r;
      }
    }
    return j;
  }


};

const Args kLadder = {"simulate", "--model",    "table1",      "--controller", "ladder", "--omega",
                      "3.36",     "--start",    "ladder:0.6",  "--duration",   "1.5"};

Args With(Args base, const Args& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

// --- help and version ----------------------------------------------------------------------

TEST_F(Cli, HelpAndVersionExitZero) {
  for (const Args& args : {Args{"--help"}, Args{"-h"}, Args{"simulate", "--help"}, Args{"model", "--help"},
                           Args{"model", "show", "--help"}}) {
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 0) << r;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r;
  }
  // Every help ends with the one exit status table (README, "Exit codes").
  for (const Args& args : {Args{"--help"}, Args{"simulate", "--help"}, Args{"run", "--help"},
                           Args{"design", "ladder", "--help"}, Args{"model", "show", "--help"}}) {
    const RunResult r = Run(args);
    EXPECT_NE(r.out.find("Exit status: 0 the task completed; 1 the task failed (a missed bar, a safe stop"),
              std::string::npos) << r;
    EXPECT_NE(r.out.find("3 an internal error."), std::string::npos) << r;
  }
  const RunResult simulate_help = Run({"simulate", "--help"});
  for (const char* flag : {"--model", "--controller", "--omega", "--voltage", "--start", "--plot", "--json"}) {
    EXPECT_NE(simulate_help.out.find(flag), std::string::npos) << flag;
  }
  const RunResult v = Run({"--version"});
  EXPECT_EQ(v.exit_code, 0) << v;
  EXPECT_EQ(v.out.rfind("brachio ", 0), 0u) << v;
  EXPECT_TRUE(WorkFiles().empty());
}

// The revision `--version` names (and configs and run manifests record) is the source tree's
// HEAD as built: it is read on every build, not when CMake configured. Skipped when the source is
// not a git checkout (the revision is then "unknown").
TEST_F(Cli, VersionNamesTheRevisionOfTheSourceAsBuilt) {
  const RunResult git =
      brachio::testing::RunProgram("git", BRACHIO_SOURCE_DIR, capture_, {"rev-parse", "--short=12", "HEAD"});
  if (git.exit_code != 0 || git.out.empty()) GTEST_SKIP() << "the source is not a git checkout\n" << git;
  const std::string revision = git.out.substr(0, git.out.find('\n'));
  ASSERT_EQ(revision.size(), 12u) << git;
  const RunResult v = Run({"--version"});
  EXPECT_EQ(v.exit_code, 0) << v;
  const std::string suffix = " (" + revision + ")\n";
  ASSERT_GE(v.out.size(), suffix.size()) << v;
  EXPECT_EQ(v.out.substr(v.out.size() - suffix.size()), suffix)
      << v << "\nexpected the revision " << revision << " (rebuild after a commit)";
}

TEST_F(Cli, NoSubcommandIsBadInput) {
  const RunResult r = Run({});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r;
}

// --- model show ----------------------------------------------------------------------------

TEST_F(Cli, ModelShowPrintsParameters) {
  const RunResult r = Run({"model", "show", "table1"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(r.err.empty()) << r;
  for (const char* text : {"table1", "m1", "3.499", "m2", "1.232", "lc1", "0.414", "K", "1.752", "kg", "limits",
                           "voltage", "theta2"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r;
  }
}

TEST_F(Cli, ModelShowJson) {
  const nlohmann::json j = ExpectSuccess({"model", "show", "table1", "--json"});
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["model"], "table1");
  EXPECT_EQ(j["parameters"]["m1"].get<double>(), 3.499);
  EXPECT_EQ(j["parameters"]["m2"].get<double>(), 1.232);
  EXPECT_EQ(j["parameters"]["K"].get<double>(), 1.752);
  EXPECT_EQ(j["parameters"]["g"].get<double>(), 9.81);
  EXPECT_EQ(j["limits"]["voltage"].get<double>(), 10.0);
  EXPECT_EQ(j["units"]["m1"], "kg");
  EXPECT_DOUBLE_EQ(j["derived"]["total_mass"].get<double>(), 3.499 + 1.232);
}

// A robot whose arms differ: both pivots side by side, the terms that are on, and in JSON the
// other pivot's parameters and derived quantities; a symmetric model says it has one.
TEST_F(Cli, ModelShowBothPivotsAndTheTermsThatAreOn) {
  brachio::model::RobotModel m = brachio::model::LoadModel("table1");
  m.name = "two-arms";
  m.parameters.Ia = 0.02;
  m.pivot_b = brachio::model::Flipped(m.parameters);
  WriteText(work_ / "two.yaml", brachio::model::ModelToYaml(m));
  const RunResult r = Run({"model", "show", "two.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  for (const char* text : {"arm A holds   arm B holds", "derived (arm B holds):", "(e1, e2, Td, o1, o2: off)"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r;
  }
  EXPECT_NE(r.out.find("  Ia         0.02         0.02"), std::string::npos) << r;
  const nlohmann::json j = ExpectSuccess({"model", "show", "two.yaml", "--json"});
  EXPECT_EQ(j["pivot_b"]["parameters"]["m1"].get<double>(), 1.232);
  EXPECT_EQ(j["pivot_b"]["parameters"]["m2"].get<double>(), 3.499);
  EXPECT_NEAR(j["pivot_b"]["parameters"]["lc1"].get<double>(), 0.5 - 0.333, 1e-15);
  EXPECT_DOUBLE_EQ(j["pivot_b"]["derived"]["total_mass"].get<double>(), 3.499 + 1.232);
  const nlohmann::json one = ExpectSuccess({"model", "show", "table1", "--json"});
  EXPECT_TRUE(one["pivot_b"].is_null());
  EXPECT_NE(Run({"model", "show", "table1"}).out.find("(with arm B on the pivot: the same parameters"), std::string::npos);
}

TEST_F(Cli, ModelShowEveryPresetAndAFile) {
  for (const char* name : {"ladder-tuned", "swingup-tuned", "point-mass"}) {
    const nlohmann::json j = ExpectSuccess({"model", "show", name, "--json"});
    EXPECT_EQ(j["model"], name);
  }
  const nlohmann::json j = ExpectSuccess({"model", "show", Data("model_valid.yaml"), "--json"});
  EXPECT_EQ(j["model"], "my-robot");
  EXPECT_EQ(j["parameters"]["m1"].get<double>(), 3.499);
}

TEST_F(Cli, ModelShowBadInput) {
  for (const Args& args : {Args{"model", "show", "nosuch"}, Args{"model", "show", "nosuch", "--json"},
                           Args{"model", "show", Data("model_negative_mass.yaml")}, Args{"model", "show"}}) {
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r;
    EXPECT_TRUE(r.out.empty()) << r;
  }
}

// --- simulate: the ladder run --------------------------------------------------------------

TEST_F(Cli, LadderRunCapturesTheNextBar) {
  const nlohmann::json j = ExpectSuccess(With(kLadder, {"-o", "run.csv", "--json"}));
  ASSERT_TRUE(j.is_object());
  for (const char* key : {"status", "events", "peak_voltage", "peak_elbow_speed", "steps", "wall_seconds", "t_end"}) {
    EXPECT_TRUE(j.contains(key)) << key << "\n" << j.dump(2);
  }
  EXPECT_EQ(j["status"], "captured") << j.dump(2);
  ASSERT_TRUE(j["events"].is_array());
  bool captured = false;
  for (const auto& e : j["events"]) {
    if (e["kind"] == "capture") {
      captured = true;
      EXPECT_EQ(e["bar"], 0);
      EXPECT_LE(e["distance"].get<double>(), 0.02 + 1e-12);
    }
  }
  EXPECT_TRUE(captured) << j.dump(2);
  ASSERT_TRUE(j["bars"].is_array());
  ASSERT_EQ(j["bars"].size(), 1u);
  EXPECT_EQ(j["bars"][0]["position"][0].get<double>(), 0.6);
  EXPECT_EQ(j["bars"][0]["position"][1].get<double>(), 0.0);
  EXPECT_GT(j["peak_voltage"].get<double>(), 0.0);
  EXPECT_GT(j["peak_elbow_speed"].get<double>(), 0.0);
  EXPECT_GT(j["steps"].get<long>(), 0);
  EXPECT_GE(j["wall_seconds"].get<double>(), 0.0);
  const double t_end = j["t_end"].get<double>();
  EXPECT_GT(t_end, 0.0);
  EXPECT_LT(t_end, 1.5);

  ASSERT_TRUE(fs::exists(work_ / "run.csv"));
  const Csv csv = ParseCsv(ReadText(work_ / "run.csv"));
  for (const char* column : {"t", "theta1", "theta2", "theta1_dot", "theta2_dot", "voltage", "r", "theta"}) {
    EXPECT_GE(csv.Column(column), 0) << column;
  }
  ASSERT_GE(csv.rows.size(), 2u);
  const int t = csv.Column("t");
  ASSERT_GE(t, 0);
  EXPECT_EQ(csv.rows.front()[t], 0.0);
  EXPECT_EQ(csv.rows.back()[t], t_end);  // exact: both printed with round-trip precision
  for (std::size_t i = 1; i < csv.rows.size(); ++i) EXPECT_LT(csv.rows[i - 1][t], csv.rows[i][t]) << "row " << i;
  // Starts with both hands on bars 0.6 m apart: r = 0.6 and theta = -pi/2 at t = 0.
  EXPECT_NEAR(csv.rows.front()[csv.Column("r")], 0.6, 1e-9);
  EXPECT_NEAR(csv.rows.front()[csv.Column("theta")], -M_PI / 2, 1e-9);
  if (j.contains("samples")) {
    EXPECT_EQ(j["samples"].get<std::size_t>(), csv.rows.size());
  }
  EXPECT_EQ(WorkFiles(), std::vector<std::string>{"run.csv"});
}

TEST_F(Cli, LadderRunHumanReadable) {
  const RunResult r = Run(With(kLadder, {"-o", "run.csv"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.out.find("captured"), std::string::npos) << r;
  EXPECT_NE(r.out.find("run.csv"), std::string::npos) << r;
  EXPECT_TRUE(fs::exists(work_ / "run.csv"));
}

TEST_F(Cli, WithoutOutputFlagWritesNothing) {
  ExpectSuccess(With(kLadder, {"--json"}));
  EXPECT_TRUE(WorkFiles().empty());
}

TEST_F(Cli, PlotSvg) {
  ExpectSuccess(With(kLadder, {"-o", "run.csv", "--plot", "run.svg"}));
  ASSERT_TRUE(fs::exists(work_ / "run.svg"));
  const std::string svg = ReadText(work_ / "run.svg");
  EXPECT_TRUE(svg.rfind("<?xml", 0) == 0 || svg.find("<svg") != std::string::npos) << svg.substr(0, 200);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_TRUE(fs::exists(work_ / "run.csv"));
  auto files = WorkFiles();
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"run.csv", "run.svg"}));
}

TEST_F(Cli, PlotPng) {
  ExpectSuccess(With(kLadder, {"--plot", "run.png"}));
  ASSERT_TRUE(fs::exists(work_ / "run.png"));
  const std::string png = ReadText(work_ / "run.png");
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(WorkFiles(), std::vector<std::string>{"run.png"});
}

// --- simulate: other inputs ----------------------------------------------------------------

TEST_F(Cli, OpenLoopSine) {
  const nlohmann::json j = ExpectSuccess(
      {"simulate", "--voltage", "sin:1,0.5", "--start", "hanging", "--duration", "2", "-o", "run.csv", "--json"});
  EXPECT_EQ(j["status"], "completed") << j.dump(2);
  EXPECT_EQ(j["t_end"].get<double>(), 2.0);
  const Csv csv = ParseCsv(ReadText(work_ / "run.csv"));
  ASSERT_GE(csv.rows.size(), 2u);
  EXPECT_EQ(csv.rows.back()[0], 2.0);
  // The voltage column is the sine: peaks of about 1 V.
  double peak = 0.0;
  for (const auto& row : csv.rows) peak = std::max(peak, std::abs(row[csv.Column("voltage")]));
  EXPECT_NEAR(peak, 1.0, 1e-3);
  EXPECT_NEAR(j["peak_voltage"].get<double>(), 1.0, 1e-3);
}

TEST_F(Cli, OpenLoopStepAndZero) {
  EXPECT_EQ(ExpectSuccess({"simulate", "--voltage", "zero", "--duration", "0.5", "--json"})["status"], "completed");
  EXPECT_EQ(ExpectSuccess({"simulate", "--voltage", "step:0.5", "--duration", "0.5", "--json"})["status"],
            "completed");
}

TEST_F(Cli, OpenLoopVoltageTable) {
  // The fixture: t,voltage = (0,0) (0.25,1.5) (0.5,-1.5) (0.75,0), held after the end.
  fs::copy_file(Data("voltage_table.csv"), work_ / "table.csv");
  const nlohmann::json j = ExpectSuccess({"simulate", "--voltage", "table.csv", "--start", "hanging", "--duration",
                                          "1", "-o", "run.csv", "--json"});
  EXPECT_EQ(j["status"], "completed") << j.dump(2);
  EXPECT_NEAR(j["peak_voltage"].get<double>(), 1.5, 1e-9);
  const Csv csv = ParseCsv(ReadText(work_ / "run.csv"));
  const int t = csv.Column("t"), v = csv.Column("voltage");
  ASSERT_GE(t, 0);
  ASSERT_GE(v, 0);
  for (const auto& row : csv.rows) {
    if (row[t] == 0.25) {
      EXPECT_NEAR(row[v], 1.5, 1e-12);
    }
    if (row[t] == 0.5) {
      EXPECT_NEAR(row[v], -1.5, 1e-12);
    }
    if (row[t] > 0.75) {
      EXPECT_EQ(row[v], 0.0);
    }
  }
}

TEST_F(Cli, SwingUpWithElbowImpulse) {
  // The table1 robot meets its elbow limit before the bar: the task fails, the trajectory is
  // still written.
  const nlohmann::json j =
      ExpectMissedBar({"simulate", "--controller", "swingup", "--omega", "3.36", "--ke", "0.47", "--energy-ratio", "1.1",
                       "--start", "hanging", "--kick-speed", "1", "--bar", "0.6,0", "--duration", "5", "-o", "run.csv",
                       "--json"});
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j.contains("status"));
  EXPECT_LE(j["t_end"].get<double>(), 5.0);
  EXPECT_TRUE(fs::exists(work_ / "run.csv"));
}

TEST_F(Cli, SwingUpWithVoltageKick) {
  const nlohmann::json j =
      ExpectMissedBar({"simulate", "--controller", "swingup", "--omega", "3.36", "--ke", "0.47", "--start", "hanging",
                       "--kick-voltage", "2", "--kick-duration", "0.1", "--bar", "0.6,0", "--duration", "5", "--json"});
  ASSERT_TRUE(j.is_object());
  EXPECT_NE(j["input"].get<std::string>().find("kick"), std::string::npos) << j.dump(2);
  EXPECT_GE(j["peak_voltage"].get<double>(), 2.0);
}

TEST_F(Cli, ModelFromAFile) {
  const nlohmann::json j = ExpectSuccess(With(
      {"simulate", "--model", Data("model_valid.yaml"), "--controller", "ladder", "--omega", "3.36", "--start",
       "ladder:0.6", "--duration", "1.5"},
      {"--json"}));
  EXPECT_EQ(j["model"], "my-robot");
  EXPECT_EQ(j["status"], "captured");
}

// Numerical failure is exit 1, not 2, and writes no trajectory either. A finite but absurd
// kick voltage overflows the right-hand side at t = 0.
TEST_F(Cli, NumericalFailureExitsOneAndWritesNothing) {
  const RunResult r = Run(With(kLadder, {"--kick-voltage", "1e308", "--kick-duration", "0.1", "-o", "run.csv",
                                         "--plot", "run.svg"}));
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_FALSE(r.err.empty()) << r;
  EXPECT_EQ(r.err.rfind("error: ", 0), std::string::npos) << "numerical failure reported as bad input\n" << r;
  EXPECT_TRUE(WorkFiles().empty()) << r;
}

// One exit status for a task (README, "Exit codes"): a run with a target bar that captures it
// is exit 0, one that misses it exit 1 with the closest approach on its summary and its
// trajectory still written (it shows why), a run with no bar exit 0.
TEST_F(Cli, TaskVerdictIsTheExitStatus) {
  const nlohmann::json captured = ExpectSuccess(With(kLadder, {"--json"}));
  EXPECT_EQ(captured.value("/task/outcome"_json_pointer, ""), "captured") << captured.dump(2);
  EXPECT_EQ(captured.value("/task/reason"_json_pointer, "").rfind("bar 0 captured at t = ", 0), 0u) << captured.dump(2);

  // The 0.6 m swing at a wrong frequency (2.5 rad/s, not 3.36) does not reach the bar.
  const RunResult missed = Run({"simulate", "--controller", "ladder", "--omega", "2.5", "--start", "ladder:0.6",
                                "--duration", "1.5", "-o", "missed.csv"});
  EXPECT_EQ(missed.exit_code, 1) << missed;
  EXPECT_TRUE(missed.err.empty()) << "a missed bar is a result, not an error\n" << missed;
  EXPECT_NE(missed.out.find("  task       missed: no bar captured (closest approach "), std::string::npos) << missed;
  EXPECT_TRUE(fs::exists(work_ / "missed.csv")) << missed;
  const nlohmann::json j = ExpectMissedBar({"simulate", "--controller", "ladder", "--omega", "2.5", "--start",
                                            "ladder:0.6", "--duration", "1.5", "--json"});
  ASSERT_TRUE(j.contains("bars") && j["bars"].size() == 1) << j.dump(2);
  EXPECT_GT(j["bars"][0]["closest_approach"].get<double>(), 0.02) << j.dump(2);

  const nlohmann::json free = ExpectSuccess({"simulate", "--voltage", "zero", "--duration", "0.5", "--json"});
  EXPECT_EQ(free.value("/task/outcome"_json_pointer, ""), "no_target") << free.dump(2);
}

// --- simulate: output in bounded memory ---------------------------------------------------

// The largest resident set, in MB, of the commands this test process has run so far.
double PeakChildMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in kB
}

// A 200 s run at 1 kHz streams its 200,001 rows (about 44 MB of CSV) to -o as it goes: its peak
// memory is within 16 MB of a 1 s run's. (Held whole, the samples, the table and the text took
// about 110 MB.)
TEST_F(Cli, LongRunStreamsItsCsvInBoundedMemory) {
  const Args sine = {"simulate", "--voltage", "sin:1,0.5", "--start", "hanging", "--model", "table1"};
  ExpectSuccess(With(sine, {"--duration", "1", "-o", "short.csv"}));
  const double baseline = PeakChildMegabytes();
  const nlohmann::json j = ExpectSuccess(With(sine, {"--duration", "200", "-o", "long.csv", "--json"}));
  const double peak = PeakChildMegabytes();
  EXPECT_LE(peak, baseline + 16.0) << "baseline " << baseline << " MB";
  ASSERT_EQ(j.value("samples", 0L), 200001L) << j.dump(2);
  const std::string text = ReadText(work_ / "long.csv");
  EXPECT_EQ(static_cast<long>(std::count(text.begin(), text.end(), '\n')), 200002L);  // the header and the rows
  EXPECT_GT(text.size(), 30u << 20);
  EXPECT_EQ(text.compare(text.size() - 1, 1, "\n"), 0);
  // The time spent writing rows is part of the run's wall time, and said.
  EXPECT_GT(j.value("output_seconds", 0.0), 0.0);
  EXPECT_LE(j.value("output_seconds", 1e9), j.value("wall_seconds", 0.0));
}

// A run of a million rows or more states their number and size before it starts; a run that
// then fails leaves no output and no temporary behind.
TEST_F(Cli, LongRunStatesItsEstimateAndAFailedOneLeavesNothing) {
  const RunResult r = Run({"simulate", "--model", "table1", "--controller", "ladder", "--omega", "3.36", "--start",
                           "ladder:0.6", "--duration", "2000", "--kick-voltage", "1e308", "--kick-duration", "0.1",
                           "-o", "run.csv", "--plot", "run.svg"});
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_NE(r.err.find("up to 2000002 rows streamed to run.csv (about 440 MB of CSV)"), std::string::npos) << r;
  EXPECT_TRUE(WorkFiles().empty()) << r;
}

// --plot draws from at most 20,000 samples: a 60 s run at 1 kHz still makes its figure.
TEST_F(Cli, PlotOfALongRunIsDrawnFromDecimatedSamples) {
  ExpectSuccess({"simulate", "--voltage", "sin:1,0.5", "--start", "hanging", "--duration", "60", "--plot", "run.svg"});
  const std::string svg = ReadText(work_ / "run.svg");
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(WorkFiles(), std::vector<std::string>{"run.svg"});
}

// --- simulate: bad input -------------------------------------------------------------------

TEST_F(Cli, BadUnknownPreset) {
  ExpectBadInput({"simulate", "--model", "nosuch", "--controller", "ladder", "--omega", "3.36"},
                 {"nosuch", "unknown preset"});
  ExpectBadInput(With(kLadder, {"--controller-model", "nosuch"}), {"nosuch"});
}

TEST_F(Cli, BadMissingModelFile) {
  ExpectBadInput({"simulate", "--model", "/nonexistent.yaml", "--controller", "ladder", "--omega", "3.36"},
                 {"/nonexistent.yaml"});
}

TEST_F(Cli, BadModelYamlSyntax) {
  ExpectBadInput({"simulate", "--model", Data("model_syntax_error.yaml"), "--controller", "ladder", "--omega", "3.36"},
                 {Data("model_syntax_error.yaml"), "line"});
}

TEST_F(Cli, BadModelMissingField) {
  ExpectBadInput({"simulate", "--model", Data("model_missing_m1.yaml"), "--controller", "ladder", "--omega", "3.36"},
                 {Data("model_missing_m1.yaml"), "parameters.m1", "missing"});
}

TEST_F(Cli, BadModelNegativeMass) {
  ExpectBadInput(
      {"simulate", "--model", Data("model_negative_mass.yaml"), "--controller", "ladder", "--omega", "3.36"},
      {Data("model_negative_mass.yaml"), "parameters.m2"});
}

TEST_F(Cli, BadModelCentreOfMassBeyondLink) {
  ExpectBadInput({"simulate", "--model", Data("model_lc_exceeds_l.yaml"), "--controller", "ladder", "--omega", "3.36"},
                 {Data("model_lc_exceeds_l.yaml"), "parameters.lc2"});
}

TEST_F(Cli, BadUnknownFlagValues) {
  ExpectBadInput({"simulate", "--controller", "foo", "--omega", "3.36"}, {"--controller", "foo"});
  ExpectBadInput(With(kLadder, {"--method", "rk4"}), {"--method", "rk4"});
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "sideways"},
                 {"--start", "sideways"});
  ExpectBadInput({"simulate", "--controller", "swingup", "--omega", "3.36", "--ke", "0.47", "--pumping", "hard"},
                 {"--pumping", "hard"});
}

TEST_F(Cli, BadUnknownFlag) { ExpectBadInput(With(kLadder, {"--frobnicate"}), {"--frobnicate"}); }

TEST_F(Cli, BadOmega) {
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "-1"}, {"--omega"});
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "0"}, {"--omega"});
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "fast"}, {"--omega"});
}

TEST_F(Cli, BadOmegaMissing) {
  ExpectBadInput({"simulate", "--controller", "ladder", "--start", "ladder:0.6"}, {"--omega", "missing"});
  ExpectBadInput({"simulate", "--controller", "swingup", "--omega", "3.36"}, {"--ke", "missing"});
}

TEST_F(Cli, BadNothingDrivesTheElbow) { ExpectBadInput({"simulate"}, {"--controller"}); }

TEST_F(Cli, BadVoltageSpec) {
  ExpectBadInput({"simulate", "--voltage", "sin:1"}, {"--voltage", "sin:1"});
  ExpectBadInput({"simulate", "--voltage", "sin:1,0"}, {"--voltage"});
  ExpectBadInput({"simulate", "--voltage", "step:"}, {"--voltage"});
  ExpectBadInput({"simulate", "--voltage", "square:1"}, {"--voltage"});
}

TEST_F(Cli, BadVoltageTableMissing) {
  ExpectBadInput({"simulate", "--voltage", "nosuch.csv"}, {"nosuch.csv"});
}

TEST_F(Cli, BadVoltageTableMalformed) {
  ExpectBadInput({"simulate", "--voltage", Data("voltage_malformed.csv")},
                 {Data("voltage_malformed.csv"), "line 3"});
  WriteText(work_ / "decreasing.csv", "t,voltage\n0,0\n0.5,1\n0.25,0\n");
  ExpectBadInput({"simulate", "--voltage", "decreasing.csv"}, {"decreasing.csv", "increase"});
  WriteText(work_ / "header_only.csv", "t,voltage\n");
  ExpectBadInput({"simulate", "--voltage", "header_only.csv"}, {"header_only.csv"});
}

TEST_F(Cli, BadPlotExtension) {
  ExpectBadInput(With(kLadder, {"--plot", "run.pdf"}), {"--plot", "run.pdf"});
  EXPECT_FALSE(fs::exists(work_ / "run.pdf"));
}

TEST_F(Cli, BadLadderSpacingUnreachable) {
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "ladder:1.5"}, {"--start", "1.5"});
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "ladder:0"}, {"--start"});
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "ladder:"}, {"--start"});
}

TEST_F(Cli, BadDuration) {
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "ladder:0.6", "--duration", "0"},
                 {"--duration"});
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "ladder:0.6", "--duration", "-1"},
                 {"--duration"});
}

TEST_F(Cli, BadTolerance) { ExpectBadInput(With(kLadder, {"--tolerance", "-1"}), {"--tolerance"}); }

TEST_F(Cli, BadControllerAndVoltage) {
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "3.36", "--voltage", "zero"}, {"--voltage"});
}

TEST_F(Cli, BadOtherFlags) {
  ExpectBadInput(With(kLadder, {"--bar", "1"}), {"--bar"});
  ExpectBadInput({"simulate", "--voltage", "zero", "--initial", "1,2,3"}, {"--initial"});
  ExpectBadInput({"simulate", "--voltage", "zero", "--initial", "0,0,0,0", "--start", "hanging"}, {"--initial"});
  ExpectBadInput(With(kLadder, {"--rtol", "2"}), {"--rtol"});
  ExpectBadInput(With(kLadder, {"--atol", "0"}), {"--atol"});
  ExpectBadInput(With(kLadder, {"--output-rate", "-1"}), {"--output-rate"});
  ExpectBadInput(With(kLadder, {"--ke", "0.47"}), {"--ke"});
  ExpectBadInput({"simulate", "--voltage", "zero", "--omega", "3.36"}, {"--omega"});
  ExpectBadInput(With(kLadder, {"--kick-duration", "0.1"}), {"--kick-voltage"});
  ExpectBadInput(With(kLadder, {"--kick-voltage", "2", "--kick-duration", "0"}), {"--kick-duration"});
  ExpectBadInput(With(kLadder, {"--kick-voltage", "2", "--kick-duration", "0.1", "--kick-speed", "1"}),
                 {"--kick-speed"});
  ExpectBadInput({"simulate", "--controller", "swingup", "--omega", "3.36", "--ke", "0.47", "--energy-ratio", "0"},
                 {"--energy-ratio"});
}

// Non-finite numbers are bad input like any other out-of-range number (exit 2, no output).
TEST_F(Cli, BadNonFiniteNumbers) {
  ExpectBadInput(With(kLadder, {"--duration", "nan"}), {"--duration"});
  ExpectBadInput(With(kLadder, {"--duration", "inf"}), {"--duration"});
  ExpectBadInput({"simulate", "--controller", "ladder", "--omega", "inf"}, {"--omega"});
  ExpectBadInput(With(kLadder, {"--tolerance", "nan"}), {"--tolerance"});
  ExpectBadInput(With(kLadder, {"--output-rate", "inf"}), {"--output-rate"});
  ExpectBadInput(With(kLadder, {"--rtol", "nan"}), {"--rtol"});
  ExpectBadInput({"simulate", "--controller", "swingup", "--omega", "3.36", "--ke", "inf"}, {"--ke"});
  ExpectBadInput(With(kLadder, {"--kick-speed", "nan"}), {"--kick-speed"});
  ExpectBadInput(With(kLadder, {"--bar", "inf,0"}), {"--bar"});
  ExpectBadInput({"simulate", "--voltage", "step:inf"}, {"--voltage"});
}

// Accepted today: the ladder run ends "completed" with no capture at all (exit 0).
TEST_F(Cli, BadInfiniteTolerance) { ExpectBadInput(With(kLadder, {"--tolerance", "inf"}), {"--tolerance"}); }

// Accepted today: CVODES runs with an infinite absolute tolerance and exits 0.
TEST_F(Cli, BadInfiniteAtol) { ExpectBadInput(With(kLadder, {"--atol", "inf"}), {"--atol"}); }

// Accepted today: E* = inf reaches the integrator, which fails at t = 0 (exit 1, not 2).
TEST_F(Cli, BadInfiniteEnergyRatio) {
  ExpectBadInput({"simulate", "--controller", "swingup", "--omega", "3.36", "--ke", "0.47", "--energy-ratio", "inf",
                  "--start", "hanging", "--duration", "0.5"},
                 {"--energy-ratio"});
}

// An output path in a directory that does not exist is bad input, and nothing is written.
TEST_F(Cli, BadOutputDirectory) {
  {
    const RunResult r = Run(With(kLadder, {"-o", "nodir/run.csv"}));
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r;
    EXPECT_NE(r.err.find("nodir/run.csv"), std::string::npos) << r;
    EXPECT_TRUE(WorkFiles().empty()) << r;
  }
  {
    // The plot's directory is missing: the CSV must not be left behind either, and the error
    // should name the --plot path the user gave (not an internal temporary file).
    const RunResult r = ExpectBadInput(With(kLadder, {"--plot", "nodir/run.svg"}), {"nodir/run.svg"});
    EXPECT_EQ(r.err.find(".tmp-"), std::string::npos) << "error names an internal temporary\n" << r;
  }
}

}  // namespace

namespace {

// Any law's fields by name (--law-field FIELD=VALUE, a unit on every number) run the same law as
// the convenience flags; a missing unit, an unknown field or a malformed assignment is bad input
// naming the flag.
TEST_F(Cli, LawFieldsSetTheSameLawAsTheirFlags) {
  const Args base = {"simulate", "--controller", "swingup", "--omega", "3.3", "--start", "hanging",
                     "--kick-speed", "0.5", "--duration", "2", "--json"};
  Args by_flag = base;
  by_flag.insert(by_flag.end(), {"--ke", "0.2", "--energy-ratio", "1.2", "--pumping", "printed-eq10"});
  Args by_field = base;
  by_field.insert(by_field.end(), {"--law-field", "ke=0.2 s/rad^2", "--law-field", "energy_ratio=1.2", "--law-field",
                                   "pumping=printed-eq10"});
  const nlohmann::json a = ExpectSuccess(by_flag), b = ExpectSuccess(by_field);
  EXPECT_EQ(a.at("input"), b.at("input"));
  EXPECT_EQ(a.at("final_state"), b.at("final_state"));
  EXPECT_NE(a.at("input").get<std::string>().find("printed eq. 10"), std::string::npos) << a.at("input");
  Args bad = base;
  bad.insert(bad.end(), {"--law-field", "ke=0.2"});
  ExpectBadInput(bad, {"--law-field ke", "unit"});
  bad = base;
  bad.insert(bad.end(), {"--ke", "0.2", "--law-field", "gain=1"});
  ExpectBadInput(bad, {"--law-field gain", "unknown key"});
  bad = base;
  bad.insert(bad.end(), {"--ke", "0.2", "--law-field", "ke"});
  ExpectBadInput(bad, {"--law-field", "FIELD=VALUE"});
}

}  // namespace
