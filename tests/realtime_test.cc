// The real-time helpers: deadline sleep, jitter summary, and the scheduling setup's lifetime
// (the CPU idle-state request is held exactly as long as the setup lives, once).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "brachio/runtime/realtime.h"

namespace {

namespace fs = std::filesystem;
using brachio::runtime::MonotonicNow;
using brachio::runtime::PrepareRealtime;
using brachio::runtime::RealtimeOptions;
using brachio::runtime::RealtimeSetup;

// Open descriptors of this process on /dev/cpu_dma_latency.
int LatencyRequestsHeld() {
  int n = 0;
  for (const auto& entry : fs::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    if (fs::read_symlink(entry.path(), ec) == "/dev/cpu_dma_latency") ++n;
  }
  return n;
}

TEST(Realtime, SleepUntilNeverWakesEarly) {
  for (const double spin : {0.0, 3e-4}) {
    for (int k = 0; k < 20; ++k) {
      const double deadline = MonotonicNow() + 1e-3;
      const double late = brachio::runtime::SleepUntil(deadline, spin);
      EXPECT_GE(late, 0.0);
      EXPECT_GE(MonotonicNow(), deadline);
    }
  }
  // A deadline already past returns at once, with how late it is.
  const double past = MonotonicNow() - 0.5;
  EXPECT_GE(brachio::runtime::SleepUntil(past, 3e-4), 0.5);
}

TEST(Realtime, JitterSummaryPercentiles) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(static_cast<double>(i));
  const auto j = brachio::runtime::SummarizeJitter(v);
  EXPECT_EQ(j.p50_us, 50.0);  // the element at floor(0.5 * 99)
  EXPECT_EQ(j.p99_us, 99.0);
  EXPECT_EQ(j.max_us, 100.0);
  const auto none = brachio::runtime::SummarizeJitter({});
  EXPECT_EQ(none.max_us, 0.0);
}

// Where the request is permitted (root), one descriptor is open while a setup holds it, a move
// hands it over without closing or duplicating it, and destroying the holder withdraws it. Where
// it is not, the setup says so and holds nothing. Asked not to, it holds nothing either way.
TEST(Realtime, TheIdleStateRequestLivesExactlyAsLongAsItsSetup) {
  RealtimeOptions options;
  options.fifo = false;  // the thread's scheduling is not what this test is about
  const int before = LatencyRequestsHeld();
  {
    RealtimeSetup setup = PrepareRealtime(options);
    if (!setup.cpus_awake) {
      EXPECT_NE(setup.note.find("not permitted"), std::string::npos) << setup.note;
      EXPECT_EQ(LatencyRequestsHeld(), before);
      GTEST_SKIP() << "holding the CPU idle states off is not permitted here: " << setup.note;
    }
    EXPECT_NE(setup.note.find("CPU idle states held off"), std::string::npos) << setup.note;
    EXPECT_EQ(LatencyRequestsHeld(), before + 1);
    RealtimeSetup moved(std::move(setup));
    EXPECT_TRUE(moved.cpus_awake);
    EXPECT_EQ(LatencyRequestsHeld(), before + 1);
    RealtimeSetup assigned;
    assigned = std::move(moved);
    EXPECT_EQ(LatencyRequestsHeld(), before + 1);
  }
  EXPECT_EQ(LatencyRequestsHeld(), before);
  options.keep_cpus_awake = false;
  const RealtimeSetup idle = PrepareRealtime(options);
  EXPECT_FALSE(idle.cpus_awake);
  EXPECT_EQ(LatencyRequestsHeld(), before);
  EXPECT_NE(idle.note.find("CPU idle states allowed"), std::string::npos) << idle.note;
}

}  // namespace
