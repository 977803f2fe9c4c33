// `brachio run CONFIG --robot sim` end to end: the built binary (BRACHIO_CLI) in a fresh
// directory, its exit code, stdout (JSON summary), stderr, and the log and manifest it writes.
//
// Project standard (tests/cli_test.cc): bad input is exit 2 with exactly one stderr line
// `error: <file or flag>: ...` and no output file; a task that does not complete (missed bar,
// safe stop) is exit 1; a completed task is exit 0.
//
// The configs are written once per process by `brachio design ladder` / `design swingup`, the
// way a user gets them; the bad ones are fixtures in tests/data (run_*.yaml, config_schema_v3.yaml).
#include <gtest/gtest.h>

#include <cstdio>

#include "cli_harness.h"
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







// Configs designed by the CLI once per process (the ladder design takes ~0.1 s).
class RunCli : public brachio::testing::CliTest {
 protected:
  static void SetUpTestSuite() {
    shared_ = fs::temp_directory_path() / ("brachio_run_cli_shared_" + std::to_string(::getpid()));
    fs::remove_all(shared_);
    fs::create_directories(shared_ / "capture");
    const Result l = brachio::testing::RunBrachio(shared_, shared_ / "capture", {"design", "ladder", "--spacing", "0.6", "-o", "l.yaml"});
    ladder_ok_ = l.exit_code == 0 && fs::exists(shared_ / "l.yaml");
    if (!ladder_ok_) std::cerr << l << "\n";
  }
  // The swing-up search takes ~1 s: only the test that needs it runs it (ctest gives every test
  // a process of its own).
  static bool EnsureSwingUp() {
    if (!swingup_ok_ && !fs::exists(shared_ / "s.yaml")) {
      const Result s = brachio::testing::RunBrachio(shared_, shared_ / "capture",
                             {"design", "swingup", "--model", "swingup-tuned", "--search", "--kick-voltage", "3",
                              "--kick-duration", "0.1", "-o", "s.yaml"});
      swingup_ok_ = s.exit_code == 0 && fs::exists(shared_ / "s.yaml");
      if (!swingup_ok_) std::cerr << s << "\n";
    }
    return swingup_ok_;
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(shared_, ignored);
  }

  static std::string Ladder() { return (shared_ / "l.yaml").string(); }
  static std::string SwingUp() { return (shared_ / "s.yaml").string(); }


  static nlohmann::json ParseJson(const Result& r) {
    try {
      return nlohmann::json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << r;
      return {};
    }
  }

  // Bad input: exit 2, exactly one stderr line "error: ..." mentioning `mentions`, nothing on
  // stdout, and no file written in the work directory (the --log target included).
  void ExpectBadInput(const Args& args, const std::vector<std::string>& mentions) {
    const Result r = Run(args);
    brachio::testing::ExpectBadInputResult(r, mentions);
    EXPECT_TRUE(WorkFiles().empty()) << "a file was written on bad input\n" << r;
  }

  static inline fs::path shared_;
  static inline bool ladder_ok_ = false;
  static inline bool swingup_ok_ = false;
};

