// The new commands end to end: `brachio design ladder`, `brachio config check`,
// `brachio simulate --config` and `brachio study`. Each test runs the built binary (BRACHIO_CLI)
// in a fresh directory and looks at its exit code, stdout, stderr and the files it leaves.
//
// Project standard (tests/cli_test.cc): bad input is exit 2 with exactly one stderr line
// `error: <file or flag>: ...` and no output file (not even a temporary); numerical failure,
// including "no physical solution", is exit 1.
#include <gtest/gtest.h>

#include "cli_harness.h"
#include "brachio/config/controller_config.h"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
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



std::string StudyFile() { return std::string(BRACHIO_SOURCE_DIR) + "/studies/omega-vs-spacing.yaml"; }

// Shortest round-trip text of a double, as the tool prints numbers with "{}".
std::string Shortest(double v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}



// A CSV file as text cells: header and rows.
using Csv = brachio::testing::CsvText;
using brachio::testing::ParseCsv;

class DesignCli : public brachio::testing::CliTest {
 protected:



  // A run that must succeed with nothing on stderr; parses stdout as JSON when --json is given.
  nlohmann::json ExpectSuccess(const Args& args, RunResult* result = nullptr) {
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 0) << r;
    EXPECT_TRUE(r.err.empty()) << r;
    for (const auto& name : WorkFiles()) {
      EXPECT_EQ(name.find(".tmp"), std::string::npos) << "temporary file left behind: " << name << "\n" << r;
    }
    nlohmann::json j;
    if (std::find(args.begin(), args.end(), "--json") != args.end()) {
      try {
        j = nlohmann::json::parse(r.out);
      } catch (const std::exception& e) {
        ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << r;
      }
    }
    if (result) *result = r;
    return j;
  }

  // Bad input: exit 2, exactly one stderr line starting "error: " and containing `mentions`,
  // nothing on stdout, and the work directory exactly as before (no output, no temporary).
  void ExpectBadInput(const Args& args, const std::vector<std::string>& mentions) {
    const std::vector<std::string> before = WorkFiles();
    const RunResult r = Run(args);
    brachio::testing::ExpectBadInputResult(r, mentions);
    EXPECT_EQ(WorkFiles(), before) << "files changed\n" << r;
  }

};

// --- design ladder: one spacing ---------------------------------------------------------------

// Paper, sec. 4.1.1: ω = 3.36 rad/s for 0.6 m (3 significant figures, so |ω − 3.36| < 0.005).
TEST_F(DesignCli, SingleSpacingJson) {
  const nlohmann::json j = ExpectSuccess({"design", "ladder", "--spacing", "0.6", "--json"});
  ASSERT_TRUE(j.is_object());
  for (const char* key : {"omega", "locomotion_time", "spacing", "model", "condition", "converged", "residual",
                          "capture_error", "arrival_speed", "peak_voltage", "peak_elbow_speed", "solve_seconds"}) {
    EXPECT_TRUE(j.contains(key)) << key << "\n" << j.dump(2);
  }
  const double omega = j.value("omega", 0.0);
  EXPECT_LT(std::abs(omega - 3.36), 0.005) << omega;
  // π/ω = 0.935 s (paper, 3 significant figures) and the identity T = π/ω to rounding.
  EXPECT_LT(std::abs(j.value("locomotion_time", 0.0) - 0.935), 0.0005);
  EXPECT_NEAR(j.value("locomotion_time", 0.0), M_PI / omega, 1e-12);
  EXPECT_EQ(j.value("spacing", 0.0), 0.6);
  EXPECT_EQ(j.value("model", ""), "table1");
  EXPECT_EQ(j.value("condition", ""), "symmetric");
  EXPECT_EQ(j.value("converged", false), true);
  // The symmetric residual θ2(π/(2ω)) is solved to 1e-9 rad (the default tolerance; 1e-8 margin).
  EXPECT_LT(std::abs(j.value("residual", 1.0)), 1e-8);
  // Physical arrival: within the default 0.02 m capture tolerance of the bar, arriving slowly
  // (below 0.1·ω·d ≈ 0.2 m/s), with the peaks inside Table 1's drive (10 V, 720 deg/s).
  EXPECT_LT(j.value("capture_error", 1.0), 0.02);
  EXPECT_LT(j.value("arrival_speed", 1.0), 0.1 * omega * 0.6);
  EXPECT_GT(j.value("peak_voltage", 0.0), 0.0);
  EXPECT_LE(j.value("peak_voltage", 1e9), 10.0);
  EXPECT_GT(j.value("peak_elbow_speed", 0.0), 0.0);
  EXPECT_LE(j.value("peak_elbow_speed", 1e9), 4.0 * M_PI);
  EXPECT_GE(j.value("solve_seconds", -1.0), 0.0);
  EXPECT_TRUE(WorkFiles().empty());
}

