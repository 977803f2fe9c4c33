// Every bad input refused the same way, one table row per case, for every command and every file
// type (model, config, problem, study, voltage CSV, run log): the expected exit code (2 for bad
// input), one stderr line "error: ..." holding the expected fragments, nothing on stdout, no
// output file written, and a bounded time (no command may hang on its input).
//
// Each case runs in a fresh directory holding the fixture files it names (written from the
// texts below: a valid file with one thing changed), so "nothing written" is checked against
// exactly what the case started with.

#include <gtest/gtest.h>

#include <cmath>
#include <sys/stat.h>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include "cli_harness.h"

namespace {

namespace fs = std::filesystem;
using brachio::testing::Args;
using brachio::testing::Data;
using brachio::testing::ReadText;
using brachio::testing::WriteText;

std::string Source(const std::string& relative) { return ReadText(std::string(BRACHIO_SOURCE_DIR) + "/" + relative); }

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' is not in the fixture";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The valid files the cases start from.
std::string Model() { return Source("problems/models/table1.yaml"); }
std::string Config() { return ReadText(Data("config_valid.yaml")); }
std::string SwingUpConfig() {
  return Replace(Config(), "law:\n  kind: ladder\n",
                 "law:\n  kind: swingup\n  swingup:\n    omega: 3.3354 rad/s\n    ke: 0.159 s/rad^2\n"
                 "    energy_ratio: 1.288\n    pumping: velocity\n    kick:\n      voltage: 3 V\n      duration: 0.1 s\n");
}
std::string Problem() { return Source("problems/paper-ladder-0.6.yaml"); }
std::string SwingUpProblem() { return Source("problems/paper-swingup-0.6.yaml"); }
std::string Study() { return Source("studies/omega-vs-spacing.yaml"); }
// A verify study of the valid config (c.yaml).
std::string VerifyStudy() {
  return "study: v\ncommand: verify\nparameters:\n  configs:\n    - {name: a, file: c.yaml, start: ceiling}\n"
         "  c2_error: [0 %, 30 %]\n  mass_error: [5 %]\n  samples: 10\noutputs: {table: v.csv}\n";
}
// The AcroMonk URDF with its CRLF line ends made LF, so that the cases' edits can name lines.
std::string Urdf() {
  std::string text = Source("tests/data/acromonk/acromonk.urdf");
  text.erase(std::remove(text.begin(), text.end(), '\r'), text.end());
  return text;
}
std::string RunLog() {
  // The header of a run log and one row, as brachio run writes them.
  return "t,phase,event,voltage,open_a,open_b,gyro_rate,elbow_counts,closed_a,closed_b,fresh,theta1_est,theta2_est,"
         "theta1_dot_est,theta2_dot_est,gripper_distance,pivot_arm,pivot_x,target_x,theta1_true,theta2_true,"
         "theta1_dot_true,theta2_dot_true,pivot_arm_true,pivot_x_true\n"
         "0,calibrate,,0,0,0,0.005,-5903,1,1,1,-0.6435011087932844,-1.8545904360032244,0,0,1.2000000000000002,0,0.6,"
         "1.2,-0.6435011087932844,-1.8545904360032244,0,0,0,0.6\n";
}

struct Case {
  const char* name;
  std::map<std::string, std::string> files;  // written into the case's directory first
  Args args;                                  // brachio's arguments (or the emulator's, see `emulator`)
  std::vector<std::string> mentions;          // each must be in the error line
  int exit = 2;
  bool emulator = false;                      // run brachio-emulator instead of brachio
  std::vector<std::string> fifos = {};        // named pipes created in the directory
  std::vector<std::string> directories = {};  // directories created in the directory
};

class BadInput : public brachio::testing::CliTest {
 protected:
  void Check(const Case& c) {
    SCOPED_TRACE(c.name);
    const fs::path dir = work_ / c.name;
    fs::create_directories(dir);
    for (const auto& [name, text] : c.files) WriteText(dir / name, text);
    for (const auto& name : c.fifos) ASSERT_EQ(::mkfifo((dir / name).c_str(), 0644), 0) << name;
    for (const auto& name : c.directories) fs::create_directories(dir / name);
    const auto before = Listing(dir);
    Args args = c.args;
    if (c.emulator) {
      args.insert(args.begin(), {"--listen", "udp://127.0.0.1:1"});
    }
    const brachio::testing::CliResult r =
        c.emulator ? brachio::testing::RunProgram(BRACHIO_EMULATOR, dir, capture_, args)
                   : brachio::testing::RunBrachio(dir, capture_, args);
    EXPECT_LT(r.seconds, 30.0) << "took " << r.seconds << " s\n" << r;
    if (c.exit == 2) {
      brachio::testing::ExpectBadInputResult(r, c.mentions);
    } else {
      EXPECT_EQ(r.exit_code, c.exit) << r;
      for (const auto& m : c.mentions) EXPECT_NE(r.err.find(m), std::string::npos) << "'" << m << "' not in\n" << r;
    }
    EXPECT_EQ(Listing(dir), before) << "files written or removed\n" << r;
  }

