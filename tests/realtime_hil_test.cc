// The runtime on a real link, in real time: brachio-emulator on its own clock and `brachio run
// --realtime` against it over UDP loopback, with seeded faults.
//
// What is asserted is what the design guarantees whatever the machine's load: the task's
// outcome, that every reading the emulator did not deliver (its --fault-log) is counted lost and
// nothing else is, that a silent robot is disabled within the watchdog plus one tick, that a
// 50 ms stall ends in the lost-link stop, and that commands stay finite and within the limit.
// Timing figures (jitter, overruns) belong to the benchmark (bench/bench_runtime.cc), not here.
// CTest runs these tests one at a time (RUN_SERIAL): they pace two processes on the wall clock.

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "udp_harness.h"

namespace {

// What the emulator's fault log says of each reading: sequence → fate (s sent, d dropped,
// c corrupted, h held back to be reordered, x not sent in a stall).
std::map<std::uint32_t, char> ReadFaultLog(const fs::path& path) {
  std::map<std::uint32_t, char> fates;
  std::istringstream in(ReadText(path));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const auto c1 = line.find(','), c2 = line.rfind(',');
    if (c1 == std::string::npos || c2 == c1) continue;
    fates[static_cast<std::uint32_t>(std::stoul(line.substr(0, c1)))] = line[c2 + 1];
  }
  return fates;
}

class RealtimeLink : public UdpLink {
 protected:
  // A real-time run with `faults` and the emulator's fault log.
  UdpRun Run(const std::string& faults, std::uint64_t seed, int rungs, const std::string& tag,
             double connect_delay = 0.0) {
    // The emulator exits after idle_exit without commands, from its start too: outlast the delay.
    return RunUdp(faults, seed, rungs, {"--realtime"}, tag + ".csv", /*realtime=*/true, /*idle_exit=*/1.0 + connect_delay,
                  {"--fault-log", tag + "_faults.csv"}, connect_delay);
  }

  // The readings the emulator did not deliver between the first and the last the controller
  // took are exactly the controller's lost count.
  void ExpectLostMatchesTheEmulator(const UdpRun& r, const std::string& tag) {
    ASSERT_TRUE(r.summary.contains("link") && r.summary["link"].is_object()) << r;
    const nlohmann::json& link = r.summary["link"];
    const auto fates = ReadFaultLog(work_ / (tag + "_faults.csv"));
    ASSERT_FALSE(fates.empty()) << "no fault log\n" << r;
    const std::uint32_t first = link.at("first_sequence").get<std::uint32_t>();
    const std::uint32_t last = link.at("last_sequence").get<std::uint32_t>();
    long undelivered = 0, seen = 0;
    for (const auto& [sequence, fate] : fates) {
      if (sequence < first || sequence > last) continue;
      ++seen;
      if (fate != 's') ++undelivered;
    }
    EXPECT_EQ(seen, static_cast<long>(last - first) + 1) << "the fault log misses sequence numbers\n" << r;
    EXPECT_EQ(r.summary.value("packets_lost", -1L), undelivered) << r;
    EXPECT_EQ(link.value("lost", -1L), undelivered) << r;
    std::cout << "[measured] " << tag << ": " << r.summary.value("outcome", "") << " in "
              << r.summary.value("duration", 0.0) << " s, " << r.summary.value("ticks", 0L) << " ticks; readings "
              << first << ".." << last << ": " << undelivered << " not delivered = " << link.value("lost", -1L)
              << " lost, " << link.value("rejected", -1L) << " rejected, " << link.value("out_of_order", -1L)
              << " out of order, " << link.value("superseded", -1L) << " superseded; "
              << r.summary.value("ticks_without_reading", -1L) << " ticks ran on the prediction; overruns "
              << r.summary.value("overruns", -1L) << ", jitter p99 " << r.summary.value("jitter_p99_us", -1.0)
              << " us\n";
  }
};