// A spacing with its unit designs exactly what the bare number in m does (the prefix is applied
// to the decimal text, so 60 cm is the double 0.6); a unit of another dimension is refused.
TEST_F(DesignCli, SpacingTakesUnits) {
  const nlohmann::json bare = ExpectSuccess({"design", "ladder", "--spacing", "0.6", "--json"});
  for (const char* spacing : {"60cm", "60 cm", "0.6m", "0.6 m", "600 mm"}) {
    SCOPED_TRACE(spacing);
    const nlohmann::json j = ExpectSuccess({"design", "ladder", "--spacing", spacing, "--json"});
    EXPECT_EQ(j.value("spacing", 0.0), 0.6);
    EXPECT_EQ(j.value("omega", 0.0), bare.value("omega", 1.0));
  }
  ExpectBadInput({"design", "ladder", "--spacing", "3s"}, {"--spacing", "unit 's' is wrong", "a length"});
  ExpectBadInput({"design", "ladder", "--spacing", "0.6,3 s"}, {"--spacing", "unit 's' is wrong"});
  ExpectBadInput({"design", "ladder", "--spacing", "50 cm:70 kg:3"}, {"--spacing", "unit 'kg' is wrong"});
}

// Design → config → check → simulate: the artefact drives a run that captures the next bar.
TEST_F(DesignCli, ConfigCheckAndSimulate) {
  const nlohmann::json design = ExpectSuccess({"design", "ladder", "--spacing", "0.6", "-o", "c.yaml", "--json"});
  ASSERT_TRUE(fs::exists(work_ / "c.yaml"));
  EXPECT_EQ(design.value("config", ""), "c.yaml");
  const double omega = design.value("omega", 0.0);

  RunResult check;
  ExpectSuccess({"config", "check", "c.yaml"}, &check);
  EXPECT_NE(check.out.find(Shortest(omega)), std::string::npos) << "omega " << Shortest(omega) << " not in\n" << check;
  EXPECT_NE(check.out.find("rad/s"), std::string::npos) << check;

  const nlohmann::json cj = ExpectSuccess({"config", "check", "c.yaml", "--json"});
  ASSERT_EQ(cj["rungs"].size(), 1u);
  EXPECT_EQ(cj["rungs"][0]["omega"].get<double>(), omega);  // written with round-trip precision
  EXPECT_EQ(cj["config"]["ladder"]["spacing"].get<double>(), 0.6);
  EXPECT_EQ(cj.value("schema_version", 0), 2);
  EXPECT_EQ(cj.value("ladder", ""), "regular, bars 0.6 m apart at one height");
  EXPECT_EQ(cj.value("law", ""), "ladder");
  EXPECT_EQ(cj.value("valid", false), true);

  const nlohmann::json sim = ExpectSuccess({"simulate", "--config", "c.yaml", "--json"});
  EXPECT_EQ(sim.value("status", ""), "captured") << sim.dump(2);
  bool captured = false;
  for (const auto& e : sim["events"]) {
    if (e["kind"] == "capture") {
      captured = true;
      EXPECT_EQ(e["bar"], 0);
      EXPECT_LE(e["distance"].get<double>(), 0.02 + 1e-12);  // the config's capture tolerance
    }
  }
  EXPECT_TRUE(captured) << sim.dump(2);
  // The capture happens near the end of the swing: between 0.8 and 1.0 of π/ω (the gripper
  // enters the 0.02 m circle shortly before arriving; measured ~0.935 × π/ω).
  const double t = sim.value("capture_time", 0.0);
  EXPECT_GT(t, 0.8 * M_PI / omega);
  EXPECT_LT(t, 1.0 * M_PI / omega + 1e-9);
}

