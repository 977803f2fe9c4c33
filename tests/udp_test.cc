// The UDP hardware link (runtime/udp_link.h, docs/protocol.md).
//
// 1. UdpRobot in process against a socket of the test playing the robot: what is accepted, what
//    is rejected (wrong peer, size, type, CRC) and what is dropped as out of order (duplicates,
//    older readings, serial-number wrap-around), and that a missing reply times out.
// 2. End to end over loopback: `brachio-emulator` (BRACHIO_EMULATOR) and `brachio run --robot
//    udp://...` (BRACHIO_CLI) as separate processes, each run in a fresh temp dir.
//    - lock-step, no faults: the per-tick log equals the in-process `--robot sim` run with the
//      same seed (the same robot, behind the wire protocol);
//    - seeded faults (drop, corrupt, dup/reorder, stall, freeze, NaN): the task completes or
//      stops safely, the stop comes within the watchdog (0.05 s = 25 ticks) of a stall or
//      freeze and within a tick of a NaN, and no tick ever commands a NaN or over-limit voltage;
//    - real time (no --lockstep, --realtime): a 1-rung task ends cleanly (timing not asserted).
//
// Ports: each emulator listens on a port the kernel just handed out for 127.0.0.1:0 (bound,
// read, closed), so parallel ctest runs do not collide; a lost race (bind fails) is retried on
// another port. Every emulator runs with a bounded --idle-exit and is reaped with waitpid (a
// bounded wait, then SIGKILL), so nothing is left running; every process is waited for with a
// deadline.

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/runtime/protocol.h"
#include "brachio/runtime/robot_interface.h"
#include "brachio/runtime/udp_link.h"
#include "udp_harness.h"


namespace {

namespace rt = brachio::runtime;
namespace pr = brachio::runtime::protocol;


// --- 1. UdpRobot in process -------------------------------------------------------------


// A UDP socket on 127.0.0.1 (a kernel-chosen port) that plays the robot.
class FakeRobot {
 public:
  FakeRobot() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a = Loopback(0);
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    socklen_t n = sizeof self_;
    ok_ = ok_ && ::getsockname(fd_, reinterpret_cast<sockaddr*>(&self_), &n) == 0;
  }
  ~FakeRobot() {
    if (fd_ >= 0) ::close(fd_);
  }
  FakeRobot(const FakeRobot&) = delete;
  FakeRobot& operator=(const FakeRobot&) = delete;

  bool ok() const { return ok_; }
  std::string Url() const { return "udp://127.0.0.1:" + std::to_string(ntohs(self_.sin_port)); }

  // Waits up to 1 s for a datagram from the controller; learns its address; decodes it.
  bool ReceiveCommand(rt::Command& command) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 1000) != 1) return false;
    std::uint8_t buffer[512];
    socklen_t n = sizeof controller_;
    const ssize_t size = ::recvfrom(fd_, buffer, sizeof buffer, 0, reinterpret_cast<sockaddr*>(&controller_), &n);
    have_controller_ = size > 0;
    return size > 0 && pr::Decode(buffer, static_cast<std::size_t>(size), command) == pr::DecodeStatus::kOk;
  }
  // Drains the commands queued so far; returns how many decoded.
  int DrainCommands() {
    int count = 0;
    std::uint8_t buffer[512];
    for (;;) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 0) != 1) return count;
      const ssize_t size = ::recv(fd_, buffer, sizeof buffer, 0);
      rt::Command c;
      if (size > 0 && pr::Decode(buffer, static_cast<std::size_t>(size), c) == pr::DecodeStatus::kOk) ++count;
    }
  }
  void SendRaw(const std::uint8_t* data, std::size_t size) const {
    ASSERT_TRUE(have_controller_);
    ASSERT_EQ(::sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&controller_), sizeof controller_),
              static_cast<ssize_t>(size));
  }
  void Send(const rt::SensorReading& r) const {
    pr::SensorPacket p;
    pr::Encode(r, p);
    SendRaw(p.data(), p.size());
  }
  const sockaddr_in& controller() const { return controller_; }

 private:
  int fd_ = -1;
  bool ok_ = false;
  sockaddr_in self_{};
  sockaddr_in controller_{};
  bool have_controller_ = false;
};

