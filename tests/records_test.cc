// Records that never mix or tear, end to end: two runs into one log and two studies into one
// folder started together (one writes, the other is refused and removes nothing), a streamed
// log through a symlink into another folder and into a FIFO with a reader, `-o -` (the data
// alone on stdout), and a log, a results file and the emulator's fault log when the disk fills
// (/dev/full, or a file size limit: `ulimit -f` with SIGXFSZ ignored, so writes fail with EFBIG).
#include <arpa/inet.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <nlohmann/json.hpp>
#include <thread>

#include "brachio/common/error.h"
#include "cli_harness.h"

#ifndef BRACHIO_EMULATOR
#error "BRACHIO_EMULATOR (the path of brachio-emulator) must be defined"
#endif

namespace {

namespace fs = std::filesystem;
using brachio::testing::CliResult;
using brachio::testing::ReadText;
using brachio::testing::WriteText;

constexpr double kPeriod = 0.002;  // s, the designed ladder config's 500 Hz

class Records : public brachio::testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    ASSERT_EQ(Run({"design", "ladder", "--spacing", "0.6", "-o", "l.yaml"}).exit_code, 0);
  }
  // `brachio args...` under a file size limit of `kib` KiB with SIGXFSZ ignored.
  CliResult RunLimited(int kib, const std::string& program, const brachio::testing::Args& args) {
    std::string command = "trap '' XFSZ; ulimit -f " + std::to_string(kib) + "; exec " + brachio::testing::Quote(program);
    for (const auto& a : args) command += " " + brachio::testing::Quote(a);
    return brachio::testing::RunProgram("bash", work_, capture_, {"-c", command});
  }
  // The last line of `text` (without its newline).
  static std::string LastLine(const std::string& text) {
    const std::string trimmed = text.substr(0, text.find_last_not_of('\n') + 1);
    return trimmed.substr(trimmed.rfind('\n') + 1);
  }
  // A run log's text is whole: the header, then rows as wide as it, one per tick from t = 0 at
  // the control period, the last ending in a newline. Returns the rows.
  static std::size_t ExpectWholeLog(const std::string& text) {
    EXPECT_FALSE(text.empty());
    if (text.empty()) return 0;
    EXPECT_EQ(text.back(), '\n');
    const auto csv = brachio::testing::ParseCsv(text, false);
    EXPECT_EQ(csv.header.front(), "t");
    for (std::size_t i = 0; i < csv.rows.size(); ++i) {
      EXPECT_NEAR(csv.rows[i][0], static_cast<double>(i) * kPeriod, 1e-9) << "row " << i;
      if (HasFailure()) break;
    }
    return csv.rows.size();
  }
};

// Two `run --log run.csv` 0.7 s apart: the second is refused with one line naming the log and
// that another process writes it, before touching it; the first completes with a whole log
// (one row per tick) and a complete manifest.
TEST_F(Records, TwoRunsIntoOneLogTheSecondIsRefused) {
  CliResult first;
  std::thread a([&] { first = Run({"run", "l.yaml", "--realtime", "--log", "run.csv", "--json"}); });
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  const CliResult second = brachio::testing::RunBrachio(work_, root_, {"run", "l.yaml", "--realtime", "--log", "run.csv"});
  a.join();
  brachio::testing::ExpectBadInputResult(second, {"run.csv", "another brachio process"});
  ASSERT_EQ(first.exit_code, 0) << first;
  const std::size_t rows = ExpectWholeLog(ReadText(work_ / "run.csv"));
  const auto summary = nlohmann::json::parse(first.out);
  EXPECT_EQ(static_cast<long>(rows), summary.at("ticks").get<long>());
  const auto manifest = nlohmann::json::parse(ReadText(work_ / "run.csv.json"));
  EXPECT_TRUE(manifest.at("complete").get<bool>());
  const std::string command = manifest.at("command").get<std::string>();  // the first's, not the refused one's
  EXPECT_EQ(command.substr(command.size() - 6), "--json") << command;
  EXPECT_FALSE(fs::exists(work_ / "run.csv.lock"));
}