// --- design ladder: a family and an irregular ladder ------------------------------------------

TEST_F(DesignCli, FamilyWritesTableAndPlot) {
  ExpectSuccess({"design", "ladder", "--spacing", "0.3:0.95:14", "--table", "t.csv", "--plot", "t.svg"});
  ASSERT_TRUE(fs::exists(work_ / "t.csv"));
  ASSERT_TRUE(fs::exists(work_ / "t.svg"));
  const Csv csv = ParseCsv(ReadText(work_ / "t.csv"), false);
  ASSERT_GE(csv.header.size(), 2u);
  EXPECT_EQ(csv.header[0], "spacing");
  EXPECT_EQ(csv.header[1], "omega");
  ASSERT_EQ(csv.rows.size(), 14u);
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    // 14 evenly spaced values from 0.3 to 0.95: step 0.05 (1e-12: decimal rounding of the grid).
    EXPECT_NEAR(csv.Number(i, "spacing"), 0.3 + 0.05 * static_cast<double>(i), 1e-12);
    const double w = csv.Number(i, "omega");
    EXPECT_TRUE(std::isfinite(w)) << i;
    // The physical ω stays between 2.5 and 4 rad/s on this range (the pendulum frequency of the
    // hanging robot is ~3.9 rad/s; ω(0.6) = 3.36): a sanity bound, not a pinned value.
    EXPECT_GT(w, 2.5) << i;
    EXPECT_LT(w, 4.0) << i;
    EXPECT_EQ(csv.Number(i, "converged"), 1.0) << i;
  }
  // d = 0.6 is row 6 of the grid: ω rounds to the paper's 3.36.
  EXPECT_LT(std::abs(csv.Number(6, "omega") - 3.36), 0.005);
  const std::string svg = ReadText(work_ / "t.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos) << svg.substr(0, 200);
}

TEST_F(DesignCli, IrregularLadderConfigHasThreeRungs) {
  ExpectSuccess({"design", "ladder", "--spacing", "0.5,0.6,0.55", "-o", "c.yaml"});
  const nlohmann::json j = ExpectSuccess({"config", "check", "c.yaml", "--json"});
  ASSERT_TRUE(j["rungs"].is_array());
  ASSERT_EQ(j["rungs"].size(), 3u);
  // The rungs in the order given: rung k takes bar k + 2, d_k ahead of its pivot (bar k + 1); the
  // start bars are d_0 apart, all at one height (1e-12: the bars are sums of the spacings).
  const nlohmann::json& bars = j["config"]["ladder"]["bars"];
  ASSERT_EQ(bars.size(), 5u) << j.dump(2);
  const double spacings[] = {0.5, 0.6, 0.55};
  EXPECT_NEAR(bars[1]["x"].get<double>() - bars[0]["x"].get<double>(), 0.5, 1e-12);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(j["rungs"][k]["target"]["x"].get<double>() - bars[k + 1]["x"].get<double>(), spacings[k], 1e-12) << k;
    EXPECT_EQ(j["rungs"][k]["target"]["y"].get<double>(), 0.0) << k;
    EXPECT_EQ(j["rungs"][k]["center"].get<double>(), 0.0) << k;  // bars at one height: the symmetric swing
  }
  EXPECT_EQ(j.value("ladder", ""), "5 bars, 0.5, 0.5, 0.6, 0.55 m apart");
  // Rung 1 starts on a regular span (0.5 m behind, 0.5 m ahead): the symmetric design for 0.5 m.
  const nlohmann::json regular = ExpectSuccess({"design", "ladder", "--spacing", "0.5", "--json"});
  EXPECT_NEAR(j["rungs"][0]["omega"].get<double>(), regular["omega"].get<double>(), 1e-9);  // same solve, same tolerances
  // Rungs 2 and 3 start from the bar they came from (0.5 m, then 0.6 m behind): each swing,
  // simulated from that start, must catch the bar ahead.
  const nlohmann::json second =
      ExpectSuccess({"simulate", "--config", "c.yaml", "--rung", "2", "--start", "ladder:0.5", "--bar", "0.6,0", "--json"});
  EXPECT_EQ(second.value("status", ""), "captured") << second.dump(2);
  const nlohmann::json third =
      ExpectSuccess({"simulate", "--config", "c.yaml", "--rung", "3", "--start", "ladder:0.6", "--bar", "0.55,0", "--json"});
  EXPECT_EQ(third.value("status", ""), "captured") << third.dump(2);
  // And the runtime walks the whole irregular ladder.
  const nlohmann::json run = ExpectSuccess({"run", "c.yaml", "--robot", "sim", "--json"});
  EXPECT_EQ(run.value("outcome", ""), "completed") << run.dump(2);
  EXPECT_EQ(run.value("rungs_completed", 0), 3);
}