// Sec. 4.3: 3 rungs from the ceiling with the designed 0.6 m config: exit 0 and a JSON summary
// with every documented key; 3 rungs, completed, no lost or rejected packets in simulation,
// and a peak voltage within the model's 10 V limit.
TEST_F(RunCli, LadderFromTheCeilingJson) {
  ASSERT_TRUE(ladder_ok_);
  const Result r = Run({"run", Ladder(), "--robot", "sim", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(r.err.empty()) << r;
  const nlohmann::json j = ParseJson(r);
  for (const char* key : {"rungs_completed", "outcome", "reason", "ticks", "overruns", "jitter_p99_us", "packets_lost",
                          "packets_rejected", "peak_voltage"}) {
    EXPECT_TRUE(j.contains(key)) << key << "\n" << j.dump(2);
  }
  EXPECT_EQ(j.value("rungs_completed", -1), 3);
  EXPECT_EQ(j.value("outcome", ""), "completed");
  EXPECT_FALSE(j.value("reason", "").empty());
  // 3 swings of ~0.94 s plus calibration, leads, closing and settling: 3-6 s at 500 Hz.
  EXPECT_GT(j.value("ticks", 0L), 1500);
  EXPECT_LT(j.value("ticks", 0L), 3000);
  EXPECT_EQ(j.value("packets_lost", -1L), 0);      // the simulated link never drops
  EXPECT_EQ(j.value("packets_rejected", -1L), 0);
  EXPECT_EQ(j.value("overruns", -1L), 0);          // no real-time pacing: nothing to overrun
  const double peak = j.value("peak_voltage", -1.0);
  EXPECT_GT(peak, 1.0);  // the law did drive the elbow
  EXPECT_LE(peak, 10.0); // table1's voltage limit
  EXPECT_TRUE(WorkFiles().empty()) << "no --log: nothing written";
}

// --log run.csv: a CSV with a header naming t, phase, voltage (one row per tick, every voltage
// finite and within 10 V, times 2 ms apart) and a manifest run.csv.json that parses and records
// config_hash, the seed, the outcome and the task's bars, consistent with the JSON summary.
TEST_F(RunCli, LogAndManifest) {
  ASSERT_TRUE(ladder_ok_);
  const Result r = Run({"run", Ladder(), "--robot", "sim", "--json", "--log", "run.csv", "--seed", "17"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json j = ParseJson(r);
  ASSERT_TRUE(fs::exists(work_ / "run.csv"));
  ASSERT_TRUE(fs::exists(work_ / "run.csv.json"));
  EXPECT_EQ(WorkFiles(), (std::vector<std::string>{"run.csv", "run.csv.json"})) << "no temporaries left";

  // Every row as wide as the header (checked by the parser), text columns included.
  const brachio::testing::CsvText log = brachio::testing::ParseCsv(ReadText(work_ / "run.csv"), false);
  const int cp = log.Column("phase");
  ASSERT_GE(cp, 0);
  long rows = 0, bad_voltage = 0, bad_dt = 0;
  double last_t = -1.0;
  std::string last_phase;
  for (std::size_t i = 0; i < log.cells.size(); ++i) {
    const double t = log.Number(i, "t");
    const double v = log.Number(i, "voltage");
    if (!std::isfinite(v) || std::abs(v) > 10.0) ++bad_voltage;
    if (rows > 0 && std::abs(t - last_t - 0.002) > 1e-9) ++bad_dt;  // 500 Hz ticks
    last_t = t;
    last_phase = log.cells[i][static_cast<std::size_t>(cp)];
    ++rows;
  }
  EXPECT_EQ(rows, j.value("ticks", 0L));  // one row per tick
  EXPECT_EQ(bad_voltage, 0);
  EXPECT_EQ(bad_dt, 0);
  EXPECT_EQ(last_phase, "done");

  nlohmann::json m;
  try {
    m = nlohmann::json::parse(ReadText(work_ / "run.csv.json"));
  } catch (const std::exception& e) {
    FAIL() << "manifest does not parse: " << e.what();
  }
  ASSERT_TRUE(m.contains("config_hash")) << m.dump(2);
  ASSERT_TRUE(m.contains("seed")) << m.dump(2);
  ASSERT_TRUE(m.contains("outcome")) << m.dump(2);
  EXPECT_FALSE(m["config_hash"].get<std::string>().empty());
  // The hash is SHA-256 of the config file's bytes: anyone can recompute it with sha256sum.
  EXPECT_EQ(m.value("config_hash_algorithm", ""), "sha256");
  std::string sum(64, '\0');
  FILE* pipe = ::popen(("sha256sum " + brachio::testing::Quote(Ladder())).c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  sum.resize(std::fread(sum.data(), 1, sum.size(), pipe));
  EXPECT_EQ(::pclose(pipe), 0);
  EXPECT_EQ(m["config_hash"].get<std::string>(), sum);
  EXPECT_EQ(m["seed"].get<long>(), 17);
  EXPECT_EQ(m["outcome"].get<std::string>(), "completed");
  EXPECT_EQ(m.value("ticks", 0L), j.value("ticks", -1L));
  // The task's bars as points {x, y}: from the ceiling, 3 rungs (the default) on the 0.6 m
  // ladder touch bars 0 to 4, bar i at (0.6 i, 0).
  EXPECT_EQ(m.value("start", ""), "ceiling");
  EXPECT_EQ(m.value("rungs", 0), 3);
  ASSERT_TRUE(m.contains("bars") && m["bars"].is_array()) << m.dump(2);
  ASSERT_EQ(m["bars"].size(), 5u) << m["bars"].dump();
  for (std::size_t i = 0; i < 5; ++i) {
    ASSERT_EQ(m["bars"][i].size(), 2u) << m["bars"].dump();
    EXPECT_NEAR(m["bars"][i].value("x", -1.0), 0.6 * static_cast<double>(i), 1e-12) << "bar " << i;
    EXPECT_EQ(m["bars"][i].value("y", -1.0), 0.0) << "bar " << i;
  }

  // The same config hashes the same on another run; a different config differently.
  const Result again = Run({"run", Ladder(), "--log", "again.csv", "--seed", "18"});
  ASSERT_EQ(again.exit_code, 0) << again;
  const nlohmann::json m2 = nlohmann::json::parse(ReadText(work_ / "again.csv.json"));
  EXPECT_EQ(m2["config_hash"], m["config_hash"]);
  EXPECT_EQ(m2["seed"].get<long>(), 18);
  const Result other = Run({"run", Data("run_missed_bar_omega4.yaml"), "--log", "other.csv"});
  EXPECT_EQ(other.exit_code, 1) << other;
  const nlohmann::json m3 = nlohmann::json::parse(ReadText(work_ / "other.csv.json"));
  EXPECT_NE(m3["config_hash"], m["config_hash"]);
  EXPECT_EQ(m3["outcome"].get<std::string>(), "missed_bar");
}

// Swing-up from hanging with the searched swingup-tuned config, then 3 rungs: exit 0.
// The cable drag (sec. 4.3): a disturbance the controller does not model. A light drag is
// absorbed (the capture tolerance covers it); a heavy one keeps the gripper from the bar, which
// must end as a missed bar, not a crash or a flail.
TEST_F(RunCli, CableDragLightIsAbsorbedHeavyMissesTheBar) {
  ASSERT_TRUE(ladder_ok_);
  const Result light = Run({"run", Ladder(), "--robot", "sim", "--cable-drag", "0.1", "--json"});
  EXPECT_EQ(light.exit_code, 0) << light;
  EXPECT_EQ(nlohmann::json::parse(light.out).at("outcome").get<std::string>(), "completed") << light;
  const Result heavy = Run({"run", Ladder(), "--robot", "sim", "--cable-drag", "1.0", "--json"});
  EXPECT_EQ(heavy.exit_code, 1) << heavy;
  const nlohmann::json j = nlohmann::json::parse(heavy.out);
  EXPECT_EQ(j.at("outcome").get<std::string>(), "missed_bar") << heavy;
  EXPECT_EQ(j.at("rungs_completed").get<int>(), 0) << heavy;
  EXPECT_LE(j.at("peak_voltage").get<double>(), 10.0) << heavy;  // never over the limit
  const Result bad = Run({"run", Ladder(), "--robot", "sim", "--cable-drag", "-1"});
  EXPECT_EQ(bad.exit_code, 2) << bad;
  EXPECT_EQ(bad.err.rfind("error: --cable-drag: ", 0), 0u) << bad;
}

TEST_F(RunCli, SwingUpFromHanging) {
  ASSERT_TRUE(EnsureSwingUp());
  const Result r = Run({"run", SwingUp(), "--start", "hanging", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json j = ParseJson(r);
  EXPECT_EQ(j.value("outcome", ""), "completed");
  EXPECT_EQ(j.value("rungs_completed", -1), 3);
}

// A missed bar (ω = 4.0 rad/s for 0.6 m, designed 3.359) is a task failure, exit 1, with a summary that says so.
TEST_F(RunCli, MissedBarExitsOne) {
  const Result r = Run({"run", Data("run_missed_bar_omega4.yaml"), "--robot", "sim", "--json"});
  EXPECT_EQ(r.exit_code, 1) << r;
  const nlohmann::json j = ParseJson(r);
  EXPECT_EQ(j.value("outcome", ""), "missed_bar");
  EXPECT_EQ(j.value("rungs_completed", -1), 0);
  EXPECT_NE(j.value("reason", "").find("bar"), std::string::npos) << j.dump(2);
  EXPECT_LE(j.value("peak_voltage", 99.0), 10.0);
  EXPECT_EQ(j.value("fallen", true), false);  // the pivot hand still holds
}

// Bad configs: exit 2, one error line naming the problem, and no log file.
TEST_F(RunCli, NewerSchemaVersionIsBadInput) {
  ExpectBadInput({"run", Data("config_schema_v3.yaml"), "--robot", "sim", "--log", "run.csv"}, {"schema_version"});
}

TEST_F(RunCli, MissingFieldIsBadInput) {
  ExpectBadInput({"run", Data("run_missing_omega.yaml"), "--robot", "sim", "--log", "run.csv"}, {"omega"});
}

TEST_F(RunCli, LimitOutOfRangeIsBadInput) {
  ExpectBadInput({"run", Data("run_theta2_limit_out_of_range.yaml"), "--robot", "sim", "--log", "run.csv"},
                 {"theta2"});
}

TEST_F(RunCli, MissingConfigFileIsBadInput) {
  ExpectBadInput({"run", "no-such-config.yaml", "--log", "run.csv"}, {"no-such-config.yaml"});
}

// A ladder config cannot start from hanging (it has no swing-up law): bad input, nothing written.
TEST_F(RunCli, HangingWithALadderConfigIsBadInput) {
  ASSERT_TRUE(ladder_ok_);
  ExpectBadInput({"run", Ladder(), "--start", "hanging", "--log", "run.csv"}, {"--start"});
}

TEST_F(RunCli, UnknownStartAndRobotAreBadInput) {
  ASSERT_TRUE(ladder_ok_);
  ExpectBadInput({"run", Ladder(), "--start", "sideways"}, {"--start"});
  ExpectBadInput({"run", Ladder(), "--robot", "teleport"}, {"--robot"});
}

// `--robot udp://127.0.0.1:1` (nothing listens there; the UDP link is being written now): the
// process must not crash or hang, and must end with exit 1 or 2 and a single error line.
TEST_F(RunCli, UdpRobotWithNoPeerStopsSafelyOnTheWatchdog) {
  ASSERT_TRUE(ladder_ok_);
  // Nothing listens on port 1: every tick times out, so the supervisor's 0.05 s watchdog (25
  // ticks at 500 Hz) must stop the task safely; a safe stop is a run result (exit 1), not bad input.
  const Result r = Run({"run", Ladder(), "--robot", "udp://127.0.0.1:1", "--max-time", "2", "--link-timeout", "0.002", "--json"});
  EXPECT_FALSE(r.signaled) << r;
  EXPECT_EQ(r.exit_code, 1) << r;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("outcome").get<std::string>(), "safe_stop") << r;
  EXPECT_NE(j.at("reason").get<std::string>().find("watchdog"), std::string::npos) << r;
  EXPECT_GE(j.at("ticks_without_reading").get<long>(), 25) << r;  // at least the watchdog's 25 ticks went unanswered
  EXPECT_EQ(j.at("rungs_completed").get<int>(), 0) << r;
}

TEST_F(RunCli, MalformedUdpAddressIsBadInput) {
  ASSERT_TRUE(ladder_ok_);
  const Result r = Run({"run", Ladder(), "--robot", "udp://nohost"});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_EQ(r.err.rfind("error: --robot: ", 0), 0u) << r;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "stderr is not exactly one line\n" << r;
}

}  // namespace

namespace {

// A run killed with SIGKILL mid-task leaves a log that ends on a complete row and a manifest
// that describes that run (marked incomplete), not the finished run that wrote the same name
// before it.
TEST_F(RunCli, KilledRunLeavesCompleteRowsAndItsOwnIncompleteManifest) {
  ASSERT_TRUE(ladder_ok_);
  const Result earlier = Run({"run", Ladder(), "--robot", "sim", "--log", "run.csv", "--seed", "5"});
  ASSERT_EQ(earlier.exit_code, 0) << earlier;
  const nlohmann::json before = nlohmann::json::parse(ReadText(work_ / "run.csv.json"));
  ASSERT_EQ(before.value("complete", false), true);

  // The same log name, a long real-time task, killed after a second.
  const std::string command = "cd " + brachio::testing::Quote(work_.string()) + " && timeout -s KILL 1 " +
                              brachio::testing::Quote(BRACHIO_CLI) + " run " + brachio::testing::Quote(Ladder()) +
                              " --robot sim --realtime --rungs 50 --seed 6 --log run.csv >/dev/null 2>&1";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGKILL) << "the run was not killed (it should still have been running)";

  const std::string text = ReadText(work_ / "run.csv");
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "the log does not end on a complete row";
  const brachio::testing::CsvText log = brachio::testing::ParseCsv(text, false);  // every row as wide as the header
  EXPECT_GT(log.cells.size(), 100u) << "the run logged almost nothing before the kill";
  const nlohmann::json manifest = nlohmann::json::parse(ReadText(work_ / "run.csv.json"));
  EXPECT_EQ(manifest.value("complete", true), false) << manifest.dump(2);
  EXPECT_EQ(manifest.value("outcome", ""), "running") << manifest.dump(2);
  EXPECT_EQ(manifest.value("seed", 0), 6) << "the manifest describes another run: " << manifest.dump(2);
  EXPECT_NE(manifest.value("command", "").find("--realtime"), std::string::npos) << manifest.dump(2);
  EXPECT_EQ(WorkFiles(), (std::vector<std::string>{"run.csv", "run.csv.json"})) << "no temporaries left";
}

}  // namespace