rt::SensorReading Reading(std::uint32_t sequence) {
  rt::SensorReading r;
  r.sequence = sequence;
  r.robot_time = 0.002 * sequence;
  r.gyro_rate = 0.01 * static_cast<double>(sequence % 1000) - 1.0;
  r.elbow_counts = -5903 + static_cast<std::int32_t>(sequence % 1000);
  r.gripper_closed[0] = true;
  r.gripper_closed[1] = (sequence & 1) != 0;
  r.echoed_command = sequence;
  return r;
}

// Connects a UdpRobot to a FakeRobot: the first exchange has no reply (the fake learns the
// controller's address from it) and counts as lost.
struct Linked {
  FakeRobot robot;
  rt::UdpRobot link;
  explicit Linked(double timeout) : link(robot.Url(), timeout) {}
};

TEST(UdpRobotLink, AcceptsTheConfiguredPeerAndCountsEverything) {
  Linked l(0.02);
  ASSERT_TRUE(l.robot.ok());
  rt::Command c;
  c.sequence = 1;
  c.voltage = -1.25;
  c.gripper_open[1] = true;
  c.enable = true;
  rt::SensorReading reading;
  reading.sequence = 4242;  // stale value, kept on a lost tick
  EXPECT_FALSE(l.link.Exchange(c, reading));  // nobody answers yet
  EXPECT_EQ(reading.sequence, 4242u);
  rt::Command got;
  ASSERT_TRUE(l.robot.ReceiveCommand(got));
  EXPECT_EQ(got.sequence, 1u);
  EXPECT_EQ(got.voltage, -1.25);
  EXPECT_TRUE(got.gripper_open[1]);
  EXPECT_FALSE(got.gripper_open[0]);
  EXPECT_TRUE(got.enable);

  // A reading queued before the exchange is the reply.
  l.robot.Send(Reading(5));
  c.sequence = 2;
  ASSERT_TRUE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, 5u);
  EXPECT_EQ(reading.elbow_counts, Reading(5).elbow_counts);
  EXPECT_EQ(reading.gyro_rate, Reading(5).gyro_rate);
  EXPECT_TRUE(reading.gripper_closed[1]);

  const rt::UdpLinkStatistics& s = l.link.statistics();
  EXPECT_EQ(s.sent, 2);
  EXPECT_EQ(s.received, 1);
  EXPECT_EQ(s.stale_ticks, 1);  // the first exchange had no reply
  EXPECT_EQ(s.lost, 0);         // and no reading the robot sent went missing
  EXPECT_EQ(s.rejected, 0);
  EXPECT_EQ(s.out_of_order, 0);
  EXPECT_EQ(l.robot.DrainCommands(), 1);  // the second command arrived too
}

TEST(UdpRobotLink, RejectsOtherPeersAndBadDatagrams) {
  Linked l(0.02);
  ASSERT_TRUE(l.robot.ok());
  rt::Command c;
  rt::SensorReading reading;
  EXPECT_FALSE(l.link.Exchange(c, reading));
  ASSERT_TRUE(l.robot.ReceiveCommand(c));

  // A valid reading from another socket (another port on the same host) is not the robot.
  {
    pr::SensorPacket p;
    pr::Encode(Reading(6), p);
    const sockaddr_in to = l.robot.controller();
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::sendto(fd, p.data(), p.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to),
              static_cast<ssize_t>(p.size()));
    ::close(fd);
  }
  // Then a corrupt one, a short one, a command-type one, and a good one from the robot.
  pr::SensorPacket corrupt;
  pr::Encode(Reading(7), corrupt);
  corrupt[20] ^= 0x5A;
  l.robot.SendRaw(corrupt.data(), corrupt.size());
  l.robot.SendRaw(corrupt.data(), 40);
  pr::CommandPacket command;
  pr::Encode(rt::Command{}, command);
  l.robot.SendRaw(command.data(), command.size());
  std::uint8_t oversize[60] = {};
  pr::SensorPacket good7;
  pr::Encode(Reading(7), good7);
  std::memcpy(oversize, good7.data(), good7.size());
  l.robot.SendRaw(oversize, sizeof oversize);
  l.robot.Send(Reading(8));

  ASSERT_TRUE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, 8u);  // everything before it was rejected
  const rt::UdpLinkStatistics& s = l.link.statistics();
  EXPECT_EQ(s.rejected, 5);
  EXPECT_EQ(s.received, 1);
  EXPECT_EQ(s.out_of_order, 0);

  // Only rejected datagrams: the exchange times out and the reading is left as it was.
  l.robot.SendRaw(corrupt.data(), corrupt.size());
  EXPECT_FALSE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, 8u);
  EXPECT_EQ(s.rejected, 6);
  EXPECT_EQ(s.stale_ticks, 2);
}