// Two studies into one folder started together: one runs to the end, the other is refused
// naming the results file, and the folder holds the first's whole results, table and manifest.
TEST_F(Records, TwoStudiesIntoOneFolderOneRunsTheOtherIsRefused) {
  WriteText(work_ / "s.yaml",
            "study: two\ncommand: verify\nparameters:\n  configs:\n    - {name: n, file: l.yaml, start: ceiling}\n"
            "  c2_error: [0 %, 30 %]\n  mass_error: [5 %, 10 %]\n  samples: 150\n  threads: 1\n"
            "outputs: {table: robustness.csv}\n");
  fs::create_directories(root_ / "capture2");
  CliResult one, two;
  std::thread a([&] { one = Run({"study", "s.yaml", "-o", "out"}); });
  std::thread b([&] { two = brachio::testing::RunBrachio(work_, root_ / "capture2", {"study", "s.yaml", "-o", "out"}); });
  a.join();
  b.join();
  ASSERT_TRUE((one.exit_code == 0) != (two.exit_code == 0)) << one << "\n" << two;
  const CliResult& refused = one.exit_code == 0 ? two : one;
  brachio::testing::ExpectBadInputResult(refused, {"results.txt", "another brachio process"});
  const std::string results = ReadText(work_ / "out/results.txt");
  EXPECT_EQ(std::count(results.begin(), results.end(), '\n'), 1 + 4 * 150);
  EXPECT_TRUE(fs::exists(work_ / "out/robustness.csv"));
  EXPECT_TRUE(fs::exists(work_ / "out/manifest.json"));
  EXPECT_FALSE(fs::exists(work_ / "out/results.txt.lock"));
}

// A study killed during its final write leaves temporaries beside its table; the run that
// resumes it removes them (their process has ended) and nothing else.
TEST_F(Records, TheResumedStudyRemovesTheKilledRunsTemporaries) {
  WriteText(work_ / "s.yaml", "study: l\ncommand: design-ladder\nparameters:\n  spacing: {from: 0.5 m, to: 0.6 m, count: 2}\n"
                              "  models: [table1]\noutputs: {table: l.csv}\n");
  ASSERT_EQ(Run({"study", "s.yaml", "-o", "out"}).exit_code, 0);
  const pid_t ended = [] {
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    ::waitpid(pid, nullptr, 0);
    return pid;
  }();
  const std::string leftover = "l.csv.tmp-" + std::to_string(ended) + "-4711";
  WriteText(work_ / "out" / leftover, "half a table");
  WriteText(work_ / "out/notes.txt", "mine\n");
  const CliResult again = Run({"study", "s.yaml", "-o", "out"});
  ASSERT_EQ(again.exit_code, 0) << again;
  EXPECT_FALSE(fs::exists(work_ / "out" / leftover));
  EXPECT_EQ(ReadText(work_ / "out/notes.txt"), "mine\n");
}

// A streamed log through a symlink into another folder: written at the target, the link kept,
// no lock file left in either folder.
TEST_F(Records, AStreamedLogThroughASymlinkIsWrittenAtItsTarget) {
  fs::create_directories(work_ / "elsewhere");
  fs::create_symlink("elsewhere/target.csv", work_ / "link.csv");
  const CliResult r = Run({"run", "l.yaml", "--log", "link.csv", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(work_ / "link.csv")));
  const std::size_t rows = ExpectWholeLog(ReadText(work_ / "elsewhere/target.csv"));
  EXPECT_EQ(static_cast<long>(rows), nlohmann::json::parse(r.out).at("ticks").get<long>());
  EXPECT_FALSE(fs::exists(work_ / "elsewhere/target.csv.lock"));
  EXPECT_FALSE(fs::exists(work_ / "link.csv.lock"));
}

// A log into a FIFO with a reader: the reader gets the whole log; the FIFO stays a FIFO and no
// manifest is made beside it (there is no file to describe).
TEST_F(Records, ALogIntoAFifoReachesItsReader) {
  const fs::path fifo = work_ / "log.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] {
    std::ifstream in(fifo, std::ios::binary);
    received.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  const CliResult r = Run({"run", "l.yaml", "--log", "log.fifo", "--json"});
  reader.join();
  ASSERT_EQ(r.exit_code, 0) << r;
  const std::size_t rows = ExpectWholeLog(received);
  EXPECT_EQ(static_cast<long>(rows), nlohmann::json::parse(r.out).at("ticks").get<long>());
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  EXPECT_FALSE(fs::exists(work_ / "log.fifo.json"));
}