// --- bad input ---------------------------------------------------------------------------------

TEST_F(DesignCli, DesignBadInput) {
  const Args base = {"design", "ladder"};
  auto with = [&](Args more) {
    Args a = base;
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  ExpectBadInput(with({"--spacing", "0", "-o", "c.yaml"}), {"--spacing"});
  ExpectBadInput(with({"--spacing", "1.2", "-o", "c.yaml"}), {"--spacing", "1.2"});
  ExpectBadInput(with({"--spacing", "1", "-o", "c.yaml"}), {"--spacing"});  // d = l1 + l2
  ExpectBadInput(with({"--spacing", "abc", "-o", "c.yaml"}), {"--spacing", "abc"});
  ExpectBadInput(with({"--spacing", "0.5,,0.6", "-o", "c.yaml"}), {"--spacing"});
  ExpectBadInput(with({"--spacing", "0.3:0.2:5", "--table", "t.csv"}), {"--spacing"});
  ExpectBadInput(with({"--spacing", "0.3:0.95:1.5", "--table", "t.csv"}), {"--spacing"});
  ExpectBadInput(with({"--spacing", "0.6", "--condition", "foo", "-o", "c.yaml"}), {"--condition", "foo"});
  ExpectBadInput(with({"--spacing", "0.6", "--model", "nosuch", "-o", "c.yaml"}), {"--model", "nosuch"});
  ExpectBadInput(with({"--spacing", "0.3:0.95:14", "-o", "c.yaml"}), {"--output"});
  ExpectBadInput(with({"--spacing", "0.6", "--table", "t.csv"}), {"--table"});
  ExpectBadInput(with({"--spacing", "0.6", "--tolerance", "0", "-o", "c.yaml"}), {"--tolerance"});
  ExpectBadInput(with({"--spacing", "0.6", "-o", "no/such/dir/c.yaml"}), {"--output"});
  ExpectBadInput(with({"-o", "c.yaml"}), {"--spacing"});  // required
}

TEST_F(DesignCli, ConfigCheckBadInput) {
  ExpectBadInput({"config", "check", "missing.yaml"}, {"missing.yaml"});
  ExpectBadInput({"config", "check", Data("config_schema_v3.yaml")}, {"config_schema_v3.yaml", "schema_version", "upgrade"});
  ExpectBadInput({"config", "check", Data("config_unknown_key.yaml"), "--json"},
                 {"config_unknown_key.yaml", "capture.radius", "unknown key"});
  // A model file is not a controller config.
  ExpectBadInput({"config", "check", Data("model_valid.yaml")}, {"model_valid.yaml", "schema"});
  // The hand-written valid fixture passes.
  RunResult r;
  ExpectSuccess({"config", "check", Data("config_valid.yaml")}, &r);
  EXPECT_NE(r.out.find("3.36"), std::string::npos) << r;
}

TEST_F(DesignCli, SimulateConfigBadInput) {
  ExpectBadInput({"simulate", "--config", Data("config_valid.yaml"), "--rung", "5", "-o", "run.csv"}, {"--rung", "5"});
  ExpectBadInput({"simulate", "--config", Data("config_valid.yaml"), "--rung", "0", "-o", "run.csv"}, {"--rung"});
  ExpectBadInput({"simulate", "--config", Data("config_schema_v3.yaml"), "-o", "run.csv"}, {"schema_version"});
  ExpectBadInput({"simulate", "--config", Data("config_valid.yaml"), "--omega", "3", "-o", "run.csv"}, {"--config"});
  // The valid fixture (ω = 3.36 rad/s, the paper's rounded value) drives a capturing run.
  const nlohmann::json sim = ExpectSuccess({"simulate", "--config", Data("config_valid.yaml"), "--json"});
  EXPECT_EQ(sim.value("status", ""), "captured") << sim.dump(2);
}

// --- no physical solution: exit 1 ----------------------------------------------------------------

// Plant ladder-tuned (c2 = 0.73 N·m, d2 = 0.33 N·m·s) under a law cancelling Table 1's elbow
// friction (0.45, 0.14): the swing falls > 0.3 m short of the bar for every ω near 3.36 rad/s
// (tests/ladder_design_test.cc, CaptureWithLargeFrictionMismatchIsNoSolution), so the capture
// condition has no physical solution. That is a numerical result, exit 1, and no config.
TEST_F(DesignCli, NoPhysicalSolutionExitsOne) {
  const Args args = {"design", "ladder", "--spacing", "0.6", "--model", "ladder-tuned", "--controller-model", "table1",
                     "--condition", "capture"};
  Args text = args;
  text.insert(text.end(), {"-o", "c.yaml"});
  const RunResult r = Run(text);
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_NE(r.out.find("no physical solution"), std::string::npos) << r;
  EXPECT_FALSE(fs::exists(work_ / "c.yaml")) << r;
  EXPECT_TRUE(WorkFiles().empty()) << r;

  Args json = args;
  json.push_back("--json");
  const RunResult rj = Run(json);
  EXPECT_EQ(rj.exit_code, 1) << rj;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(rj.out)) << rj;
  EXPECT_EQ(j.value("converged", true), false);
  EXPECT_EQ(j.value("status", ""), "no_solution") << j.dump(2);
}