TEST(UdpRobotLink, DropsDuplicatesAndOlderReadingsAndHandlesWrapAround) {
  Linked l(0.02);
  ASSERT_TRUE(l.robot.ok());
  rt::Command c;
  rt::SensorReading reading;
  EXPECT_FALSE(l.link.Exchange(c, reading));
  ASSERT_TRUE(l.robot.ReceiveCommand(c));

  l.robot.Send(Reading(10));
  ASSERT_TRUE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, 10u);
  // Duplicate and older: dropped, the newer one after them is taken.
  l.robot.Send(Reading(10));
  l.robot.Send(Reading(9));
  l.robot.Send(Reading(11));
  ASSERT_TRUE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, 11u);
  EXPECT_EQ(l.link.statistics().out_of_order, 2);
  // Only a duplicate: no fresh reading this tick.
  l.robot.Send(Reading(11));
  EXPECT_FALSE(l.link.Exchange(c, reading));
  EXPECT_EQ(l.link.statistics().out_of_order, 3);

  // Serial-number arithmetic: 11 + (2^31 - 1) is newer; then 0xFFFFFFFF; then 0 (wrapped) is
  // newer still; and 0xFFFFFFFF after 0 is older.
  const std::uint32_t far = 11u + 0x7FFFFFFFu;
  l.robot.Send(Reading(far));
  ASSERT_TRUE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, far);
  l.robot.Send(Reading(0xFFFFFFFFu));
  ASSERT_TRUE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, 0xFFFFFFFFu);
  l.robot.Send(Reading(0));
  ASSERT_TRUE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, 0u);
  l.robot.Send(Reading(0xFFFFFFFFu));
  EXPECT_FALSE(l.link.Exchange(c, reading));
  EXPECT_EQ(reading.sequence, 0u);
  EXPECT_EQ(l.link.statistics().out_of_order, 4);
  EXPECT_EQ(l.link.statistics().rejected, 0);
  EXPECT_EQ(l.link.statistics().received, 5);
}

// With no reply the exchange returns false after about the reply timeout: not before it, and
// not much later (loose upper bound: the machine is shared).
TEST(UdpRobotLink, NoReplyTimesOut) {
  FakeRobot robot;
  ASSERT_TRUE(robot.ok());
  rt::UdpRobot link(robot.Url(), 0.03);
  rt::Command c;
  rt::SensorReading reading;
  for (int i = 0; i < 3; ++i) {
    const auto start = Clock::now();
    EXPECT_FALSE(link.Exchange(c, reading));
    const double took = Seconds(start);
    EXPECT_GE(took, 0.029) << i;
    EXPECT_LT(took, 0.5) << i;
  }
  EXPECT_EQ(link.statistics().stale_ticks, 3);
  EXPECT_EQ(link.statistics().sent, 3);
}

TEST(UdpRobotLink, ParsesAddresses) {
  const rt::UdpAddress a = rt::ParseUdpAddress("udp://127.0.0.1:47001", "--robot");
  EXPECT_EQ(a.port, 47001);
  EXPECT_EQ(a.host, INADDR_LOOPBACK);
  const rt::UdpAddress b = rt::ParseUdpAddress("udp://localhost:1", "--robot");
  EXPECT_EQ(b.port, 1);
  EXPECT_EQ(b.host, INADDR_LOOPBACK);
  const rt::UdpAddress c = rt::ParseUdpAddress("udp://10.0.0.2:65535", "--robot");
  EXPECT_EQ(c.port, 65535);
  EXPECT_EQ(c.host, 0x0a000002u);  // 10.0.0.2 in host byte order
  for (const char* bad : {"127.0.0.1:47001", "tcp://127.0.0.1:1", "udp://127.0.0.1", "udp://127.0.0.1:",
                          "udp://127.0.0.1:0", "udp://127.0.0.1:65536", "udp://127.0.0.1:12x", "udp://nohost:1",
                          "udp://:1", "udp://256.0.0.1:1", ""}) {
    try {
      rt::ParseUdpAddress(bad, "--robot");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const brachio::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--robot"), std::string::npos) << e.what();
    }
  }
}