// `-o -`: the data alone on stdout (the same bytes as a file), the command's own summary on
// stderr; a figure to `-` and two outputs to `-` are refused with a reason.
TEST_F(Records, DashWritesTheDataAloneToStdout) {
  const CliResult file = Run({"simulate", "--config", "l.yaml", "-o", "traj.csv"});
  ASSERT_EQ(file.exit_code, 0) << file;
  const CliResult dash = Run({"simulate", "--config", "l.yaml", "-o", "-"});
  ASSERT_EQ(dash.exit_code, 0) << dash;
  EXPECT_EQ(dash.out, ReadText(work_ / "traj.csv"));
  // The summary, moved to stderr (the wall time in it differs from run to run).
  EXPECT_EQ(dash.err.substr(0, dash.err.find('\n')), file.out.substr(0, file.out.find('\n')));
  EXPECT_NE(dash.err.find("wrote      - ("), std::string::npos) << dash;
  const CliResult config = Run({"design", "ladder", "--spacing", "0.6", "-o", "-"});
  ASSERT_EQ(config.exit_code, 0) << config;
  // The config as the file holds it, but for its provenance (when and how it was made).
  const std::string written = ReadText(work_ / "l.yaml");
  EXPECT_EQ(config.out.substr(0, config.out.find("provenance:")), written.substr(0, written.find("provenance:")));
  EXPECT_TRUE(config.err.empty() || config.err.find("error") == std::string::npos) << config;
  brachio::testing::ExpectBadInputResult(Run({"simulate", "--config", "l.yaml", "-o", "x.csv", "--plot", "-"}),
                                         {"--plot", "'-'", ".svg or .png"});
  brachio::testing::ExpectBadInputResult(Run({"simulate", "--config", "l.yaml", "-o", "-", "--plot", "-"}),
                                         {"--plot", "already taken by --output"});
  WriteText(work_ / "s.yaml", "study: l\ncommand: design-ladder\nparameters:\n  spacing: {from: 0.5 m, to: 0.6 m, count: 2}\n"
                              "  models: [table1]\noutputs: {table: l.csv}\n");
  const CliResult study = Run({"study", "s.yaml", "-o", "-"});
  EXPECT_EQ(study.exit_code, 2) << study;
  EXPECT_NE(LastLine(study.err).find("error: --output: '-': a study writes a folder"), std::string::npos) << study;
  EXPECT_TRUE(study.out.empty()) << study;
  EXPECT_FALSE(fs::exists(work_ / "-"));
}

// A run log on a full device: the run ends, says that nothing of the log was written, exit 2.
// Under a file size limit the log ends on its last whole row, and the message says how many
// rows it holds and the time of the last; so does the manifest.
TEST_F(Records, ARunLogOnAFullDiskEndsOnAWholeRowAndSaysSo) {
  if (fs::is_character_file("/dev/full")) {
    const CliResult full = Run({"run", "l.yaml", "--log", "/dev/full"});
    EXPECT_EQ(full.exit_code, 2) << full;
    EXPECT_EQ(LastLine(full.err), "error: /dev/full: disk full after 0 rows; the log holds no row") << full;
    EXPECT_FALSE(fs::exists("/dev/full.json"));
  }
  const CliResult r = RunLimited(64, BRACHIO_CLI, {"run", "l.yaml", "--log", "run.csv"});
  EXPECT_EQ(r.exit_code, 2) << r;
  const std::string text = ReadText(work_ / "run.csv");
  EXPECT_LE(text.size(), 64u * 1024u);
  const std::size_t rows = ExpectWholeLog(text);
  ASSERT_GT(rows, 10u);
  const std::string said = fmt::format("error: run.csv: the file size limit was reached after {} rows; the log ends at t = {} s",
                                       rows, brachio::FormatNumber(static_cast<double>(rows - 1) * kPeriod));
  EXPECT_EQ(LastLine(r.err), said) << r;
  const auto manifest = nlohmann::json::parse(ReadText(work_ / "run.csv.json"));
  EXPECT_EQ("error: " + manifest.at("log_lost").get<std::string>(), said);
}

// A real full disk: a 64 KiB tmpfs (mounted when the process may, as root in a container;
// skipped otherwise). The log ends on a whole row and the message says how many and where.
TEST_F(Records, ARunLogOnASmallFilesystemEndsOnAWholeRow) {
  const fs::path small = work_ / "small";
  fs::create_directories(small);
  if (std::system(("mount -t tmpfs -o size=64k tmpfs " + brachio::testing::Quote(small.string()) + " 2>/dev/null").c_str()) != 0) {
    GTEST_SKIP() << "mounting a tmpfs is not permitted here";
  }
  struct Unmount {
    fs::path at;
    ~Unmount() { (void)!std::system(("umount " + brachio::testing::Quote(at.string())).c_str()); }
  } unmount{small};
  const CliResult r = Run({"run", "l.yaml", "--log", "small/run.csv"});
  EXPECT_EQ(r.exit_code, 2) << r;
  const std::size_t rows = ExpectWholeLog(ReadText(small / "run.csv"));
  ASSERT_GT(rows, 10u);
  const std::string said = fmt::format("error: small/run.csv: disk full after {} rows; the log ends at t = {} s", rows,
                                       brachio::FormatNumber(static_cast<double>(rows - 1) * kPeriod));
  EXPECT_EQ(LastLine(r.err).substr(0, said.size()), said) << r;
}