  static std::vector<std::string> Listing(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(dir)) names.push_back(fs::relative(e.path(), dir).string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

// --- files that are not files: nothing may block on them -----------------------------------------

TEST_F(BadInput, WhatIsNotARegularFileIsNamedAndNothingBlocks) {
  const std::vector<Case> cases = {
      {"model_fifo", {}, {"model", "show", "m.yaml"}, {"m.yaml", "not a regular file"}, 2, false, {"m.yaml"}},
      {"model_dir", {}, {"model", "show", "m.yaml"}, {"m.yaml", "is a directory"}, 2, false, {}, {"m.yaml"}},
      {"model_device", {}, {"simulate", "--model", "/dev/zero.yaml", "--voltage", "zero"}, {"/dev/zero.yaml"}},
      {"model_chardev", {}, {"model", "show", "/dev/null"}, {"/dev/null", "not a regular file"}},
      {"config_fifo", {}, {"config", "check", "c.yaml"}, {"c.yaml", "not a regular file"}, 2, false, {"c.yaml"}},
      {"config_dir_run", {}, {"run", "c.yaml"}, {"c.yaml", "is a directory"}, 2, false, {}, {"c.yaml"}},
      {"problem_fifo", {}, {"design", "p.yaml"}, {"p.yaml", "not a regular file"}, 2, false, {"p.yaml"}},
      {"study_fifo", {}, {"study", "s.yaml", "-o", "out"}, {"s.yaml"}, 2, false, {"s.yaml"}},
      {"study_dir", {}, {"study", "s.yaml", "-o", "out"}, {"s.yaml"}, 2, false, {}, {"s.yaml"}},
      {"voltage_fifo", {}, {"simulate", "--voltage", "v.csv"}, {"v.csv", "not a regular file"}, 2, false, {"v.csv"}},
      {"runlog_fifo", {}, {"animate", "log.csv", "-o", "a.gif"}, {"log.csv", "not a regular file"}, 2, false, {"log.csv"}},
      {"emulator_config_fifo", {}, {"--config", "c.yaml", "--lockstep"}, {"c.yaml", "not a regular file"}, 2, true,
       {"c.yaml"}},
  };
  for (const Case& c : cases) Check(c);
}

// --- numbers: non-finite, out of range, implausible -------------------------------------------------

TEST_F(BadInput, NumbersThatAreNotNumbersOrNotPlausible) {
  const std::map<std::string, std::string> config = {{"c.yaml", Config()}};
  const std::map<std::string, std::string> with_u = {{"c.yaml", Config()}, {"u.yaml", Source("problems/uncertainty-paper.yaml")}};
  const std::vector<Case> cases = {
      {"voltage_step_huge", {}, {"simulate", "--voltage", "step:1e300"}, {"--voltage", "implausible"}},
      {"voltage_sine_fast", {}, {"simulate", "--voltage", "sin:1,1e9"}, {"--voltage"}},
      {"voltage_table_huge", {{"v.csv", "t,voltage\n0,0\n1,1e300\n"}}, {"simulate", "--voltage", "v.csv"},
       {"v.csv", "implausible"}},
      {"initial_huge_rate", {}, {"simulate", "--voltage", "zero", "--initial", "0,0,1e300,0"}, {"--initial", "implausible"}},
      {"initial_nan", {}, {"simulate", "--voltage", "zero", "--initial", "0,nan,0,0"}, {"--initial"}},
      {"omega_huge_flag", {}, {"simulate", "--controller", "ladder", "--omega", "1e300"}, {"--omega", "out of range"}},
      {"ke_huge_flag", {}, {"design", "swingup", "--ke", "1e308"}, {"--ke", "out of range"}},
      {"limit_margin_zero", {}, {"design", "swingup", "--search", "--limit-margin", "0"}, {"--limit-margin", "out of range"}},
      {"limit_margin_above_one", {}, {"design", "swingup", "--search", "--limit-margin", "1.5", "-o", "c.yaml"},
       {"--limit-margin", "out of range"}},
      {"limit_margin_negative_map", {}, {"map", "swingup", "--ke", "0.1:1:3", "--energy-ratio", "1:1.2:3", "--limit-margin", "-0.5", "-o", "m.csv"},
       {"--limit-margin", "out of range"}},
      {"omega_huge_config", {{"c.yaml", Replace(Config(), "omega: 3.36 rad/s", "omega: 1e300 rad/s")}},
       {"config", "check", "c.yaml"}, {"c.yaml", "rungs[0].omega", "out of range"}},
      {"mass_huge_model", {{"m.yaml", Replace(Model(), "m1: 3.499 kg", "m1: 1e300 kg")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "m1", "implausible"}},
      // --- the model's optional terms and the other arm's pivot ---
      {"pivot_b_other_length", {{"m.yaml", Replace(Source("problems/models/table1-arms.yaml"), "  l1: 0.50 m\n  l2: 0.50 m\n  lc1: 0.167 m",
                                               "  l1: 0.45 m\n  l2: 0.50 m\n  lc1: 0.167 m")}},
       {"model", "show", "m.yaml"}, {"error: m.yaml: pivot_b.l1: 0.45 differs from parameters.l2 (arm B's length)"}},
      {"offset_beyond_the_link", {{"m.yaml", Replace(Model(), "  g: 9.81 m/s^2", "  g: 9.81 m/s^2\n  e2: 0.6 m")}},
       {"model", "show", "m.yaml"}, {"error: m.yaml: parameters.e2: |e2| = 0.6 m exceeds the link's length 0.5 m"}},
      {"armature_negative", {{"m.yaml", Replace(Model(), "  g: 9.81 m/s^2", "  g: 9.81 m/s^2\n  Ia: -0.01 kg*m^2")}},
       {"model", "show", "m.yaml"}, {"error: m.yaml: parameters.Ia:", "out of range"}},
      {"lag_in_a_config", {{"c.yaml", Replace(Config(), "    g: 9.81 m/s^2", "    g: 9.81 m/s^2\n    Td: 20 s")}},
       {"config", "check", "c.yaml"}, {"c.yaml", "model.parameters.Td", "out of range"}},
      {"mass_huge_in_config", {{"c.yaml", Replace(Config(), "m2: 1.232 kg", "m2: 1e300 kg")}}, {"run", "c.yaml"},
       {"c.yaml", "m2", "implausible"}},
      {"duration_nan", {}, {"simulate", "--voltage", "zero", "--duration", "nan"}, {"--duration"}},
      {"duration_inf", {}, {"simulate", "--voltage", "zero", "--duration", "inf"}, {"--duration"}},
      {"verify_samples_zero", with_u, {"verify", "c.yaml", "--uncertainty", "u.yaml",
       "--samples", "0", "-o", "s.csv"}, {"--samples"}},
      {"verify_threads_zero", with_u, {"verify", "c.yaml", "--uncertainty", "u.yaml",
       "-j", "0", "-o", "s.csv"}, {"-j"}},
      {"verify_start_bad", with_u, {"verify", "c.yaml", "--uncertainty", "u.yaml",
       "--start", "floor"}, {"--start", "floor"}},
      {"robust_family", with_u, {"design", "ladder", "--spacing", "0.5:0.6:3", "--robust",
       "u.yaml"}, {"--robust", "one ladder"}},
      {"robust_samples_few", with_u, {"design", "ladder", "--spacing", "0.6", "--robust",
       "u.yaml", "--robust-samples", "2", "-o", "r.yaml"}, {"--robust-samples"}},
      {"run_seed_negative", config, {"run", "c.yaml", "--seed", "-1"}, {"--seed"}},
      {"run_rungs_negative", config, {"run", "c.yaml", "--rungs", "-1"}, {"--rungs"}},
      {"run_rungs_huge", config, {"run", "c.yaml", "--rungs", "20000"}, {"--rungs"}},
      {"run_max_time_negative", config, {"run", "c.yaml", "--max-time", "-1"}, {"--max-time"}},
      {"run_link_timeout_huge", config, {"run", "c.yaml", "--robot", "udp://127.0.0.1:1", "--link-timeout", "5"},
       {"--link-timeout"}},
      {"run_link_timeout_past_period", config,
       {"run", "c.yaml", "--robot", "udp://127.0.0.1:1", "--realtime", "--link-timeout", "0.005"}, {"--link-timeout"}},
      {"run_spin_negative", config, {"run", "c.yaml", "--spin", "-1"}, {"--spin"}},
      {"run_cpu_bad", config, {"run", "c.yaml", "--cpu", "-5"}, {"--cpu"}},
      {"run_cable_drag", config, {"run", "c.yaml", "--cable-drag", "nan"}, {"--cable-drag"}},
      {"map_threads_zero", {}, {"map", "swingup", "--ke", "0.1:1:3", "--energy-ratio", "1:1.2:3", "-j", "0", "-o", "m.csv"},
       {"-j"}},
      {"map_too_big", {},
       {"map", "swingup", "--ke", "0.01:1:1000", "--energy-ratio", "0.9:1.3:1000", "-o", "m.csv"},
       {"1000000 rollouts", "--max-rollouts"}},
      {"animate_fps_zero", {{"log.csv", RunLog()}}, {"animate", "log.csv", "-o", "a.gif", "--fps", "0"}, {"--fps"}},
      {"animate_speed_huge", {{"log.csv", RunLog()}}, {"animate", "log.csv", "-o", "a.gif", "--speed", "1e9"},
       {"--speed"}},
      {"animate_interval_zero", {{"log.csv", RunLog()}}, {"animate", "log.csv", "-o", "a.svg", "--interval", "0"},
       {"--interval"}},
      {"emulator_idle_negative", config, {"--config", "c.yaml", "--idle-exit", "-1"}, {"--idle-exit"}, 2, true},
      {"emulator_idle_nan", config, {"--config", "c.yaml", "--idle-exit", "nan"}, {"--idle-exit"}, 2, true},
      {"emulator_seed_negative", config, {"--config", "c.yaml", "--seed", "-3"}, {"--seed"}, 2, true},
      // Figures and bounded output: a run asking for more than 1e7 samples names the count and
      // the memory it would take.
      {"simulate_samples_beyond_limit", {}, {"simulate", "--voltage", "zero", "--duration", "3600", "--output-rate", "1e4", "-o", "t.csv"},
       {"--output-rate", "3.6e+07 samples", "GB in memory"}},
  };
  for (const Case& c : cases) Check(c);
}

// --- a flag and a config field of the same quantity are checked the same way ------------------------

TEST_F(BadInput, FlagsAndConfigsAgreeAndErrorsNameWhatTheUserGave) {
  const std::map<std::string, std::string> swingup = {{"s.yaml", SwingUpConfig()}};
  const std::vector<Case> cases = {
      {"kick_voltage_flag", swingup, {"run", "s.yaml", "--start", "hanging", "--kick-voltage", "50", "--log", "x.csv"},
       {"--kick-voltage", "voltage limit"}},
      {"kick_duration_flag", swingup, {"run", "s.yaml", "--start", "hanging", "--kick-duration", "10", "--log", "x.csv"},
       {"--kick-duration", "out of range"}},
      {"kick_voltage_config", {{"s.yaml", Replace(SwingUpConfig(), "voltage: 3 V", "voltage: 50 V")}},
       {"run", "s.yaml", "--start", "hanging", "--log", "x.csv"}, {"s.yaml", "law.swingup.kick.voltage"}},
      {"rungs_in_config", {{"c.yaml", Replace(Config(), "rungs:\n", "rungs:\n" + [] {
                                                  std::string r;
                                                  for (int i = 0; i < 10001; ++i) r += "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n";
                                                  return r;
                                                }())}},
       {"config", "check", "c.yaml"}, {"c.yaml", "rungs", "at most 10000"}},
      {"hanging_with_a_ladder_config", {{"c.yaml", Config()}}, {"run", "c.yaml", "--start", "hanging"}, {"--start"}},
      {"required_flag_says_what", {}, {"design", "ladder"}, {"--spacing", "required"}},
      {"unknown_flag", {}, {"simulate", "--frobnicate"}, {"--frobnicate"}},
      {"problem_flag_of_the_other_kind", {{"p.yaml", Problem()}}, {"design", "p.yaml", "--ke", "0.3"}, {"--ke"}},
      {"problem_field_by_file", {{"p.yaml", Replace(Problem(), "condition: symmetric", "condition: up")}},
       {"design", "p.yaml"}, {"p.yaml", "ladder.condition", "up"}},
      {"problem_field_by_flag", {{"p.yaml", Problem()}}, {"design", "p.yaml", "--spacing", "2"}, {"--spacing"}},
  };
  for (const Case& c : cases) Check(c);
}

// --- messages that mislead no one --------------------------------------------------------------------

TEST_F(BadInput, MessagesNameTheUsersPathAndTheReason) {
  const std::vector<Case> cases = {
      {"model_is_a_directory", {}, {"model", "show", "models"}, {"models", "is a directory"}, 2, false, {}, {"models"}},
      {"binary_csv_escaped", {{"v.csv", std::string("t,voltage\n0,1\0\x01,2\n", 19)}}, {"simulate", "--voltage", "v.csv"},
       {"v.csv", "\\x00\\x01"}},
      {"output_is_a_directory", {}, {"simulate", "--voltage", "zero", "-o", "out"}, {"--output", "is a directory"}, 2, false,
       {}, {"out"}},
      {"output_under_a_file", {{"f", "x"}}, {"simulate", "--voltage", "zero", "-o", "f/run.csv"}, {"--output", "not a directory"}},
      {"output_dir_missing", {}, {"simulate", "--voltage", "zero", "-o", "no/run.csv"}, {"--output", "does not exist"}},
      {"missing_file", {}, {"config", "check", "none.yaml"}, {"none.yaml", "No such file"}},
      // Records: `-` (the standard output) names at most one output, and never a figure.
      {"dash_twice", {}, {"simulate", "--voltage", "zero", "-o", "-", "--plot", "-"}, {"--plot", "already taken by --output"}},
      {"dash_figure", {}, {"simulate", "--voltage", "zero", "--plot", "-"}, {"--plot", "'-'", ".svg or .png"}},
  };
  for (const Case& c : cases) Check(c);
}

// --- files of every type: syntax, keys, units -------------------------------------------------------

TEST_F(BadInput, EveryFileTypeRefusesBadContentNamingTheField) {
  const std::vector<Case> cases = {
      {"model_unknown_key", {{"m.yaml", Replace(Model(), "limits:", "extra: 1\nlimits:")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "extra", "unknown key"}},
      {"model_wrong_unit", {{"m.yaml", Replace(Model(), "m1: 3.499 kg", "m1: 3.499 m")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "m1"}},
      {"model_syntax", {{"m.yaml", "model: [\n"}}, {"model", "show", "m.yaml"}, {"m.yaml", "YAML syntax error"}},
      // A file is one YAML document: a second one, or anything after '...', is refused (not ignored).
      {"model_second_document", {{"m.yaml", Model() + "---\nmodel: other\n"}}, {"model", "show", "m.yaml"},
       {"m.yaml", "line", "second YAML document"}},
      {"config_junk_after_end", {{"c.yaml", Config() + "...\njunk\n"}}, {"config", "check", "c.yaml"},
       {"c.yaml", "line", "second YAML document"}},
      {"problem_second_document", {{"p.yaml", Problem() + "---\n"}}, {"design", "p.yaml", "-o", "c.yaml"},
       {"p.yaml", "second YAML document"}},
      {"config_unknown_key", {{"c.yaml", Replace(Config(), "capture:", "gains: {}\ncapture:")}},
       {"config", "check", "c.yaml"}, {"c.yaml", "gains", "unknown key"}},
      {"config_wrong_unit", {{"c.yaml", Replace(Config(), "omega: 3.36 rad/s", "omega: 3.36 Hz")}},
       {"config", "check", "c.yaml"}, {"c.yaml", "rungs[0].omega"}},
      {"config_unknown_law", {{"c.yaml", Replace(Config(), "kind: ladder", "kind: rope")}}, {"run", "c.yaml"},
       {"c.yaml", "law.kind", "rope"}},
      {"problem_unknown_key", {{"p.yaml", Replace(Problem(), "kind: ladder", "kind: ladder\nseed: 1")}},
       {"design", "p.yaml"}, {"p.yaml", "seed", "unknown key"}},
      {"problem_wrong_unit", {{"p.yaml", Replace(SwingUpProblem(), "horizon: 15 s", "horizon: 15 m")}},
       {"design", "p.yaml"}, {"p.yaml", "swingup.horizon"}},
      {"problem_limit_margin_zero", {{"p.yaml", Replace(SwingUpProblem(), "limit_margin: 0.9", "limit_margin: 0")}},
       {"design", "p.yaml", "-o", "c.yaml"}, {"p.yaml", "swingup.limit_margin", "out of range"}},
      {"study_unknown_key", {{"s.yaml", Study() + "extra: 1\n"}}, {"study", "s.yaml", "-o", "out"}, {"s.yaml", "extra"}},
      {"study_second_document", {{"s.yaml", Study() + "---\nstudy: other\n"}}, {"study", "s.yaml", "-o", "out"},
       {"s.yaml", "second YAML document"}},
      {"study_table_is_the_manifest",
       {{"s.yaml", Replace(Study(), "table: omega-vs-spacing.csv", "table: manifest.json")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "outputs.table", "manifest"}},
      {"study_bad_model_leaves_no_folder", {{"s.yaml", Replace(Study(), "table1", "nosuch")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "nosuch"}},
      {"study_failing_at_run_time_leaves_no_folder",
       {{"s.yaml", Replace(Replace(Source("studies/swingup-capture-map.yaml"), "spacing: 0.6 m", "spacing: 0.05 m"),
                           "count: 60", "count: 3")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "parameters.spacing", "no ladder omega"}},
      {"study_too_big", {{"s.yaml", Replace(Source("studies/swingup-capture-map.yaml"), "count: 60", "count: 6000")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "rollouts", "--max-rollouts"}},
      {"verify_study_missing_config", {{"s.yaml", VerifyStudy()}}, {"study", "s.yaml", "-o", "out"},
       {"s.yaml", "parameters.configs[0].file", "c.yaml"}},
      {"verify_study_bad_start", {{"c.yaml", Config()}, {"s.yaml", Replace(VerifyStudy(), "start: ceiling", "start: sideways")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "parameters.configs[0].start", "ceiling or hanging"}},
      {"verify_study_config_named_twice",
       {{"c.yaml", Config()},
        {"s.yaml", Replace(VerifyStudy(), "start: ceiling}\n", "start: ceiling}\n    - {name: a, file: c.yaml}\n")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "parameters.configs[1].name", "twice"}},
      {"verify_study_error_too_large", {{"c.yaml", Config()}, {"s.yaml", Replace(VerifyStudy(), "30 %", "120 %")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "parameters.c2_error[1]", "0 to 90 %"}},
      {"verify_study_error_twice", {{"c.yaml", Config()}, {"s.yaml", Replace(VerifyStudy(), "30 %", "0 %")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "parameters.c2_error[1]", "twice"}},
      {"verify_study_mass_error_not_a_list", {{"c.yaml", Config()}, {"s.yaml", Replace(VerifyStudy(), "[5 %]", "5 %")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "parameters.mass_error", "list"}},
      {"verify_study_no_samples", {{"c.yaml", Config()}, {"s.yaml", Replace(VerifyStudy(), "samples: 10", "samples: 0")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "parameters.samples", "integer"}},
      {"verify_study_unknown_key", {{"c.yaml", Config()}, {"s.yaml", Replace(VerifyStudy(), "samples: 10", "samples: 10\n  spread: 1")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "spread", "unknown key"}},
      {"study_negative_threads", {{"s.yaml", Study()}}, {"study", "s.yaml", "-o", "out", "-j", "-1"}, {"-j", "threads"}},
      {"uncertainty_unknown_parameter", {{"c.yaml", Config()}, {"u.yaml", "uncertainty: u\nplant:\n  m7: {fixed: 1 kg}\n"}},
       {"verify", "c.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}, {"u.yaml", "plant.m7", "unknown key"}},
      {"uncertainty_group_not_positive_definite",
       {{"c.yaml", Config()},
        {"u.yaml", Source("problems/uncertainty-paper.yaml") +
                       "groups:\n  - {name: g, members: [m1, m2, c2], correlation: -0.7}\n"}},
       {"verify", "c.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}, {"u.yaml", "groups[0].correlation", "positive definite"}},
      {"uncertainty_group_member_twice",
       {{"c.yaml", Config()},
        {"u.yaml", Source("problems/uncertainty-paper.yaml") +
                       "groups:\n  - {name: g, members: [m1, m2], correlation: 0.5}\n  - {name: h, members: [m2, c2], correlation: 0.5}\n"}},
       {"design", "ladder", "--spacing", "0.6", "--robust", "u.yaml", "-o", "r.yaml"}, {"u.yaml", "groups[1].members[0]", "one group"}},
      {"uncertainty_wrong_unit",
       {{"c.yaml", Config()}, {"u.yaml", "uncertainty: u\nplant:\n  m1: {distribution: uniform, absolute: 1 m}\n"}},
       {"verify", "c.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}, {"u.yaml", "plant.m1.absolute"}},
      {"uncertainty_syntax", {{"c.yaml", Config()}, {"u.yaml", "plant: [\n"}}, {"verify", "c.yaml", "--uncertainty", "u.yaml"},
       {"u.yaml", "YAML syntax error"}},
      {"uncertainty_for_robust", {{"u.yaml", "uncertainty: u\nplant:\n  c2: {distribution: gamma, relative: 5 %}\n"}},
       {"design", "ladder", "--spacing", "0.6", "--robust", "u.yaml", "-o", "r.yaml"}, {"u.yaml", "plant.c2.distribution"}},
      {"voltage_csv_bad_row", {{"v.csv", "t,voltage\n0,1\nx,2\n"}}, {"simulate", "--voltage", "v.csv"}, {"v.csv", "line 3"}},
      {"voltage_csv_decreasing", {{"v.csv", "t,voltage\n1,1\n0,2\n"}}, {"simulate", "--voltage", "v.csv"},
       {"v.csv", "increase"}},
      {"runlog_unknown_phase", {{"log.csv", Replace(RunLog(), ",calibrate,", ",dancing,")}},
       {"animate", "log.csv", "-o", "a.gif"}, {"log.csv", "phase", "dancing"}},
      {"runlog_unknown_event", {{"log.csv", Replace(RunLog(), ",calibrate,,", ",calibrate,jump,")}},
       {"animate", "log.csv", "-o", "a.gif"}, {"log.csv", "event", "jump"}},
      {"runlog_missing_column", {{"log.csv", Replace(RunLog(), "t,phase,", "t,")}}, {"animate", "log.csv", "-o", "a.gif"},
       {"log.csv"}},
      // --- ladder uncertainty: the `ladder` section's entries, named down to the field
      {"ladder_uncertainty_relative",
       {{"c.yaml", Config()}, {"u.yaml", "uncertainty: u\nladder:\n  each: {x: {distribution: normal, relative: 5 %}}\n"}},
       {"verify", "c.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}, {"u.yaml", "ladder.each.x.relative", "absolute"}},
      {"ladder_uncertainty_wrong_unit",
       {{"c.yaml", Config()}, {"u.yaml", "uncertainty: u\nladder:\n  each: {y: {distribution: normal, absolute: 1 kg}}\n"}},
       {"verify", "c.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}, {"u.yaml", "ladder.each.y.absolute", "length"}},
      {"ladder_uncertainty_range_reversed",
       {{"c.yaml", Config()}, {"u.yaml", "uncertainty: u\nladder:\n  whole: {x: {distribution: uniform, from: 1 cm, to: -1 cm}}\n"}},
       {"verify", "c.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}, {"u.yaml", "ladder.whole.x", "from <= to"}},
      {"ladder_uncertainty_unknown_coordinate",
       {{"c.yaml", Config()}, {"u.yaml", "uncertainty: u\nladder:\n  each: {z: {fixed: 1 cm}}\n"}},
       {"verify", "c.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}, {"u.yaml", "ladder.each.z", "unknown key"}},
      {"ladder_uncertainty_start_bar",
       {{"c.yaml", Config()}, {"u.yaml", "uncertainty: u\nladder:\n  bars:\n    0: {y: {fixed: 1 cm}}\n"}},
       {"verify", "c.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}, {"u.yaml", "ladder.bars.0", "does not move"}},
      {"ladder_uncertainty_bar_not_an_index",
       {{"u.yaml", "uncertainty: u\nladder:\n  bars:\n    third: {y: {fixed: 1 cm}}\n"}},
       {"design", "ladder", "--spacing", "0.6", "--robust", "u.yaml", "-o", "r.yaml"}, {"u.yaml", "ladder.bars.third", "bar index"}},
  };
  for (const Case& c : cases) Check(c);
}

// --- URDF import, model export, the MuJoCo cross-check ------------------------------------------------

// The import of the AcroMonk URDF with one thing wrong; each refused with the element named and
// nothing written (the -o file is in the case's directory, so "nothing written" covers it).
Args Import(const std::vector<std::string>& extra = {}) {
  Args a = {"model", "import", "r.urdf", "--pivot-link", "hook_1", "--elbow-joint", "joint_1", "--tip-frame", "hook_2",
            "-o", "m.yaml"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST_F(BadInput, UrdfImportRefusesWhatIsNotAPlanarTwoLinkChain) {
  const std::string elbow_axis = "      xyz=\"0.0221 0.31401 -0.02\"\n      rpy=\"0 0 0\" />\n    <parent\n      link=\"hook_1\" />\n"
                                 "    <child\n      link=\"link_2\" />\n    <axis\n      xyz=\"1 0 0\" />";
  const std::vector<Case> cases = {
      {"urdf_malformed_xml", {{"r.urdf", Replace(Urdf(), "</robot>", "</robt>")}}, Import(),
       {"r.urdf", "line", "malformed XML"}},
      {"urdf_not_a_robot", {{"r.urdf", "<?xml version=\"1.0\"?>\n<mujoco/>\n"}}, Import(), {"r.urdf", "<mujoco>", "<robot>"}},
      {"urdf_empty", {{"r.urdf", ""}}, Import(), {"r.urdf", "malformed XML"}},
      {"urdf_urdfdom_refuses", {{"r.urdf", Replace(Urdf(), "<child\n      link=\"link_2\" />", "<child\n      link=\"nolink\" />")}},
       Import(), {"r.urdf", "robot", "not a valid URDF"}},
      {"urdf_joint_to_itself", {{"r.urdf", Replace(Urdf(), "<parent\n      link=\"hook_1\" />\n    <child\n      link=\"link_2\" />",
                                                   "<parent\n      link=\"link_2\" />\n    <child\n      link=\"link_2\" />")}},
       Import(), {"r.urdf", "joint joint_1", "both link link_2"}},
      {"urdf_loop", {{"r.urdf", Replace(Urdf(), "<parent\n      link=\"Base\" />\n    <child\n      link=\"hook_1\" />",
                                        "<parent\n      link=\"hook_2\" />\n    <child\n      link=\"hook_1\" />")}},
       Import(), {"r.urdf", "lead back to it"}},
      {"urdf_not_utf8", {{"r.urdf", Replace(Urdf(), "SolidWorks", "Solid\xffWorks")}}, Import(),
       {"r.urdf", "document", "not UTF-8"}},
      {"urdf_not_planar", {{"r.urdf", Replace(Urdf(), elbow_axis, Replace(elbow_axis, "xyz=\"1 0 0\"", "xyz=\"0 1 0\""))}},
       Import(), {"r.urdf", "joint joint_1", "not parallel", "not planar"}},
      {"urdf_axis_not_normal_to_plane", {{"r.urdf", Urdf()}}, Import({"--plane", "xy"}),
       {"r.urdf", "joint virtul_joint_hook_1", "not normal to the xy plane"}},
      {"urdf_one_joint_only", {{"r.urdf", Urdf()}},
       {"model", "import", "r.urdf", "--pivot-link", "hook_1", "--elbow-joint", "joint_1", "--tip-frame", "hook_1", "-o",
        "m.yaml"},
       {"r.urdf", "1 moving joints", "expected two revolute joints"}},
      {"urdf_three_joints", {{"r.urdf", Replace(Urdf(), "name=\"virtual_joint_hook_2\"\n    type=\"fixed\">",
                                                "name=\"virtual_joint_hook_2\"\n    type=\"continuous\">")}},
       Import(), {"r.urdf", "3 moving joints", "expected two revolute joints"}},
      {"urdf_prismatic_elbow", {{"r.urdf", Replace(Urdf(), "name=\"joint_1\"\n    type=\"revolute\">",
                                                   "name=\"joint_1\"\n    type=\"prismatic\">")}},
       Import(), {"r.urdf", "joint joint_1", "prismatic", "expected a revolute joint"}},
      {"urdf_unknown_pivot_link", {{"r.urdf", Urdf()}},
       {"model", "import", "r.urdf", "--pivot-link", "hook_9", "--elbow-joint", "joint_1", "--tip-frame", "hook_2", "-o",
        "m.yaml"},
       {"--pivot-link", "hook_9", "no such link"}},
      {"urdf_unknown_elbow", {{"r.urdf", Urdf()}},
       {"model", "import", "r.urdf", "--pivot-link", "hook_1", "--elbow-joint", "elbow", "--tip-frame", "hook_2", "-o",
        "m.yaml"},
       {"--elbow-joint", "elbow", "no such joint"}},
      {"urdf_negative_mass", {{"r.urdf", Replace(Urdf(), "value=\"1.0419\"", "value=\"-1.0419\"")}}, Import(),
       {"r.urdf", "link hook_1", "mass"}},
      {"urdf_no_tip", {{"r.urdf", Urdf()}},
       {"model", "import", "r.urdf", "--pivot-link", "hook_1", "--elbow-joint", "joint_1", "-o", "m.yaml"},
       {"--tip-frame", "missing"}},
      {"urdf_both_tips", {{"r.urdf", Urdf()}}, Import({"--tip", "0,0.3,0"}), {"--tip", "not both"}},
      {"urdf_bad_plane", {{"r.urdf", Urdf()}}, Import({"--plane", "zx"}), {"--plane", "zx", "expected auto"}},
      {"urdf_bad_damping", {{"r.urdf", Urdf()}}, Import({"--damping", "0.1"}), {"--damping", "D1,D2"}},
      {"urdf_fifo", {}, Import(), {"r.urdf", "not a regular file"}, 2, false, {"r.urdf"}},
      {"urdf_missing", {}, Import(), {"r.urdf", "No such file"}},
      {"urdf_output_dir_missing", {{"r.urdf", Urdf()}},
       {"model", "import", "r.urdf", "--pivot-link", "hook_1", "--elbow-joint", "joint_1", "--tip-frame", "hook_2", "-o",
        "no/m.yaml"},
       {"-o", "does not exist"}},
      {"export_neither", {}, {"model", "export", "table1"}, {"--mjcf", "exactly one"}},
      {"export_both", {}, {"model", "export", "table1", "--mjcf", "a.xml", "--urdf", "a.urdf"}, {"--mjcf", "exactly one"}},
      {"export_unknown_model", {}, {"model", "export", "nosuch", "--mjcf", "a.xml"}, {"MODEL", "nosuch"}},
      {"export_unreachable_bars", {}, {"model", "export", "table1", "--mjcf", "a.xml", "--spacing", "1.5"}, {"--spacing"}},
      {"crosscheck_step_not_dividing", {}, {"crosscheck", "point-mass", "--step", "3e-4"}, {"--step", "divide"}},
      {"crosscheck_bad_initial", {}, {"crosscheck", "point-mass", "--initial", "1,2,3"}, {"--initial", "theta1"}},
      {"crosscheck_nan_initial", {}, {"crosscheck", "point-mass", "--initial", "nan,0,0,0"}, {"--initial"}},
      {"crosscheck_bad_duration", {}, {"crosscheck", "point-mass", "--duration", "-1"}, {"--duration"}},
      {"crosscheck_bad_voltage", {}, {"crosscheck", "point-mass", "--voltage", "sin:1"}, {"--voltage"}},
      {"crosscheck_unknown_model", {}, {"crosscheck", "nosuch"}, {"MODEL", "nosuch"}},
  };
  for (const Case& c : cases) Check(c);
}

// --- bars as points in run logs and the model export (issue 22: run logs, figures, MJCF export) ---

// RunLog() as this version writes it: the y columns beside the x ones, `pivot_y` its pivot's y.
std::string RunLogWithY(const std::string& pivot_y) {
  std::string log = Replace(RunLog(), "pivot_x,target_x,", "pivot_x,pivot_y,target_x,target_y,");
  log = Replace(log, "pivot_x_true\n", "pivot_x_true,pivot_y_true\n");
  log = Replace(log, ",0,0.6,1.2,", ",0,0.6," + pivot_y + ",1.2,0,");
  return Replace(log, ",0,0,0,0.6\n", ",0,0,0,0.6,0\n");
}

TEST_F(BadInput, BarsAsPointsInLogsAndExportsRefuseWhatIsIncompleteOrOutOfReach) {
  ASSERT_NE(RunLogWithY("0"), RunLog());
  const std::vector<Case> cases = {
      {"runlog_pivot_y_without_target_y",
       {{"log.csv", Replace(Replace(RunLogWithY("0"), "target_x,target_y,", "target_x,"), ",1.2,0,", ",1.2,")}},
       {"animate", "log.csv", "-o", "a.gif"}, {"log.csv", "target_y", "missing column"}},
      {"runlog_pivot_y_not_finite", {{"log.csv", RunLogWithY("nan")}}, {"animate", "log.csv", "-o", "a.gif"},
       {"log.csv", "line 2", "pivot_y"}},
      {"export_spacing_and_config", {{"c.yaml", Config()}},
       {"model", "export", "table1", "--mjcf", "a.xml", "--spacing", "0.6", "--config", "c.yaml"},
       {"--spacing", "--config", "not both"}},
      {"export_config_bars_out_of_reach", {{"c.yaml", Replace(Config(), "spacing: 0.6 m", "spacing: 0.7 m")}},
       {"model", "export", "acromonk", "--mjcf", "a.xml", "--config", "c.yaml"},
       {"c.yaml", "ladder.spacing", "out of reach", "l1 + l2"}},
      {"export_config_missing", {}, {"model", "export", "table1", "--mjcf", "a.xml", "--config", "c.yaml"}, {"c.yaml"}},
  };
  for (const Case& c : cases) Check(c);
}

}  // namespace

// --- the target-dynamics laws' conditions: refused where a law is designed, not at loading -------

namespace {
std::string UnequalModel() { return Replace(Model(), "  l2: 0.50 m", "  l2: 0.60 m"); }
}  // namespace

TEST_F(BadInput, UnequalLinksLoadButNoLawIsDesignedForThem) {
  const std::vector<Case> cases = {
      {"design_ladder_unequal", {{"unequal.yaml", UnequalModel()}},
       {"design", "ladder", "--model", "unequal.yaml", "--spacing", "0.6", "-o", "c.yaml"},
       {"unequal.yaml", "parameters.l2", "differs from l1"}},
  };
  for (const Case& c : cases) Check(c);
  // `model show` reads the model and says the laws cannot use it.
  WriteText(work_ / "unequal.yaml", UnequalModel());
  const brachio::testing::CliResult r = Run({"model", "show", "unequal.yaml"});
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.out.find("l2" + std::string(10, ' ') + "0.6"), std::string::npos) << r;
  EXPECT_NE(r.out.find("the target-dynamics laws (ladder, swing-up) cannot use this model: l2: l2 = 0.6 m differs"),
            std::string::npos)
      << r;
}

// --- identification: logs, column maps, --fit, windows ---------------------------------------------

namespace {
// A trajectory as `brachio simulate -o` writes it: `rows` samples 2 ms apart of a swing (or of
// a robot at rest when `still`).
std::string Trajectory(int rows, bool still = false) {
  std::string text = "t,theta1,theta2,theta1_dot,theta2_dot,voltage\n";
  for (int i = 0; i < rows; ++i) {
    const double t = 0.002 * i, a = still ? 0.0 : 1.0;
    const double values[] = {t, a * 0.3 * std::sin(3 * t), a * 0.5 * std::sin(5 * t), a * 0.9 * std::cos(3 * t),
                             a * 2.5 * std::cos(5 * t), std::sin(7 * t)};
    for (int k = 0; k < 6; ++k) text += std::to_string(values[k]) + (k == 5 ? "\n" : ",");
  }
  return text;
}
std::string ColumnMap(const std::string& theta1_column) {
  return "columns:\n  time: {column: t, unit: s}\n  theta1: {column: " + theta1_column +
         ", unit: rad}\n  theta2: {column: theta2, unit: rad}\n  input: {column: voltage, unit: V}\nnan: skip\n";
}
}  // namespace

TEST_F(BadInput, IdentifyRefusesBadLogsMapsAndRequests) {
  const std::map<std::string, std::string> log = {{"log.csv", Trajectory(1000)}};
  const auto with = [&](std::map<std::string, std::string> extra) {
    extra.insert(log.begin(), log.end());
    return extra;
  };
  const std::vector<Case> cases = {
      {"identify_few_samples", {{"log.csv", Trajectory(12)}}, {"identify", "log.csv", "--model", "table1"},
       {"log.csv", "rows", "expected at least 20"}},
      {"identify_no_motion", {{"log.csv", Trajectory(500, true)}}, {"identify", "log.csv", "--model", "table1"},
       {"log.csv", "theta1", "no motion"}},
      {"identify_map_missing_column", with({{"map.yaml", ColumnMap("nope")}}),
       {"identify", "log.csv", "--columns", "map.yaml", "--model", "table1"}, {"map.yaml", "columns.theta1.column", "no column \"nope\""}},
      {"identify_fit_unknown", log, {"identify", "log.csv", "--model", "table1", "--fit", "m2,m3"}, {"--fit", "m3", "no such parameter"}},
      {"identify_fit_k_torque", log, {"identify", "log.csv", "--model", "table1", "--fit", "K", "--input", "torque"},
       {"--fit", "K", "cannot be fitted"}},
      {"identify_input_unknown", log, {"identify", "log.csv", "--model", "table1", "--input", "current"}, {"--input", "current"}},
      {"identify_input_mismatch", log, {"identify", "log.csv", "--model", "table1", "--input", "torque", "--fit", "m2"},
       {"log.csv", "input", "in V"}},
      {"identify_window_outside", log, {"identify", "log.csv@5:6", "--model", "table1"}, {"log.csv", "window 5:6", "after the log's end"}},
      {"identify_window_malformed", log, {"identify", "log.csv@1-2", "--model", "table1"}, {"LOG", "expected T0:T1"}},
      {"identify_to_before_from", log, {"identify", "log.csv", "--model", "table1", "--from", "1", "--to", "0.5"},
       {"--to", "expected later than --from"}},
      {"identify_smoothing", log, {"identify", "log.csv", "--model", "table1", "--smoothing", "0"}, {"--smoothing", "expected 0.005 to 1 s"}},
      {"identify_validate_missing", log, {"identify", "log.csv", "--model", "table1", "--validate", "other.csv"}, {"other.csv"}},
      {"identify_model_unknown", log, {"identify", "log.csv", "--model", "tabel1"}, {"tabel1"}},
      {"identify_from_nan", log, {"identify", "log.csv", "--model", "table1", "--from", "nan"}, {"--from", "finite"}},
      {"identify_report_is_file", with({{"afile", "x"}}), {"identify", "log.csv", "--model", "table1", "--report", "afile", "-o", "m.yaml"},
       {"--report", "not a folder"}},
      {"identify_output_dir", log, {"identify", "log.csv", "--model", "table1", "-o", "no/such/dir/m.yaml"}, {"--output"}},
      // --report `-`: the standard output takes one file and a report is a folder of several.
      {"identify_report_stdout", log, {"identify", "log.csv", "--model", "table1", "--report", "-"},
       {"error: --report: '-': a report is a folder of files; name a folder"}},
      // A column map's unit: any spelling of the column's dimension, refused in another one.
      {"identify_map_unit_wrong_dimension",
       with({{"map.yaml", Replace(ColumnMap("theta1"), "column: theta1, unit: rad", "column: theta1, unit: ms")}}),
       {"identify", "log.csv", "--columns", "map.yaml", "--model", "table1"},
       {"map.yaml", "columns.theta1.unit", "unit 'ms' is wrong", "an angle: rad, mrad or deg"}},
      // --- a column map's windows (stretches held by the other arm) and the optional terms ---
      {"identify_map_window_backwards",
       with({{"map.yaml", ColumnMap("theta1") + "windows:\n  - {from: 1 s, to: 0.5 s, arm: B}\n"}}),
       {"identify", "log.csv", "--columns", "map.yaml", "--model", "table1"},
       {"map.yaml", "windows[0].to", "not after the window's start"}},
      {"identify_map_window_arm",
       with({{"map.yaml", ColumnMap("theta1") + "windows:\n  - {from: 0.1 s, to: 0.5 s, arm: C}\n"}}),
       {"identify", "log.csv", "--columns", "map.yaml", "--model", "table1"}, {"map.yaml", "windows[0].arm", "'C'"}},
      {"identify_map_window_sign",
       with({{"map.yaml", ColumnMap("theta1") + "windows:\n  - {from: 0.1 s, to: 0.5 s, arm: B, theta2: {sign: 2}}\n"}}),
       {"identify", "log.csv", "--columns", "map.yaml", "--model", "table1"},
       {"map.yaml", "windows[0].theta2.sign", "expected 1 or -1"}},
      {"identify_map_window_overlap",
       with({{"map.yaml", ColumnMap("theta1") + "windows:\n  - {from: 0.1 s, to: 0.5 s, arm: B}\n"
                                                "  - {from: 0.4 s, to: 0.9 s, arm: B}\n"}}),
       {"identify", "log.csv", "--columns", "map.yaml", "--model", "table1"},
       {"map.yaml", "windows[1].from", "overlaps windows[0]"}},
      {"identify_map_window_unknown_key",
       with({{"map.yaml", ColumnMap("theta1") + "windows:\n  - {from: 0.1 s, to: 0.5 s, arm: B, theta3: {sign: -1}}\n"}}),
       {"identify", "log.csv", "--columns", "map.yaml", "--model", "table1"}, {"map.yaml", "windows[0]", "theta3"}},
      {"identify_map_window_absent_column",
       with({{"map.yaml", ColumnMap("theta1") + "windows:\n  - {from: 0.1 s, to: 0.5 s, theta1_dot: {sign: -1}}\n"}}),
       {"identify", "log.csv", "--columns", "map.yaml", "--model", "table1"},
       {"map.yaml", "windows[0].theta1_dot", "no theta1_dot column"}},
      {"identify_fit_term_unknown", log, {"identify", "log.csv", "--model", "table1", "--fit", "m2,Tdd"},
       {"--fit", "Tdd", "no such parameter"}},
      // Identification's priors and fixed parameters (--prior, --fix).
      {"identify_prior_no_sigma", log, {"identify", "log.csv", "--model", "table1", "--prior", "m2=1.2kg"},
       {"error: --prior: m2: '1.2kg': expected VALUE±SIGMA (or VALUE+-SIGMA)"}},
      {"identify_prior_unit", log, {"identify", "log.csv", "--model", "table1", "--prior", "m2=1.2kg+-5s"},
       {"--prior", "m2", "unit 's' is wrong"}},
      {"identify_prior_sigma_zero", log, {"identify", "log.csv", "--model", "table1", "--prior", "m2=1.2kg±0g"},
       {"error: --prior: m2: expected a standard deviation above 0"}},
      {"identify_prior_not_fitted", log, {"identify", "log.csv", "--model", "table1", "--fit", "m2", "--prior", "lc2=0.3m+-1cm"},
       {"error: --prior: lc2: is not fitted (--fit m2)"}},
      {"identify_prior_unknown", log, {"identify", "log.csv", "--model", "table1", "--prior", "m3=1+-1"},
       {"error: --prior: m3: no such parameter"}},
      {"identify_prior_on_fixed", log, {"identify", "log.csv", "--model", "table1", "--fix", "m2", "--prior", "m2=1.2kg+-5g"},
       {"error: --prior: m2: is fixed (--fix)"}},
      {"identify_fix_unknown", log, {"identify", "log.csv", "--model", "table1", "--fix", "q=1"}, {"error: --fix: q: no such parameter"}},
      {"identify_fix_bad_value", log, {"identify", "log.csv", "--model", "table1", "--fix", "d1=fast"}, {"--fix", "d1", "'fast'"}},
      {"identify_fix_outside_bounds", log, {"identify", "log.csv", "--model", "table1", "--fix", "d1=-1"},
       {"error: --fix: d1: -1: expected 0 to"}},
      {"identify_fix_everything", log, {"identify", "log.csv", "--model", "table1", "--fit", "m2", "--fix", "m2"},
       {"error: --fix: fixes every fitted parameter"}},
      {"identify_priors_no_sigma", with({{"p.yaml", "priors:\n  m2: {value: 1 kg}\n"}}),
       {"identify", "log.csv", "--model", "table1", "--priors", "p.yaml"}, {"error: p.yaml: priors.m2.sigma: missing"}},
      {"identify_priors_unknown", with({{"p.yaml", "priors:\n  m3: {value: 1 kg, sigma: 1 g}\n"}}),
       {"identify", "log.csv", "--model", "table1", "--priors", "p.yaml"}, {"error: p.yaml: priors.m3: unknown key"}},
      {"identify_priors_sigma_zero", with({{"p.yaml", "priors:\n  m2: {value: 1 kg, sigma: 0 g}\n"}}),
       {"identify", "log.csv", "--model", "table1", "--priors", "p.yaml"},
       {"error: p.yaml: priors.m2.sigma: expected a standard deviation above 0"}},
      {"identify_priors_not_fitted", with({{"p.yaml", "priors:\n  m1: {value: 1 kg, sigma: 1 g}\n"}}),
       {"identify", "log.csv", "--model", "table1", "--priors", "p.yaml"}, {"error: p.yaml: priors.m1: is not fitted"}},
      {"identify_priors_fixed_unit", with({{"p.yaml", "fixed:\n  d1: 2 kg\n"}}),
       {"identify", "log.csv", "--model", "table1", "--priors", "p.yaml"}, {"error: p.yaml: fixed.d1: unit 'kg' is wrong"}},
  };
  for (const Case& c : cases) Check(c);
  // A log with motion but too short for one smoothing window holds no information: exit 1 with
  // the reason, and nothing written.
  const Case short_log = {"identify_no_information", {{"log.csv", Trajectory(30)}},
                          {"identify", "log.csv", "--model", "table1", "--smoothing", "0.05", "-o", "m.yaml"},
                          {"usable equations"}, 1};
  Check(short_log);
}

// --- units where people type them, and errors that help (did you mean) -------------------------

TEST_F(BadInput, UnitsOfTheWrongDimensionAndTyposAreNamed) {
  const std::map<std::string, std::string> with_u = {{"c.yaml", Config()}, {"u.yaml", Source("problems/uncertainty-paper.yaml")}};
  const std::vector<Case> cases = {
      {"spacing_wrong_dimension", {}, {"design", "ladder", "--spacing", "3s"}, {"--spacing", "unit 's' is wrong", "a length"}},
      {"spacing_grid_wrong_dimension", {}, {"design", "ladder", "--spacing", "0.5 m:0.7 s:3"}, {"--spacing", "unit 's'"}},
      {"tolerance_wrong_dimension", {}, {"simulate", "--voltage", "zero", "--tolerance", "2 kg"}, {"--tolerance", "unit 'kg'"}},
      {"duration_junk", {}, {"simulate", "--voltage", "zero", "--duration", "long"}, {"--duration", "'long' is not a quantity"}},
      {"omega_wrong_dimension", {}, {"simulate", "--controller", "ladder", "--omega", "3 Hz"}, {"--omega", "an angular speed"}},
      {"bar_wrong_dimension", {}, {"simulate", "--voltage", "zero", "--bar", "0.6,0 deg"}, {"--bar", "unit 'deg'"}},
      {"voltage_step_wrong_dimension", {}, {"simulate", "--voltage", "step:2 s"}, {"--voltage", "unit 's' is wrong", "a voltage"}},
      {"samples_junk", with_u, {"verify", "c.yaml", "--uncertainty", "u.yaml", "--samples", "ten"}, {"--samples", "an integer"}},
      {"model_unit_wrong_dimension", {{"m.yaml", Replace(Model(), "m1: 3.499 kg", "m1: 3.499 m")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "parameters.m1", "unit 'm' is wrong", "a mass"}},
      {"length_tiny", {{"m.yaml", Replace(Model(), "l1: 0.50 m", "l1: 1e-300 m")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "parameters.l1", "implausible", "at least"}},
      {"mass_tiny", {{"m.yaml", Replace(Model(), "m2: 1.232 kg", "m2: 1e-300 kg")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "parameters.m2", "implausible"}},
      {"inertia_tiny", {{"m.yaml", Replace(Model(), "I1: 0.090 kg*m^2", "I1: 1e-300 kg*m^2")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "parameters.I1", "implausible", "or 0"}},
      {"offset_tiny", {{"m.yaml", Replace(Model(), "lc2: 0.333 m", "lc2: 1e-300 m")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "parameters.lc2", "implausible"}},
      // The option first, before any value given to it.
      {"unknown_option_first", {}, {"simulate", "--bogus", "1"}, {"error: --bogus: unknown option (see --help)"}},
      {"option_did_you_mean", {}, {"design", "ladder", "--spacing", "0.6", "--tolerence", "0.02"},
       {"error: --tolerence: unknown option", "did you mean --tolerance?"}},
      {"option_did_you_mean_with_value", {}, {"simulate", "--duratoin=2"}, {"--duratoin", "did you mean --duration?"}},
      {"option_far_from_any", {}, {"simulate", "--zzzzzzzz"}, {"--zzzzzzzz: unknown option (see --help)"}},
      {"required_option_misspelt", {}, {"design", "ladder", "--spacng", "0.6"}, {"--spacng: unknown option", "did you mean --spacing?"}},
      {"command_did_you_mean", {}, {"simulat"}, {"simulat: unknown command", "did you mean simulate?"}},
      {"preset_did_you_mean", {}, {"design", "ladder", "--spacing", "0.6", "--model", "tabel1"},
       {"--model", "tabel1", "did you mean table1?"}},
      {"choice_did_you_mean", {}, {"design", "ladder", "--spacing", "0.6", "--condition", "symetric"},
       {"--condition", "did you mean symmetric?"}},
      {"file_key_did_you_mean", {{"m.yaml", Replace(Model(), "limits:", "limts:")}}, {"model", "show", "m.yaml"},
       {"m.yaml", "limts", "unknown key", "did you mean limits?"}},
      {"study_huge_map_names_its_fields",
       {{"s.yaml", Replace(Replace(Source("studies/swingup-capture-map.yaml"), "count: 60", "count: 10000"), "count: 41", "count: 10000")}},
       {"study", "s.yaml", "-o", "out"}, {"s.yaml", "parameters.ke.count * parameters.energy_ratio.count", "100000000 rollouts"}},
      {"emulator_config_missing", {}, {"--config"}, {"--config: its value is missing"}, 2, true},
      {"emulator_spin_wrong_dimension", {{"c.yaml", Config()}}, {"--config", "c.yaml", "--spin", "3 V"}, {"--spin", "unit 'V'"}, 2, true},
      {"file_choice_did_you_mean", {{"p.yaml", Replace(Problem(), "condition: symmetric", "condition: symetric")}},
       {"design", "p.yaml"}, {"p.yaml", "ladder.condition", "did you mean symmetric?"}},
  };
  for (const Case& c : cases) Check(c);
}

// --- bars as points: the ladder of a version 2 config ----------------------------------------------

// The version 2 fixture with its four bars listed at different heights, and one bar changed: each
// refused by `config check`, `run` and the emulator with the bar and its field named.
namespace {
constexpr const char* kListedBar2 = "    - {x: 1.2 m, y: 0.08 m}\n";
std::string ListedConfig() {
  return Replace(ReadText(Data("config_valid_v2.yaml")), "ladder:\n  spacing: 0.6 m\nrungs:\n  - omega: 3.36 rad/s\n",
                 std::string("ladder:\n  bars:\n    - {x: 0 m, y: 0 m}\n    - {x: 0.55 m, y: 0 m}\n") + kListedBar2 +
                     "    - {x: 1.75 m, y: -0.04 m}\nrungs:\n  - omega: 3.4 rad/s\n  - omega: 3.3 rad/s\n");
}
std::map<std::string, std::string> WithBar2(const std::string& bar) {
  return {{"c.yaml", Replace(ListedConfig(), kListedBar2, "    - " + bar + "\n")}};
}
}  // namespace

TEST_F(BadInput, BarsAsPointsAreCheckedNamingTheBarAndTheField) {
  const Args check = {"config", "check", "c.yaml"};
  const std::string v2 = ReadText(Data("config_valid_v2.yaml"));
  const std::vector<Case> cases = {
      {"bars_not_in_order", WithBar2("{x: 0.5 m, y: 0.08 m}"), check,
       {"error: c.yaml: ladder.bars[2].x: 0.5 m is not ahead of bar 1", "order of travel"}},
      {"bars_at_one_point", WithBar2("{x: 0.55 m, y: 0 m}"), check,
       {"error: c.yaml: ladder.bars[2]: at the same point as bar 1"}},
      {"bar_out_of_reach", WithBar2("{x: 1.55 m, y: 0 m}"), check,
       {"error: c.yaml: ladder.bars[2]: 1 m from bar 1: out of reach", "l1 + l2 = 1 m"}},
      {"bar_x_nan", WithBar2("{x: nan m, y: 0.08 m}"), check, {"error: c.yaml: ladder.bars[2].x: 'nan m' is not finite"}},
      {"bar_y_yaml_inf", WithBar2("{x: 1.2 m, y: .inf m}"), check, {"error: c.yaml: ladder.bars[2].y: '.inf m' is not finite"}},
      {"bar_x_wrong_unit", WithBar2("{x: 1.2 s, y: 0.08 m}"), check, {"error: c.yaml: ladder.bars[2].x: unit 's' is wrong"}},
      {"bar_unknown_key", WithBar2("{x: 1.2 m, y: 0.08 m, z: 0 m}"), check, {"error: c.yaml: ladder.bars[2].z: unknown key"}},
      {"bar_out_of_reach_run", WithBar2("{x: 1.55 m, y: 0 m}"), {"run", "c.yaml", "--robot", "sim"},
       {"error: c.yaml: ladder.bars[2]:", "out of reach"}},
      {"bar_not_in_order_emulator", WithBar2("{x: 0.5 m, y: 0.08 m}"), {"--config", "c.yaml", "--lockstep"},
       {"c.yaml: ladder.bars[2].x", "not ahead"}, 2, true},
      {"rungs_for_listed_bars", {{"c.yaml", Replace(ListedConfig(), "  - omega: 3.3 rad/s\n", "")}}, check,
       {"error: c.yaml: rungs: 1 rungs for 4 bars: expected one per ladder swing"}},
      {"two_rungs_no_arms", {{"c.yaml", Replace(v2, "  - omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n  - omega: 3.4 rad/s\n")}},
       check, {"error: c.yaml: rungs: 2 rungs on a regular ladder", "arm A and arm B"}},
      {"ladder_lines", {{"c.yaml", Replace(v2, "  spacing: 0.6 m\n", "  spacing: 0.6 m\n  lines: []\n")}}, check,
       {"error: c.yaml: ladder.lines:", "not read by this version"}},
      {"spacing_and_bars", {{"c.yaml", Replace(ListedConfig(), "ladder:\n", "ladder:\n  spacing: 0.6 m\n")}}, check,
       {"error: c.yaml: ladder.bars: give either spacing or bars, not both"}},
      {"ladder_in_version_1", {{"c.yaml", Replace(Config(), "rungs:\n", "ladder:\n  spacing: 0.6 m\nrungs:\n")}}, check,
       {"error: c.yaml: ladder: only in version 2 files (this file is schema_version 1)"}},
      {"version_1_spacing_out_of_reach", {{"c.yaml", Replace(Config(), "spacing: 0.6 m", "spacing: 1.2 m")}}, check,
       {"error: c.yaml: rungs[0].spacing: 1.2 m is out of reach"}},
      {"validation_outside_interval",
       {{"c.yaml", Replace(v2, "provenance:\n",
                           "validation:\n  success: 0.995\n  lower: 0.93\n  upper: 0.99\n  samples: 200\n  seed: 1\n"
                           "  mode: \"lock-step\"\n  uncertainty: \"u.yaml\"\n  uncertainty_sha256: \"00\"\nprovenance:\n")}},
       check, {"error: c.yaml: validation.success: 0.995 is outside its interval [0.93, 0.99]"}},
      {"capture_max_speed_out_of_range", {{"c.yaml", Replace(v2, "max_speed: 2 m/s", "max_speed: 25 m/s")}}, check,
       {"error: c.yaml: capture.max_speed:", "out of range"}},
      {"capture_max_speed_wrong_unit", {{"c.yaml", Replace(v2, "max_speed: 2 m/s", "max_speed: 2 m")}}, check,
       {"error: c.yaml: capture.max_speed: unit 'm' is wrong"}},
      {"schema_version_3", {{"c.yaml", Replace(v2, "schema_version: 2", "schema_version: 3")}}, check,
       {"error: c.yaml: schema_version: 3 is newer than this brachio reads (2); upgrade brachio"}},
  };
  for (const Case& c : cases) Check(c);
}

// --- the runtime on the config's bars: a task beyond a listed ladder, a plant that cannot reach
// or stand on the bars (run, verify and the emulator, before anything moves) --------------------

TEST_F(BadInput, TasksBeyondTheBarsAndPlantsThatCannotReachThemAreRefused) {
  const std::string irregular = Replace(Config(), "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n",
                                        "  - spacing: 0.55 m\n    omega: 3.33 rad/s\n  - spacing: 0.7 m\n"
                                        "    omega: 3.64 rad/s\n  - spacing: 0.6 m\n    omega: 3.30 rad/s\n");
  const std::map<std::string, std::string> wide = {{"c.yaml", Replace(Config(), "spacing: 0.6 m", "spacing: 0.72 m")}};
  const std::string uncertainty = std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml";
  const std::vector<std::string> out_of_reach = {"--model", "acromonk", "the bars 0.72 m apart are out of its reach",
                                                 "l1 + l2 = 0.629293 m"};
  const std::vector<Case> cases = {
      {"run_rungs_beyond_a_listed_ladder", {{"c.yaml", irregular}}, {"run", "c.yaml", "--rungs", "4", "--log", "x.csv"},
       {"--rungs", "5 bars", "3 ladder swings"}},
      {"verify_rungs_beyond_a_listed_ladder", {{"c.yaml", irregular}},
       {"verify", "c.yaml", "--uncertainty", uncertainty, "--rungs", "4"}, {"--rungs", "5 bars", "3 ladder swings"}},
      {"emulator_rungs_beyond_a_listed_ladder", {{"c.yaml", irregular}}, {"--config", "c.yaml", "--rungs", "4", "--lockstep"},
       {"--rungs", "5 bars", "3 ladder swings"}, 2, true},
      {"run_plant_out_of_reach", wide, {"run", "c.yaml", "--model", "acromonk", "--log", "x.csv"}, out_of_reach},
      {"verify_plant_out_of_reach", wide, {"verify", "c.yaml", "--uncertainty", uncertainty, "--model", "acromonk"},
       out_of_reach},
      {"emulator_plant_out_of_reach", wide, {"--config", "c.yaml", "--model", "acromonk", "--lockstep"}, out_of_reach, 2,
       true},
      // table1 on bars 0.6 m apart folds its elbow to |theta2| = 106.3 deg.
      {"run_plant_two_bar_pose_beyond_theta2",
       {{"c.yaml", Config()}, {"m.yaml", Replace(Model(), "theta2: 170 deg", "theta2: 100 deg")}},
       {"run", "c.yaml", "--model", "m.yaml", "--log", "x.csv"},
       {"--model", "on bars 0.6 m apart its two-bar pose has theta2 = -1.85459 rad", "limit of 1.74533 rad"}},
  };
  for (const Case& c : cases) Check(c);
}