// --- 2. End to end: processes (tests/udp_harness.h) -----------------------------------


// Lock-step, no faults: the same task (3 rungs from the ceiling, 0.6 m config) over UDP gives
// the per-tick log of the in-process simulated robot with the same seed: same rows, phases and
// events, and the sensed and estimated columns within 1e-9.
TEST_F(UdpLink, LockstepMatchesTheInProcessSimulation) {
  for (const std::uint64_t seed : {3u, 11u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const std::string tag = std::to_string(seed);
    const UdpRun udp = RunUdp("", seed, 3, {"--link-timeout", "0.5"}, "udp_" + tag + ".csv");
    ExpectCleanEnd(udp);
    ASSERT_TRUE(udp.ok);
    EXPECT_EQ(udp.summary.value("outcome", ""), "completed") << udp;
    EXPECT_EQ(udp.summary.value("rungs_completed", -1), 3) << udp;
    EXPECT_EQ(udp.summary.value("packets_lost", -1L), 0) << udp;
    EXPECT_EQ(udp.summary.value("packets_rejected", -1L), 0) << udp;

    const Cli sim = RunBrachio(work_, {"run", Ladder(), "--robot", "sim", "--seed", tag, "--rungs", "3", "--json",
                                       "--log", "sim_" + tag + ".csv"});
    ASSERT_TRUE(sim.exit.exited && sim.exit.code == 0) << sim;
    Log s;
    ASSERT_TRUE(ReadLog(work_ / ("sim_" + tag + ".csv"), s));
    ASSERT_EQ(s.rows.size(), udp.log.rows.size()) << "the UDP run took another number of ticks";
    EXPECT_EQ(nlohmann::json::parse(sim.out).value("ticks", -1L), udp.summary.value("ticks", -2L));

    for (const char* name : {"t", "phase", "event", "open_a", "open_b", "closed_a", "closed_b", "fresh"}) {
      const int a = udp.log.Col(name), b = s.Col(name);
      ASSERT_GE(a, 0) << name;
      ASSERT_GE(b, 0) << name;
      long differ = 0;
      for (std::size_t i = 0; i < s.rows.size(); ++i) {
        if (udp.log.Cell(i, a) != s.Cell(i, b) && ++differ <= 3) {
          ADD_FAILURE() << name << " row " << i << ": udp '" << udp.log.Cell(i, a) << "' sim '" << s.Cell(i, b) << "'";
        }
      }
      EXPECT_EQ(differ, 0) << name;
    }
    double max_difference = 0.0;
    for (const char* name : {"voltage", "theta1_est", "theta2_est", "theta1_dot_est", "theta2_dot_est", "gyro_rate",
                             "elbow_counts"}) {
      const int a = udp.log.Col(name), b = s.Col(name);
      ASSERT_GE(a, 0) << name;
      ASSERT_GE(b, 0) << name;
      double worst = 0.0;
      std::size_t worst_row = 0;
      for (std::size_t i = 0; i < s.rows.size(); ++i) {
        const double x = udp.log.Num(i, a), y = s.Num(i, b);
        ASSERT_TRUE(std::isfinite(x) && std::isfinite(y)) << name << " row " << i;
        if (std::abs(x - y) > worst) {
          worst = std::abs(x - y);
          worst_row = i;
        }
      }
      EXPECT_LE(worst, 1e-9) << name << " differs most at row " << worst_row;
      max_difference = std::max(max_difference, worst);
    }
    std::cout << "[measured] seed " << seed << ": " << s.rows.size() << " ticks, max |udp - sim| over the columns "
              << max_difference << "\n";
    RecordProperty("max_difference_seed_" + tag, std::to_string(max_difference));
  }
}

// problems/uneven-ladder.yaml (bars at different heights, 0.5–0.65 m apart): designed, then
// flown over UDP against the emulator in lock-step on 3 seeds; every rung completes, each grasp
// on its bar's point, and the run matches the in-process simulation tick for tick.
TEST_F(UdpLink, UnevenLadderInLockstep) {
  const Cli design = RunBrachio(work_, {"design", std::string(BRACHIO_SOURCE_DIR) + "/problems/uneven-ladder.yaml", "-o",
                                        "uneven.yaml"});
  ASSERT_TRUE(design.exit.exited && design.exit.code == 0) << design;
  const std::string config = (work_ / "uneven.yaml").string();
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const UdpRun udp = RunUdp("", seed, 5, {"--link-timeout", "0.5"}, "uneven.csv", false, 1.5, {}, 0.0, config);
    ExpectCleanEnd(udp);
    ASSERT_TRUE(udp.ok);
    EXPECT_EQ(udp.summary.value("outcome", ""), "completed") << udp;
    EXPECT_EQ(udp.summary.value("rungs_completed", -1), 5) << udp;
    const Cli sim = RunBrachio(work_, {"run", config, "--robot", "sim", "--seed", std::to_string(seed), "--json"});
    ASSERT_TRUE(sim.exit.exited && sim.exit.code == 0) << sim;
    EXPECT_EQ(nlohmann::json::parse(sim.out).value("ticks", -1L), udp.summary.value("ticks", -2L));
    // The target bar at each grasp is the ladder's: bar k + 2 for rung k.
    const int target_y = udp.log.Col("target_y"), event = udp.log.Col("event");
    ASSERT_GE(target_y, 0);
    std::vector<double> grasped_y;
    for (std::size_t i = 0; i < udp.log.rows.size(); ++i) {
      if (udp.log.Cell(i, event) == "grasped") grasped_y.push_back(udp.log.Num(i, target_y));
    }
    const std::vector<double> expected = {0.08, 0.0, -0.1, -0.05, 0.05};
    ASSERT_EQ(grasped_y.size(), expected.size());
    for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_NEAR(grasped_y[k], expected[k], 1e-12) << "rung " << k;
  }
}