// `verify --results` under a file size limit: the run stops as soon as the file fails (no more
// samples handed out), exits 2 naming how many results the file holds, which are whole lines;
// run again with room, it resumes from them and completes with the statistics of an
// uninterrupted run.
TEST_F(Records, VerifyResultsOnAFullDiskStopAtOnceKeepWholeLinesAndResume) {
  const std::string u = std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml";
  const brachio::testing::Args args = {"verify", "l.yaml", "--uncertainty", u, "--samples", "400", "-j", "1"};
  const auto with = [&](brachio::testing::Args more) {
    brachio::testing::Args all = args;
    all.insert(all.end(), more.begin(), more.end());
    return all;
  };
  const CliResult whole_run = Run(with({"--json"}));  // uninterrupted, no results file
  ASSERT_EQ(whole_run.exit_code, 0) << whole_run;
  const CliResult full = RunLimited(4, BRACHIO_CLI, with({"--results", "r.txt"}));  // room for about 20 results
  EXPECT_EQ(full.exit_code, 2) << full;
  const std::string text = ReadText(work_ / "r.txt");
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const long stored = static_cast<long>(std::count(text.begin(), text.end(), '\n')) - 1;
  ASSERT_GT(stored, 0);
  ASSERT_LT(stored, 60);
  EXPECT_EQ(LastLine(full.err), fmt::format("error: r.txt: the file size limit was reached: {} of 400 results are stored in it; "
                                            "run again with room to resume from them", stored))
      << full;
  // Stopped at once: about 20 of 400 samples run (measured 0.05 s against 0.63 s for all of them).
  EXPECT_LT(full.seconds, 0.25 * whole_run.seconds) << full.seconds << " s against " << whole_run.seconds << " s for all";
  const CliResult again = Run(with({"--results", "r.txt", "--json"}));
  ASSERT_EQ(again.exit_code, 0) << again;
  auto resumed = nlohmann::json::parse(again.out), uninterrupted = nlohmann::json::parse(whole_run.out);
  EXPECT_EQ(resumed.at("resumed").get<long>(), stored);
  for (auto* j : {&resumed, &uninterrupted}) {
    j->erase("resumed");
    j->erase("wall_seconds");
  }
  EXPECT_EQ(resumed, uninterrupted);
  const std::string whole = ReadText(work_ / "r.txt");
  EXPECT_EQ(std::count(whole.begin(), whole.end(), '\n'), 401);
}

// The emulator's fault log on a full device: the emulator serves the run, then says the log
// lost everything and exits 2.
TEST_F(Records, TheEmulatorSaysItsFaultLogWasLost) {
  if (!fs::is_character_file("/dev/full")) GTEST_SKIP() << "no /dev/full";
  // A port the kernel hands out now (bound, read, closed).
  const int probe = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof address;
  ASSERT_EQ(::bind(probe, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  ::getsockname(probe, reinterpret_cast<sockaddr*>(&address), &size);
  ::close(probe);
  const std::string url = "udp://127.0.0.1:" + std::to_string(ntohs(address.sin_port));
  const std::string script = brachio::testing::Quote(BRACHIO_EMULATOR) + " --listen " + url +
                             " --config l.yaml --lockstep --idle-exit 1 --fault-log /dev/full 2>emulator.err & sleep 0.3; " +
                             brachio::testing::Quote(BRACHIO_CLI) + " run l.yaml --robot " + url + " >/dev/null; wait $!";
  const CliResult r = brachio::testing::RunProgram("bash", work_, capture_, {"-c", script});
  EXPECT_EQ(r.exit_code, 2) << r << ReadText(work_ / "emulator.err");
  EXPECT_EQ(LastLine(ReadText(work_ / "emulator.err")), "error: /dev/full: disk full after 0 rows; the fault log holds no row");
}

}  // namespace