// --- study ---------------------------------------------------------------------------------------

TEST_F(DesignCli, StudyWritesTablePlotAndManifest) {
  RunResult r;
  ExpectSuccess({"study", StudyFile(), "-o", "out"}, &r);
  // stderr is a file here, not a terminal: no progress bar, nothing at all (checked by
  // ExpectSuccess: stderr empty).
  EXPECT_TRUE(r.err.empty()) << r;
  const fs::path dir = work_ / "out";
  ASSERT_TRUE(fs::exists(dir / "omega-vs-spacing.csv")) << r;
  ASSERT_TRUE(fs::exists(dir / "omega-vs-spacing.svg")) << r;
  ASSERT_TRUE(fs::exists(dir / "manifest.json")) << r;

  const Csv csv = ParseCsv(ReadText(dir / "omega-vs-spacing.csv"), false);
  ASSERT_GE(csv.header.size(), 3u);
  EXPECT_EQ(csv.header[0], "model");
  EXPECT_EQ(csv.header[1], "spacing");
  EXPECT_EQ(csv.header[2], "omega");
  ASSERT_EQ(csv.rows.size(), 3u * 66u);
  std::map<std::string, int> per_model;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    ++per_model[csv.cells[i][0]];
    EXPECT_TRUE(std::isfinite(csv.Number(i, "omega"))) << i;
  }
  EXPECT_EQ(per_model, (std::map<std::string, int>{{"table1", 66}, {"ladder-tuned", 66}, {"point-mass", 66}}));
  // The table1 row at d = 0.6 m (row 30 of 0.3 + 0.01 i) rounds to the paper's 3.36 rad/s.
  bool found = false;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    if (csv.cells[i][0] == "table1" && std::abs(csv.Number(i, "spacing") - 0.6) < 1e-9) {
      found = true;
      EXPECT_LT(std::abs(csv.Number(i, "omega") - 3.36), 0.005);
    }
  }
  EXPECT_TRUE(found);
  EXPECT_NE(ReadText(dir / "omega-vs-spacing.svg").find("<svg"), std::string::npos);

  nlohmann::json m;
  ASSERT_NO_THROW(m = nlohmann::json::parse(ReadText(dir / "manifest.json")));
  for (const char* key : {"tool", "git_revision", "created", "command", "study_text"}) {
    EXPECT_TRUE(m.contains(key)) << key << "\n" << m.dump(2);
  }
  EXPECT_EQ(m.value("study_text", ""), ReadText(StudyFile()));
  EXPECT_EQ(m.value("tool", "").rfind("brachio ", 0), 0u) << m.dump(2);
  EXPECT_NE(m.value("command", "").find("study"), std::string::npos) << m.dump(2);
  EXPECT_FALSE(m.value("git_revision", "").empty());
  EXPECT_FALSE(m.value("created", "").empty());
}