// 3 rungs from the ceiling complete in real time with 1 % and 5 % of the readings dropped, 1 %
// corrupted and 1 % reordered, over several seeds; each undelivered reading is counted lost.
TEST_F(RealtimeLink, ThreeRungsCompleteThroughLinkFaults) {
  const std::vector<std::pair<std::string, std::uint64_t>> cases = {
      {"drop=0.01", 3}, {"drop=0.01", 7}, {"drop=0.05", 3}, {"drop=0.05", 9},
      {"corrupt=0.01", 4}, {"corrupt=0.01", 8}, {"reorder=0.01", 5}, {"reorder=0.01", 6}};
  for (const auto& [faults, seed] : cases) {
    const std::string tag = faults.substr(0, faults.find('=')) + "_" + faults.substr(faults.find('=') + 1) + "_" +
                            std::to_string(seed);
    SCOPED_TRACE(tag);
    const UdpRun r = Run(faults, seed, 3, tag);
    ExpectCleanEnd(r);
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(r.summary.value("outcome", ""), "completed") << r;
    EXPECT_EQ(r.summary.value("rungs_completed", -1), 3) << r;
    ExpectLostMatchesTheEmulator(r, tag);
  }
}

// A robot that falls silent (no reading for 5 s from t = 1 s) is told to disable its drive
// within the watchdog (25 ticks) plus one tick of the last reading, and the stop is the lost
// link's.
TEST_F(RealtimeLink, SilentRobotIsDisabledWithinTheWatchdogAndOneTick) {
  const UdpRun r = Run("stall=5000@1.0", 3, 3, "silent");
  ExpectCleanEnd(r);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.summary.value("outcome", ""), "safe_stop") << r;
  EXPECT_NE(r.summary.value("reason", "").find("lost link"), std::string::npos) << r;
  const int cf = r.log.Col("fresh"), ct = r.log.Col("t");
  ASSERT_GE(cf, 0);
  const long stop = r.log.FirstPhase("safe_stop");
  ASSERT_GT(stop, 0) << r;
  long last_fresh = -1;
  for (long i = stop; i >= 0 && last_fresh < 0; --i) {
    if (r.log.Cell(static_cast<std::size_t>(i), cf) == "1") last_fresh = i;
  }
  ASSERT_GE(last_fresh, 0) << r;
  // The tick that commands the disable is within the watchdog plus one tick of the last reading.
  const double gap = r.log.Num(static_cast<std::size_t>(stop), ct) - r.log.Num(static_cast<std::size_t>(last_fresh), ct);
  EXPECT_LE(gap, 0.05 + kPeriod + 1e-9) << "disabled " << gap << " s after the last reading\n" << r;
  EXPECT_GE(gap, 0.05 - 1e-9) << "stopped before the watchdog ran out: another cause?\n" << r;
  EXPECT_NEAR(r.log.Num(static_cast<std::size_t>(last_fresh), ct), 1.0, 0.05) << r;
  std::cout << "[measured] silent robot: last reading at t = " << r.log.Num(static_cast<std::size_t>(last_fresh), ct)
            << " s, drive disabled " << gap << " s later (watchdog 0.05 s); wall " << r.summary.value("wall_seconds", 0.0)
            << " s\n";
}

// A 50 ms stall of the readings ends in a safe stop with the lost-link reason (not a spurious
// elbow-speed stop from a gap taken as one tick), about 0.05 s after the stall began 1.0 s into
// the task; also when the controller connects 1.5 s after the emulator started (its fault times
// count from the first command, not from its own start, so the stall is not over before the task
// begins).
TEST_F(RealtimeLink, FiftyMillisecondStallStopsWithTheLostLinkReason) {
  for (const auto& [seed, delay] : std::vector<std::pair<std::uint64_t, double>>{{3u, 0.0}, {4u, 0.0}, {5u, 1.5}}) {
    SCOPED_TRACE("seed " + std::to_string(seed) + ", connecting " + std::to_string(delay) + " s late");
    const UdpRun r = Run("stall=50@1.0", seed, 3, "stall_" + std::to_string(seed), delay);
    ExpectCleanEnd(r);
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(r.summary.value("outcome", ""), "safe_stop") << r;
    EXPECT_NE(r.summary.value("reason", "").find("lost link"), std::string::npos) << r;
    // Within a few ticks of 1.0 s + the watchdog; the two clocks start a tick or two apart.
    EXPECT_NEAR(r.summary.value("duration", 0.0), 1.05, 0.02) << r;
    std::cout << "[measured] 50 ms stall, seed " << seed << ", connected " << delay << " s late: "
              << r.summary.value("reason", "") << " at t = " << r.summary.value("duration", 0.0) << " s\n";
  }
}

}  // namespace
