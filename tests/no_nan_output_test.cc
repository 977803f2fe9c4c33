// No `nan` (or `inf`) in any output: the commands a user runs, on their ordinary and their
// failing paths (a missed bar, a numerical failure, no design, a safe stop on a dead link, a
// one-sample verification, an identification with undetermined parameters), each with the exit
// status of its outcome; their stdout, stderr and every file they write are searched for a
// non-finite number as the C and fmt libraries print one ("nan", "-nan", "inf", "-inf").
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "cli_harness.h"

namespace {

namespace fs = std::filesystem;
using brachio::testing::Args;
using brachio::testing::CliResult;
using brachio::testing::ReadText;

// The first non-finite number in `text`, or "" (a word such as "provenance" is no match).
std::string FirstNonFinite(const std::string& text) {
  static const std::regex pattern("(^|[^A-Za-z0-9_])(-?(nan|inf|infinity))([^A-Za-z0-9_]|$)", std::regex::icase);
  std::smatch m;
  if (!std::regex_search(text, m, pattern)) return "";
  const std::size_t at = static_cast<std::size_t>(m.position(2));
  return "'" + m.str(2) + "' in ..." + text.substr(at > 60 ? at - 60 : 0, 120) + "...";
}

struct Case {
  Args args;
  int exit_code;  // the outcome's status (README, "Exit codes")
};

class NoNan : public brachio::testing::CliTest {
 protected:
  void ExpectNoNonFinite(const Case& c) {
    const CliResult r = Run(c.args);
    EXPECT_FALSE(r.signaled) << r;
    EXPECT_EQ(r.exit_code, c.exit_code) << r;
    EXPECT_EQ(FirstNonFinite(r.out), "") << "stdout\n" << r;
    EXPECT_EQ(FirstNonFinite(r.err), "") << "stderr\n" << r;
    ++commands_;
  }
  // Every file the commands wrote (all text: CSV, JSON, YAML).
  void ExpectNoNonFiniteInFiles() {
    int files = 0;
    for (const auto& e : fs::recursive_directory_iterator(work_)) {
      if (!e.is_regular_file()) continue;
      ++files;
      EXPECT_EQ(FirstNonFinite(ReadText(e.path())), "") << e.path();
    }
    std::cout << "[measured] " << commands_ << " commands, " << files << " files written, no non-finite number\n";
  }
  int commands_ = 0;
};

TEST_F(NoNan, DesignSimulateAndRunOnTheirFailingPaths) {
  const std::vector<Case> cases = {
      {{"design", "ladder", "--spacing", "0.6", "-o", "l.yaml"}, 0},
      {{"design", "ladder", "--spacing", "0.05"}, 1},  // no physical solution
      {{"design", "ladder", "--spacing", "0.05", "--json"}, 1},
      {{"config", "check", "l.yaml"}, 0},
      {{"config", "check", "l.yaml", "--json"}, 0},
      {{"model", "show", "table1", "--json"}, 0},
      // A numerical failure: the kick overflows the right-hand side at t = 0.
      {{"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "ladder:0.6", "--kick-voltage", "1e308",
        "--kick-duration", "0.1"}, 1},
      {{"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "ladder:0.6", "--kick-voltage", "1e308",
        "--kick-duration", "0.1", "--json"}, 1},
      // A missed bar, its trajectory written.
      {{"simulate", "--controller", "ladder", "--omega", "2.5", "--start", "ladder:0.6", "--duration", "1.5", "-o",
        "missed.csv"}, 1},
      {{"simulate", "--controller", "ladder", "--omega", "2.5", "--start", "ladder:0.6", "--duration", "1.5", "--json"}, 1},
      // The shortest run, with no samples in between.
      {{"simulate", "--voltage", "zero", "--duration", "0.001", "--output-rate", "0", "--json"}, 0},
      {{"simulate", "--config", "l.yaml", "-o", "captured.csv", "--json"}, 0},
      // A run stopped at once, and one on a dead link (the watchdog's safe stop).
      {{"run", "l.yaml", "--robot", "sim", "--max-time", "0.001", "--log", "short.csv"}, 1},
      {{"run", "l.yaml", "--robot", "sim", "--max-time", "0.001", "--json"}, 1},
      {{"run", "l.yaml", "--robot", "udp://127.0.0.1:1", "--max-time", "2", "--link-timeout", "0.002", "--log",
        "dead.csv", "--json"}, 1},
      {{"run", "l.yaml", "--robot", "sim", "--log", "run.csv"}, 0},
      // One sample: no spread to speak of.
      {{"verify", "l.yaml", "--uncertainty", std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml",
        "--samples", "1", "-o", "verify.csv"}, 0},
      // A resumable results file: a completed sample has no miss.
      {{"verify", "l.yaml", "--uncertainty", std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml",
        "--samples", "2", "--results", "verify-results.txt"}, 0},
      {{"verify", "l.yaml", "--uncertainty", std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml",
        "--samples", "1", "--json"}, 0},
      // Undetermined parameters (the default fit's scale), from a run log and a trajectory.
      {{"identify", "run.csv", "--model", "table1", "--no-refine", "--report", "report", "-o", "identified.yaml"}, 0},
      {{"identify", "run.csv", "--model", "table1", "--no-refine", "--json"}, 0},
      {{"identify", "missed.csv", "--model", "table1", "--no-refine", "--json"}, 0},
  };
  for (const Case& c : cases) ExpectNoNonFinite(c);
  ExpectNoNonFiniteInFiles();
}

}  // namespace