TEST_F(DesignCli, StudyBadUnitIsBadInput) {
  ExpectBadInput({"study", Data("study_bad_unit.yaml"), "-o", "out"},
                 {"study_bad_unit.yaml", "parameters.spacing.from", "rad"});
  EXPECT_FALSE(fs::exists(work_ / "out"));
  ExpectBadInput({"study", Data("no_such_study.yaml"), "-o", "out"}, {"no_such_study.yaml"});
}

// The study's text goes into its manifest (JSON, UTF-8 text only): a file that is not UTF-8 is
// refused before anything runs. fuzz_study found one (a byte 0xB7) that ran and then failed
// writing the manifest with a JSON type error; fuzz/corpus/study/regress-*.
TEST_F(DesignCli, StudyFileThatIsNotUtf8IsBadInput) {
  WriteText(work_ / "latin1.yaml",
            "# spacing sweep \xb7 table1\nstudy: s\ncommand: design-ladder\nparameters:\n"
            "  spacing: {from: 0.5 m, to: 0.6 m, count: 2}\n  models: [table1]\noutputs: {table: s.csv}\n");
  ExpectBadInput({"study", (work_ / "latin1.yaml").string(), "-o", "out"}, {"latin1.yaml", "line 1", "not UTF-8"});
  EXPECT_FALSE(fs::exists(work_ / "out"));
}

}  // namespace