// 5 % of the replies dropped: the estimator predicts through the lost ticks; the task completes
// or stops safely, never misses a bar or crashes.
TEST_F(UdpLink, DroppedRepliesCompleteOrStopSafely) {
  for (const std::uint64_t seed : {3u, 8u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const UdpRun r = RunUdp("drop=0.05", seed, 3, {"--link-timeout", "0.01"}, "drop.csv");
    ExpectCleanEnd(r);
    ASSERT_TRUE(r.ok);
    const long lost = r.summary.value("packets_lost", -1L), ticks = r.summary.value("ticks", 0L);
    EXPECT_GT(lost, ticks / 100) << r;  // the faults did happen (~5 %)
    EXPECT_LT(lost, ticks / 10) << r;
    EXPECT_EQ(r.summary.value("packets_rejected", -1L), 0) << r;  // dropped, not damaged
    const int cf = r.log.Col("fresh");
    long unfresh = 0;
    for (std::size_t i = 0; i < r.log.rows.size(); ++i) unfresh += r.log.Cell(i, cf) == "0";
    EXPECT_GT(unfresh, 0) << "the log shows no tick without a fresh reading";
    std::cout << "[measured] drop=0.05 seed " << seed << ": " << r.summary.value("outcome", "") << ", " << lost
              << " of " << ticks << " ticks lost\n";
  }
}

// 5 % of the replies corrupted (one byte): rejected by the CRC and counted in the summary, and
// the task still completes or stops safely.
TEST_F(UdpLink, CorruptRepliesAreRejectedAndCounted) {
  const UdpRun r = RunUdp("corrupt=0.05", 3, 3, {"--link-timeout", "0.01"}, "corrupt.csv");
  ExpectCleanEnd(r);
  ASSERT_TRUE(r.ok);
  const long rejected = r.summary.value("packets_rejected", -1L), ticks = r.summary.value("ticks", 0L);
  EXPECT_GT(rejected, 0) << r;
  EXPECT_GT(rejected, ticks / 100) << r;  // ~5 % of the replies
  EXPECT_LT(rejected, ticks / 10) << r;
  // In lock-step a rejected reply leaves its tick without a reading.
  EXPECT_GE(r.summary.value("packets_lost", -1L), rejected) << r;
  std::cout << "[measured] corrupt=0.05: " << r.summary.value("outcome", "") << ", " << rejected << " rejected of "
            << ticks << " ticks\n";
}

// Duplicated and reordered replies (and some drops and corruption on top): the stale ones are
// dropped and counted, and the task completes or stops safely.
TEST_F(UdpLink, DuplicatedReorderedAndMixedFaultsEndCleanly) {
  const UdpRun dup = RunUdp("dup=0.05,reorder=0.05", 5, 3, {"--link-timeout", "0.01"}, "dup.csv");
  ExpectCleanEnd(dup);
  ASSERT_TRUE(dup.ok);
  EXPECT_GT(dup.summary.value("packets_rejected", -1L), 0) << dup;  // out-of-order ones count here
  const UdpRun mixed =
      RunUdp("drop=0.1,dup=0.05,reorder=0.05,corrupt=0.05", 6, 3, {"--link-timeout", "0.005"}, "mixed.csv");
  ExpectCleanEnd(mixed);
  ASSERT_TRUE(mixed.ok);
  EXPECT_GT(mixed.summary.value("packets_rejected", -1L), 0) << mixed;
  std::cout << "[measured] dup+reorder: " << dup.summary.value("outcome", "") << ", "
            << dup.summary.value("packets_rejected", -1L) << " rejected/out of order; mixed: "
            << mixed.summary.value("outcome", "") << ", " << mixed.summary.value("packets_lost", -1L) << " lost, "
            << mixed.summary.value("packets_rejected", -1L) << " rejected\n";
}

// The tick of the safe stop minus the tick the fault began, checked against the watchdog.
void ExpectStopWithinWatchdog(const UdpRun& r, long onset, const std::string& what) {
  const long stop = r.log.FirstPhase("safe_stop");
  ASSERT_GE(stop, 0) << "the log never enters safe_stop\n" << r;
  ASSERT_GE(onset, 0) << "the log shows no " << what << "\n" << r;
  const int ct = r.log.Col("t");
  const double t_onset = r.log.Num(static_cast<std::size_t>(onset), ct);
  EXPECT_NEAR(t_onset, 1.0, 0.01) << what << " began at t = " << t_onset << " (asked: 1.0 s)";
  const long latency = stop - onset;
  // The watchdog is "more than 0.05 s since the last fresh reading": 24-26 ticks after the
  // fault's first tick; a couple of ticks of slack.
  EXPECT_GE(latency, kWatchdogTicks - 5) << "stopped before the watchdog: another cause?";
  EXPECT_LE(latency, kWatchdogTicks + 2) << what << ": stop " << latency << " ticks after onset";
  std::cout << "[measured] " << what << ": onset t = " << t_onset << " s (tick " << onset << "), safe stop at tick "
            << stop << ": " << latency << " ticks = " << static_cast<double>(latency) * kPeriod << " s\n";
}

// A 50 ms stall of the replies from t = 1.0 s: the watchdog stops the task within its 0.05 s.
TEST_F(UdpLink, StallStopsSafelyWithinTheWatchdog) {
  const UdpRun r = RunUdp("stall=50@1.0", 3, 3, {"--link-timeout", "0.01"}, "stall.csv");
  ExpectCleanEnd(r);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.summary.value("outcome", ""), "safe_stop") << r;
  EXPECT_NE(r.summary.value("reason", "").find("watchdog"), std::string::npos) << r;
  const int cf = r.log.Col("fresh");
  long onset = -1;
  for (std::size_t i = 0; i < r.log.rows.size() && onset < 0; ++i) {
    if (r.log.Cell(i, cf) == "0") onset = static_cast<long>(i);
  }
  ExpectStopWithinWatchdog(r, onset, "stall");
  // Every tick from the onset to the stop went without a reading.
  const long stop = r.log.FirstPhase("safe_stop");
  for (long i = onset; i <= stop && onset >= 0; ++i) EXPECT_EQ(r.log.Cell(static_cast<std::size_t>(i), cf), "0") << i;
}

