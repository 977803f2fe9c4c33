// Stop signals (common/stop_signals.h): SIGINT, SIGTERM and SIGHUP set the guard's flag to the
// signal's number instead of ending the process, the first signal is kept, the dispositions in
// force before are restored when the guard ends, and one guard at a time.
#include <gtest/gtest.h>
#include <signal.h>

#include <stdexcept>

#include "brachio/common/stop_signals.h"

namespace {

volatile sig_atomic_t g_own_handler_calls = 0;
extern "C" void OwnHandler(int) { g_own_handler_calls = g_own_handler_calls + 1; }

TEST(StopOnSignals, EachStopSignalSetsTheFlagToItsNumber) {
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) {
    brachio::StopOnSignals stop;
    EXPECT_EQ(stop.signal(), 0);
    EXPECT_FALSE(stop.stopped());
    ASSERT_EQ(::raise(s), 0);  // the process lives on: the handler only sets the flag
    EXPECT_EQ(stop.flag().load(), s);
    EXPECT_EQ(stop.signal(), s);
    EXPECT_TRUE(stop.stopped());
  }
}

TEST(StopOnSignals, TheFirstSignalIsKept) {
  brachio::StopOnSignals stop;
  ASSERT_EQ(::raise(SIGHUP), 0);
  ASSERT_EQ(::raise(SIGTERM), 0);
  EXPECT_EQ(stop.signal(), SIGHUP);
}

TEST(StopOnSignals, TheDispositionsBeforeAreRestored) {
  struct sigaction own {}, before {};
  own.sa_handler = OwnHandler;
  sigemptyset(&own.sa_mask);
  ASSERT_EQ(sigaction(SIGTERM, &own, &before), 0);
  {
    brachio::StopOnSignals stop;
    ASSERT_EQ(::raise(SIGTERM), 0);
    EXPECT_EQ(g_own_handler_calls, 0);  // the guard's handler, not ours
  }
  ASSERT_EQ(::raise(SIGTERM), 0);
  EXPECT_EQ(g_own_handler_calls, 1);  // ours again
  ASSERT_EQ(sigaction(SIGTERM, &before, nullptr), 0);
}

TEST(StopOnSignals, OneGuardAtATime) {
  brachio::StopOnSignals stop;
  EXPECT_THROW(brachio::StopOnSignals second, std::logic_error);
  ASSERT_EQ(::raise(SIGINT), 0);  // the first guard still holds
  EXPECT_EQ(stop.signal(), SIGINT);
}

TEST(StopOnSignals, NamesAndReasons) {
  EXPECT_STREQ(brachio::StopSignalName(SIGTERM), "SIGTERM");
  EXPECT_STREQ(brachio::StopSignalName(SIGHUP), "SIGHUP");
  EXPECT_STREQ(brachio::StopSignalName(SIGINT), "SIGINT");
  EXPECT_STREQ(brachio::StopSignalName(0), "");
  EXPECT_STREQ(brachio::StopSignalReason(SIGTERM), "interrupted by SIGTERM");
  EXPECT_STREQ(brachio::StopSignalReason(0), "interrupted by the operator");
}

}  // namespace
