// `brachio study` distributed and resumable (study/study.h): a verify study's table and figure
// under `mpirun -np 2` byte-identical to one process's, a study killed with SIGKILL part-way and
// started again byte-identical to an uninterrupted run, a changed study file refused, and a
// verify study's cell the same samples as `brachio verify` over the same uncertainty.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_harness.h"

namespace {

namespace fs = std::filesystem;
using brachio::testing::Args;
using brachio::testing::ReadText;
using brachio::testing::WriteText;

// One nominal ladder config at two c2 and two mass error sizes: 4 × `samples` tasks.
std::string VerifyStudy(int samples) {
  return "study: small-robustness\ncommand: verify\nparameters:\n"
         "  configs:\n    - {name: nominal-ladder, file: ladder.yaml, start: ceiling}\n"
         "  c2_error: [0 %, 30 %]\n  mass_error: [5 %, 10 %]\n  samples: " +
         std::to_string(samples) + "\n  threads: 1\noutputs: {table: robustness.csv, plot: robustness.svg}\n";
}

class StudyCli : public brachio::testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    ASSERT_EQ(Run({"design", "ladder", "--spacing", "0.6", "-o", "ladder.yaml"}).exit_code, 0);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  }
  long Lines(const fs::path& path) {
    const std::string text = ReadText(path);
    return static_cast<long>(std::count(text.begin(), text.end(), '\n'));
  }
};

// The table: one row per (config, c2 error, mass error), probabilities and Wilson intervals that
// agree with the counts; the figure; the results file holds every task.
TEST_F(StudyCli, VerifyStudyWritesTableFigureAndResults) {
  WriteText(work_ / "s.yaml", VerifyStudy(40));
  const auto r = Run({"study", "s.yaml", "-o", "out", "-j", "2"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const auto csv = brachio::testing::ParseCsv(ReadText(work_ / "out/robustness.csv"), false);
  EXPECT_EQ(csv.header, (std::vector<std::string>{"config", "c2_error", "mass_error", "samples", "successes", "p", "ci_low",
                                                   "ci_high"}));
  ASSERT_EQ(csv.rows.size(), 4u);
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    EXPECT_EQ(csv.cells[i][0], "nominal-ladder");
    EXPECT_EQ(csv.Number(i, "samples"), 40);
    EXPECT_DOUBLE_EQ(csv.Number(i, "p"), csv.Number(i, "successes") / 40.0);
    EXPECT_LE(csv.Number(i, "ci_low"), csv.Number(i, "p"));
    EXPECT_GE(csv.Number(i, "ci_high"), csv.Number(i, "p"));
  }
  EXPECT_EQ(csv.Number(2, "c2_error"), 30);
  EXPECT_EQ(csv.Number(3, "mass_error"), 10);
  EXPECT_NE(ReadText(work_ / "out/robustness.svg").find("<svg"), std::string::npos);
  const std::string results = ReadText(work_ / "out/results.txt");
  EXPECT_EQ(results.rfind("# brachio study results ", 0), 0u);
  EXPECT_EQ(Lines(work_ / "out/results.txt"), 1 + 4 * 40);
  const auto m = nlohmann::json::parse(ReadText(work_ / "out/manifest.json"));
  EXPECT_EQ(m["command_kind"], "verify");
  EXPECT_EQ(m["points"], 160);
  EXPECT_EQ(m["resumed"], 0);
}

// A cell of the study is `brachio verify` over the same uncertainty (problems/uncertainty-paper.yaml
// is m1, m2 ±5 % and c2 ±30 %, seed 1) from the same first sample: the same successes.
TEST_F(StudyCli, VerifyStudyCellIsBrachioVerify) {
  WriteText(work_ / "s.yaml", VerifyStudy(60));
  ASSERT_EQ(Run({"study", "s.yaml", "-o", "out", "-j", "2"}).exit_code, 0);
  const auto v = Run({"verify", "ladder.yaml", "--uncertainty", std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml",
                      "--samples", "60", "--first-sample", "100000", "-j", "2", "--json"});
  ASSERT_EQ(v.exit_code, 0) << v;
  const auto csv = brachio::testing::ParseCsv(ReadText(work_ / "out/robustness.csv"), false);
  ASSERT_EQ(csv.rows.size(), 4u);
  ASSERT_EQ(csv.Number(2, "c2_error"), 30);
  ASSERT_EQ(csv.Number(2, "mass_error"), 5);
  EXPECT_EQ(csv.Number(2, "successes"), nlohmann::json::parse(v.out)["successes"].get<double>());
  EXPECT_LT(csv.Number(2, "successes"), 60) << "c2 +-30 % fails some nominal samples; the comparison should see both outcomes";
}

// Two MPI ranks of one thread each write the table and the figure byte for byte as one process
// on two threads; rank 0 alone prints.
TEST_F(StudyCli, TwoMpiRanksWriteTheSingleProcessOutputs) {
  WriteText(work_ / "s.yaml", VerifyStudy(50));
  const auto one = Run({"study", "s.yaml", "-o", "one", "-j", "2"});
  ASSERT_EQ(one.exit_code, 0) << one;
  const auto two = brachio::testing::RunProgram(
      "mpirun", work_, capture_,
      {"--allow-run-as-root", "--oversubscribe", "-np", "2", BRACHIO_CLI, "study", "s.yaml", "-o", "two", "-j", "1"});
  ASSERT_EQ(two.exit_code, 0) << two;
  EXPECT_NE(two.out.find("on 2 ranks"), std::string::npos) << two;
  EXPECT_EQ(std::count(two.out.begin(), two.out.end(), '\n'), std::count(one.out.begin(), one.out.end(), '\n')) << two;
  const std::string table = ReadText(work_ / "one/robustness.csv");
  EXPECT_GT(table.size(), 100u);
  EXPECT_EQ(table, ReadText(work_ / "two/robustness.csv"));
  EXPECT_EQ(ReadText(work_ / "one/robustness.svg"), ReadText(work_ / "two/robustness.svg"));
  EXPECT_EQ(Lines(work_ / "two/results.txt"), 1 + 4 * 50);
}

// A design-ladder study on two ranks: the same families as one process (every column but the
// solver's wall time).
TEST_F(StudyCli, LadderStudyOnTwoMpiRanksIsTheSingleProcessTable) {
  WriteText(work_ / "l.yaml",
            "study: l\ncommand: design-ladder\nparameters:\n  spacing: {from: 0.4 m, to: 0.8 m, count: 9}\n"
            "  models: [table1, ladder-tuned, point-mass]\noutputs: {table: l.csv}\n");
  ASSERT_EQ(Run({"study", "l.yaml", "-o", "one"}).exit_code, 0);
  const auto two = brachio::testing::RunProgram(
      "mpirun", work_, capture_, {"--allow-run-as-root", "--oversubscribe", "-np", "2", BRACHIO_CLI, "study", "l.yaml", "-o", "two"});
  ASSERT_EQ(two.exit_code, 0) << two;
  const auto a = brachio::testing::ParseCsv(ReadText(work_ / "one/l.csv"), false);
  const auto b = brachio::testing::ParseCsv(ReadText(work_ / "two/l.csv"), false);
  ASSERT_EQ(a.header, b.header);
  ASSERT_EQ(a.cells.size(), 27u);
  ASSERT_EQ(b.cells.size(), 27u);
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    for (std::size_t j = 0; j < a.header.size(); ++j) {
      if (a.header[j] != "solve_seconds") {
        EXPECT_EQ(a.cells[i][j], b.cells[i][j]) << i << " " << a.header[j];
      }
    }
  }
}