// Sensor values frozen from t = 1.0 s (fresh sequence numbers, identical values): detected as
// stale; the watchdog stops the task within its 0.05 s.
TEST_F(UdpLink, FrozenSensorsStopSafelyWithinTheWatchdog) {
  const UdpRun r = RunUdp("freeze@1.0", 3, 3, {"--link-timeout", "0.01"}, "freeze.csv");
  ExpectCleanEnd(r);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.summary.value("outcome", ""), "safe_stop") << r;
  EXPECT_NE(r.summary.value("reason", "").find("frozen"), std::string::npos) << r;
  EXPECT_EQ(r.summary.value("packets_lost", -1L), 0) << r;  // the link itself is healthy
  // Onset: the first row of the run of identical (gyro_rate, elbow_counts) ending at the stop.
  const long stop = r.log.FirstPhase("safe_stop");
  ASSERT_GT(stop, 0) << r;
  const int cg = r.log.Col("gyro_rate"), ce = r.log.Col("elbow_counts");
  const auto same = [&](long i) {
    return r.log.Cell(static_cast<std::size_t>(i), cg) == r.log.Cell(static_cast<std::size_t>(stop), cg) &&
           r.log.Cell(static_cast<std::size_t>(i), ce) == r.log.Cell(static_cast<std::size_t>(stop), ce);
  };
  long onset = stop;
  while (onset > 0 && same(onset - 1)) --onset;
  ExpectStopWithinWatchdog(r, onset, "freeze");
}

