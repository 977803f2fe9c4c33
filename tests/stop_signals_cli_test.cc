// Every stop is a safe stop: `brachio run --realtime` (simulated robot, and over UDP against
// brachio-emulator) sent SIGTERM or SIGHUP mid-task stops as for Ctrl-C: exit 1 (the task did
// not complete), the summary and the completed manifest give the signal as the reason, the log
// ends on whole rows with one row per tick and a zero command from the safe stop on, and (UDP)
// the robot received the disabling command. brachio-emulator sent a stop signal goes to its safe
// state: the controller is told and stops at once, the fault log is completed, exit 1.
//
// The signal is sent once the log has rows (the task is under way), not after a fixed time, so
// that a slow, shared machine changes only how far the task got.
#include <gtest/gtest.h>

#include "udp_harness.h"

namespace {

// Waits (up to 30 s) until the CSV at `path` has more than `rows` rows; false if `pid` exited
// first or the time ran out.
bool WaitForRows(const fs::path& path, std::size_t rows, pid_t pid) {
  const auto start = Clock::now();
  while (Seconds(start) < 30.0) {
    const std::string text = ReadText(path);
    if (static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) > rows + 1) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

class StopSignals : public UdpLink {
 protected:
  // `brachio run` of the 0.6 m ladder for 10 rungs in real time against `robot`, sent `signal`
  // once its log has 200 rows (0.4 s of task time); reaped, with its JSON summary and log.
  UdpRun RunAndSignal(const std::string& robot, int signal) {
    UdpRun run;
    const Args argv = {BRACHIO_CLI, "run", Ladder(), "--robot", robot, "--realtime", "--rungs", "10",
                       "--max-time", "30", "--json", "--log", "run.csv"};
    for (const auto& a : argv) run.cli.command += a + " ";
    const pid_t pid = Spawn(argv, work_, work_ / "run.out", work_ / "run.err");
    EXPECT_GT(pid, 0);
    if (pid <= 0) return run;
    const bool under_way = WaitForRows(work_ / "run.csv", 200, pid);
    EXPECT_TRUE(under_way) << "the run ended or logged nothing before the signal\n" << ReadText(work_ / "run.err");
    if (under_way) ::kill(pid, signal);
    run.cli.exit = Reap(pid, 30.0);
    run.cli.out = ReadText(work_ / "run.out");
    run.cli.err = ReadText(work_ / "run.err");
    try {
      run.summary = nlohmann::json::parse(run.cli.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << run.cli;
      return run;
    }
    run.ok = under_way && ReadLog(work_ / "run.csv", run.log);
    return run;
  }

  // A run stopped by a signal: exit 1, safe_stop for `reason` in the summary and the completed
  // manifest, one whole log row per tick, the last row the safe stop's zero command.
  void ExpectStoppedWith(const UdpRun& r, const std::string& reason) {
    ASSERT_TRUE(r.ok) << r.cli;
    EXPECT_TRUE(r.cli.exit.exited && !r.cli.exit.timed_out) << r.cli;
    EXPECT_EQ(r.cli.exit.code, 1) << r.cli;
    EXPECT_EQ(r.summary.value("outcome", ""), "safe_stop") << r.cli;
    EXPECT_EQ(r.summary.value("reason", ""), reason) << r.cli;
    const nlohmann::json manifest = nlohmann::json::parse(ReadText(work_ / "run.csv.json"));
    EXPECT_EQ(manifest.value("complete", false), true) << manifest.dump(2);
    EXPECT_EQ(manifest.value("outcome", ""), "safe_stop") << manifest.dump(2);
    EXPECT_EQ(manifest.value("reason", ""), reason) << manifest.dump(2);
    EXPECT_EQ(manifest.value("ticks", -1L), r.summary.value("ticks", -2L)) << manifest.dump(2);
    const std::string text = ReadText(work_ / "run.csv");
    ASSERT_FALSE(text.empty());
    EXPECT_EQ(text.back(), '\n') << "the log does not end on a whole row";
    EXPECT_EQ(static_cast<long>(r.log.rows.size()), r.summary.value("ticks", -1L));
    ASSERT_FALSE(r.log.rows.empty());
    const std::size_t last = r.log.rows.size() - 1;
    EXPECT_EQ(r.log.Cell(last, r.log.Col("phase")), "safe_stop");
    EXPECT_EQ(r.log.Num(last, r.log.Col("voltage")), 0.0);
    EXPECT_GT(r.summary.value("duration", 0.0), 0.3) << "stopped before the signal";
    std::cout << "[measured] " << reason << ": stopped at t = " << r.summary.value("duration", 0.0) << " s after "
              << r.summary.value("ticks", 0L) << " ticks, " << r.summary.value("rungs_completed", 0) << " rungs\n";
  }
};

TEST_F(StopSignals, SimulatedRunStopsSafelyOnSigterm) {
  ExpectStoppedWith(RunAndSignal("sim", SIGTERM), "interrupted by SIGTERM");
}

TEST_F(StopSignals, SimulatedRunStopsSafelyOnSighup) {
  ExpectStoppedWith(RunAndSignal("sim", SIGHUP), "interrupted by SIGHUP (the terminal or session closed)");
}

// Over UDP: the emulator's last applied command is the run's disabling one; the emulator, whose
// controller went quiet with the robot hanging on, exits 0.
TEST_F(StopSignals, UdpRunStopsSafelyOnSigtermAndTheRobotIsDisabled) {
  Emulator emulator(work_, {"--config", Ladder(), "--rungs", "10", "--idle-exit", "1"});
  std::string why;
  ASSERT_TRUE(emulator.Start(why)) << why;
  const UdpRun r = RunAndSignal(emulator.url(), SIGTERM);
  const Exit e = emulator.Finish(15.0);
  const std::string err = emulator.err();
  ExpectStoppedWith(r, "interrupted by SIGTERM");
  EXPECT_TRUE(e.exited && !e.timed_out) << e << "\n" << err;
  EXPECT_EQ(e.code, 0) << e << "\n" << err;
  EXPECT_NE(err.find(": drive disabled\n"), std::string::npos) << "the robot's last command left the drive on\n" << err;
  EXPECT_EQ(err.find("stopped by"), std::string::npos) << err;
}

// The emulator sent SIGHUP mid-task: its safe state (drive disabled), the controller told at
// once (it stops on that reading, not at its watchdog), the fault log complete, exit 1.
TEST_F(StopSignals, EmulatorStopsSafelyOnSighupAndTellsTheController) {
  Emulator emulator(work_, {"--config", Ladder(), "--rungs", "10", "--idle-exit", "5", "--fault-log", "faults.csv"});
  std::string why;
  ASSERT_TRUE(emulator.Start(why)) << why;
  const Args argv = {BRACHIO_CLI, "run", Ladder(), "--robot", emulator.url(), "--realtime", "--rungs", "10",
                     "--max-time", "30", "--json", "--log", "run.csv"};
  const pid_t pid = Spawn(argv, work_, work_ / "run.out", work_ / "run.err");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitForRows(work_ / "run.csv", 200, pid)) << ReadText(work_ / "run.err");
  const std::string faults_before = ReadText(work_ / "faults.csv");
  const auto sent = Clock::now();
  ASSERT_EQ(::kill(emulator.pid(), SIGHUP), 0);
  const Exit e = emulator.Finish(15.0);
  const Exit run = Reap(pid, 30.0);
  const double run_seconds = Seconds(sent);
  const std::string err = emulator.err();
  EXPECT_TRUE(e.exited && !e.timed_out) << e << "\n" << err;
  EXPECT_EQ(e.code, 1) << e << "\n" << err;
  EXPECT_NE(err.find("stopped by SIGHUP: drive disabled"), std::string::npos) << err;
  EXPECT_NE(err.find("brachio-emulator: done at robot time"), std::string::npos) << "no final summary\n" << err;
  const std::string faults = ReadText(work_ / "faults.csv");
  ASSERT_FALSE(faults.empty());
  EXPECT_EQ(faults.back(), '\n') << "the fault log does not end on a whole row";
  EXPECT_GE(faults.size(), faults_before.size());
  EXPECT_EQ(faults.rfind("sequence,robot_time,fate\n", 0), 0u);

  EXPECT_TRUE(run.exited && !run.timed_out) << run;
  EXPECT_EQ(run.code, 1) << run;
  const nlohmann::json summary = nlohmann::json::parse(ReadText(work_ / "run.out"));
  EXPECT_EQ(summary.value("outcome", ""), "safe_stop");
  EXPECT_EQ(summary.value("reason", ""), "the robot was stopped (its drive is disabled)") << summary.dump(2);
  const nlohmann::json manifest = nlohmann::json::parse(ReadText(work_ / "run.csv.json"));
  EXPECT_EQ(manifest.value("complete", false), true);
  EXPECT_EQ(manifest.value("reason", ""), "the robot was stopped (its drive is disabled)");
  std::cout << "[measured] emulator SIGHUP: the controller ended " << run_seconds << " s after the signal, at t = "
            << summary.value("duration", 0.0) << " s\n";
}

}  // namespace