namespace {

// --- brachio design FILE --------------------------------------------------------------------------

std::string Problem(const std::string& name) { return std::string(BRACHIO_SOURCE_DIR) + "/problems/" + name; }

// A config with what names its run (the time and the command line) blanked, and the problem
// file's record, for comparing the configs two commands write.
brachio::config::ControllerConfig Comparable(brachio::config::ControllerConfig c) {
  c.provenance.created.clear();
  c.provenance.command.clear();
  c.provenance.problem.clear();
  c.provenance.problem_sha256.clear();
  return c;
}

std::string Sha256Sum(const std::string& path) {
  std::string sum(64, '\0');
  FILE* pipe = ::popen(("sha256sum " + Quote(path)).c_str(), "r");
  if (!pipe) return "";
  sum.resize(std::fread(sum.data(), 1, sum.size(), pipe));
  ::pclose(pipe);
  return sum;
}

// The shipped ladder problem gives the config the flags give; its provenance names the file and
// its SHA-256 (as sha256sum computes it).
TEST_F(DesignCli, ProblemFileGivesTheConfigOfTheFlags) {
  ExpectSuccess({"design", Problem("paper-ladder-0.6.yaml"), "-o", "file.yaml"});
  ExpectSuccess({"design", "ladder", "--spacing", "0.6", "-o", "flags.yaml"});
  const auto file = brachio::config::LoadConfig((work_ / "file.yaml").string());
  const auto flags = brachio::config::LoadConfig((work_ / "flags.yaml").string());
  EXPECT_TRUE(Comparable(file) == Comparable(flags)) << ReadText(work_ / "file.yaml") << ReadText(work_ / "flags.yaml");
  EXPECT_EQ(file.provenance.problem, Problem("paper-ladder-0.6.yaml"));
  EXPECT_EQ(file.provenance.problem_sha256, Sha256Sum(Problem("paper-ladder-0.6.yaml")));
  EXPECT_TRUE(flags.provenance.problem.empty());
  const RunResult check = Run({"config", "check", "file.yaml"});
  EXPECT_EQ(check.exit_code, 0) << check;
  EXPECT_NE(check.out.find("paper-ladder-0.6.yaml"), std::string::npos) << check;
}

// The swing-up problem (its search takes about a second) against its flags.
TEST_F(DesignCli, SwingUpProblemFileGivesTheConfigOfTheFlags) {
  ExpectSuccess({"design", Problem("paper-swingup-0.6.yaml"), "-o", "file.yaml"});
  ExpectSuccess({"design", "swingup", "--search", "--model", "swingup-tuned", "--kick-voltage", "3", "--kick-duration",
                 "0.1", "-o", "flags.yaml"});
  const auto file = brachio::config::LoadConfig((work_ / "file.yaml").string());
  const auto flags = brachio::config::LoadConfig((work_ / "flags.yaml").string());
  EXPECT_TRUE(Comparable(file) == Comparable(flags)) << ReadText(work_ / "file.yaml") << ReadText(work_ / "flags.yaml");
  EXPECT_STREQ(file.LawKind(), "swingup");
}

// Every flag overrides the file's field of the same meaning: --spacing, --condition, --model.
TEST_F(DesignCli, FlagsOverrideTheProblemFile) {
  const nlohmann::json j = ExpectSuccess({"design", Problem("paper-ladder-0.6.yaml"), "--spacing", "0.5", "--condition",
                                          "reach", "--model", "point-mass", "--json"});
  EXPECT_EQ(j.value("spacing", 0.0), 0.5);
  EXPECT_EQ(j.value("condition", ""), "reach");
  EXPECT_EQ(j.value("model", ""), "point-mass");
  const nlohmann::json alone = ExpectSuccess({"design", "ladder", "--spacing", "0.5", "--condition", "reach", "--model",
                                              "point-mass", "--json"});
  EXPECT_EQ(j.value("omega", 0.0), alone.value("omega", 1.0));
}

// Bad input: a value the user gave by flag is named by the flag, one from the file by file and
// field; flags of the other kind of problem are refused; nothing is written.
TEST_F(DesignCli, ProblemFileBadInput) {
  ExpectBadInput({"design", Problem("paper-ladder-0.6.yaml"), "--spacing", "1.3", "-o", "c.yaml"}, {"--spacing", "1.3"});
  ExpectBadInput({"design", Problem("paper-ladder-0.6.yaml"), "--tolerance", "0.5", "-o", "c.yaml"}, {"--tolerance"});
  ExpectBadInput({"design", Problem("paper-ladder-0.6.yaml"), "--ke", "0.3", "-o", "c.yaml"}, {"--ke", "ladder"});
  ExpectBadInput({"design", Problem("paper-swingup-0.6.yaml"), "--condition", "reach"}, {"--condition", "swingup"});
  ExpectBadInput({"design", Problem("paper-swingup-0.6.yaml"), "--kick-speed", "1", "-o", "c.yaml"}, {"--output", "pulse"});
  std::string text = ReadText(Problem("paper-ladder-0.6.yaml"));
  text.replace(text.find("condition: symmetric"), 20, "condition: sideways");
  WriteText(work_ / "bad.yaml", text);
  ExpectBadInput({"design", "bad.yaml", "-o", "c.yaml"}, {"bad.yaml", "ladder.condition", "sideways"});
  ExpectBadInput({"design", "no_such_problem.yaml"}, {"no_such_problem.yaml"});
  ExpectBadInput({"design", Problem("")}, {"directory"});
  ExpectBadInput({"design"}, {"design", "problem file"});
}

}  // namespace