// A capture-map study on two ranks: the same map, byte for byte, as one process on two threads.
TEST_F(StudyCli, MapStudyOnTwoMpiRanksIsTheSingleProcessMap) {
  WriteText(work_ / "m.yaml",
            "study: m\ncommand: map-swingup\nparameters:\n  spacing: 0.6 m\n  model: swingup-tuned\n"
            "  ke: {from: 0.01, to: 1.5, count: 10}\n  energy_ratio: {from: 0.9, to: 1.3, count: 8}\n  threads: 2\n"
            "outputs: {table: m.csv}\n");
  ASSERT_EQ(Run({"study", "m.yaml", "-o", "one"}).exit_code, 0);
  const auto two = brachio::testing::RunProgram(
      "mpirun", work_, capture_,
      {"--allow-run-as-root", "--oversubscribe", "-np", "2", BRACHIO_CLI, "study", "m.yaml", "-o", "two", "-j", "1"});
  ASSERT_EQ(two.exit_code, 0) << two;
  const std::string csv = ReadText(work_ / "one/m.csv");
  EXPECT_GT(csv.size(), 1000u);
  EXPECT_EQ(csv, ReadText(work_ / "two/m.csv"));
  EXPECT_EQ(Lines(work_ / "two/results.txt"), 1 + 80);
}