// A NaN gyro rate from t = 1.0 s: the estimate is not finite, a safe stop within one tick, and
// the command on that tick is a finite zero.
TEST_F(UdpLink, NanSensorStopsSafelyWithinOneTick) {
  const UdpRun r = RunUdp("nan@1.0", 3, 3, {"--link-timeout", "0.01"}, "nan.csv");
  ExpectCleanEnd(r);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.summary.value("outcome", ""), "safe_stop") << r;
  EXPECT_NE(r.summary.value("reason", "").find("finite"), std::string::npos) << r;
  const int cg = r.log.Col("gyro_rate"), cv = r.log.Col("voltage"), ct = r.log.Col("t");
  long onset = -1;
  for (std::size_t i = 0; i < r.log.rows.size() && onset < 0; ++i) {
    if (r.log.Cell(i, cg).empty()) onset = static_cast<long>(i);  // a NaN reading is logged as an empty cell
  }
  const long stop = r.log.FirstPhase("safe_stop");
  ASSERT_GE(onset, 0) << "no NaN gyro rate in the log\n" << r;
  ASSERT_GE(stop, 0) << r;
  EXPECT_NEAR(r.log.Num(static_cast<std::size_t>(onset), ct), 1.0, 0.01);
  EXPECT_GE(stop, onset);
  EXPECT_LE(stop - onset, 1) << "NaN at tick " << onset << ", stop at tick " << stop;
  EXPECT_EQ(r.log.Num(static_cast<std::size_t>(stop), cv), 0.0);
  std::cout << "[measured] nan: first NaN reading at tick " << onset << ", safe stop at tick " << stop << " ("
            << stop - onset << " ticks)\n";
}

// Real time: the emulator on its own clock, `brachio run --realtime`, 1 rung. Only a clean end
// is asserted (completed or safe stop, sane commands), not timing: the machine is shared.
TEST_F(UdpLink, RealTimeOneRungEndsCleanly) {
  const UdpRun r = RunUdp("", 3, 1, {"--realtime"}, "realtime.csv", /*realtime=*/true,
                          /*idle_exit=*/1.0);
  ExpectCleanEnd(r);
  ASSERT_TRUE(r.ok);
  std::cout << "[measured] real time, 1 rung: " << r.summary.value("outcome", "") << " ("
            << r.summary.value("reason", "") << "), " << r.summary.value("ticks", 0L) << " ticks, "
            << r.summary.value("packets_lost", -1L) << " lost, " << r.summary.value("overruns", -1L)
            << " overruns, jitter p99 " << r.summary.value("jitter_p99_us", -1.0) << " us, wall "
            << r.summary.value("wall_seconds", -1.0) << " s; " << r.summary.value("scheduling", "") << "\n";
}

// A bad --faults spec is bad input for the emulator: exit 2 with an error naming --faults, fast.
TEST_F(UdpLink, EmulatorRejectsABadFaultSpec) {
  const int port = FreeUdpPort();
  ASSERT_GT(port, 0);
  const pid_t pid = Spawn({BRACHIO_EMULATOR, "--listen", "udp://127.0.0.1:" + std::to_string(port), "--config",
                           Ladder(), "--lockstep", "--idle-exit", "1", "--faults", "drop=2"},
                          work_, work_ / "bad.out", work_ / "bad.err");
  ASSERT_GT(pid, 0);
  const Exit e = Reap(pid, 10.0);
  EXPECT_TRUE(e.exited) << e;
  EXPECT_EQ(e.code, 2) << e;
  const std::string err = ReadText(work_ / "bad.err");
  EXPECT_EQ(err.rfind("error: --faults", 0), 0u) << err;
}

}  // namespace