// Two runs into one folder at once (a rank left over from a killed mpirun, a second terminal):
// the second is refused while the first appends, and the first ends as an uninterrupted run.
TEST_F(StudyCli, ASecondRunIntoTheSameFolderIsRefusedWhileTheFirstRuns) {
  WriteText(work_ / "s.yaml", VerifyStudy(300));
  const std::string cli = brachio::testing::Quote(BRACHIO_CLI);
  const auto r = brachio::testing::RunProgram(
      "sh", work_, capture_,
      {"-c", cli + " study s.yaml -o out -j 1 >first.txt 2>&1 & "
                 "while [ \"$(wc -l < out/results.txt 2>/dev/null || echo 0)\" -lt 2 ]; do sleep 0.02; done; " + cli +
                 " study s.yaml -o out -j 1; echo \"second $?\"; wait $!; echo \"first $?\""});
  EXPECT_NE(r.out.find("second 2"), std::string::npos) << r;
  EXPECT_NE(r.out.find("first 0"), std::string::npos) << r;
  EXPECT_NE(r.err.find("another brachio process"), std::string::npos) << r;
  EXPECT_EQ(Lines(work_ / "out/results.txt"), 1 + 4 * 300) << "the refused run appended or removed something";
}

// Killed with SIGKILL part-way (a few times, later each time) and started again with the same
// command, the study skips what its results file holds and ends with the table and the figure
// byte-identical to an uninterrupted run's; a changed study file is refused (exit 2, the
// results file untouched).
TEST_F(StudyCli, KilledAndResumedEndsIdenticalAndAnotherStudyIsRefused) {
  WriteText(work_ / "s.yaml", VerifyStudy(150));
  const brachio::testing::CliResult whole = Run({"study", "s.yaml", "-o", "whole", "-j", "1"});
  ASSERT_EQ(whole.exit_code, 0) << whole;
  const Args resumable = {BRACHIO_CLI, "study", "s.yaml", "-o", "resumed", "-j", "1"};
  int kills = 0;
  // Later each time, as fractions of the uninterrupted run's wall time, so that a slow or busy
  // machine still kills each run part-way. (Their sum stays below 1: the killed runs together
  // must not finish the work. The floor is only the process's start, about 0.02 s: a floor
  // near the whole run's 0.6 s on a quiet machine let the killed runs finish it.)
  for (const auto& [at_least, fraction] : {std::pair{0.05, 0.15}, {0.05, 0.2}, {0.05, 0.25}}) {
    const std::string after = std::to_string(std::max(at_least, fraction * whole.seconds));
    Args killed = {"-s", "KILL", after};
    killed.insert(killed.end(), resumable.begin(), resumable.end());
    kills += brachio::testing::RunProgram("timeout", work_, capture_, killed).exit_code == 137;
  }
  EXPECT_GT(kills, 0) << "no run was killed part-way; the test proves nothing";
  ASSERT_TRUE(fs::exists(work_ / "resumed/results.txt")) << "a killed study must leave its results file";
  EXPECT_FALSE(fs::exists(work_ / "resumed/robustness.csv")) << "the last run was killed before writing its table";
  const long complete = Lines(work_ / "resumed/results.txt") - 1;
  EXPECT_GT(complete, 0);
  EXPECT_LT(complete, 600);
  const auto finished = brachio::testing::RunProgram(resumable[0], work_, capture_, {resumable.begin() + 1, resumable.end()});
  ASSERT_EQ(finished.exit_code, 0) << finished;
  EXPECT_EQ(nlohmann::json::parse(ReadText(work_ / "resumed/manifest.json"))["resumed"].get<long>(), complete);
  EXPECT_EQ(ReadText(work_ / "resumed/robustness.csv"), ReadText(work_ / "whole/robustness.csv"));
  EXPECT_EQ(ReadText(work_ / "resumed/robustness.svg"), ReadText(work_ / "whole/robustness.svg"));
  // Started again once finished: everything from the file, the same outputs.
  ASSERT_EQ(Run({"study", "s.yaml", "-o", "resumed"}).exit_code, 0);
  EXPECT_EQ(ReadText(work_ / "resumed/robustness.csv"), ReadText(work_ / "whole/robustness.csv"));
  // Another sample count is another study: refused, naming the file, leaving it as it was.
  const std::string results = ReadText(work_ / "resumed/results.txt");
  WriteText(work_ / "s.yaml", VerifyStudy(151));
  brachio::testing::ExpectBadInputResult(Run({"study", "s.yaml", "-o", "resumed"}),
                                         {"resumed/results.txt", "another study", "choose another output folder"});
  EXPECT_EQ(ReadText(work_ / "resumed/results.txt"), results);
  EXPECT_EQ(ReadText(work_ / "resumed/robustness.csv"), ReadText(work_ / "whole/robustness.csv"));
}

}  // namespace
