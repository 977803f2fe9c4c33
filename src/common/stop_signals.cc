#include "brachio/common/stop_signals.h"

#include <signal.h>

#include <stdexcept>

namespace brachio {
namespace {

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};
constexpr int kCount = sizeof kStopSignals / sizeof kStopSignals[0];

static_assert(std::atomic<int>::is_always_lock_free, "a signal handler may only touch a lock-free atomic");
std::atomic<int> g_stop_signal{0};
std::atomic<bool> g_installed{false};
struct sigaction g_previous[kCount];

// The first stop signal's number is kept: a second one while stopping changes nothing.
extern "C" void OnStopSignal(int signal) {
  int expected = 0;
  g_stop_signal.compare_exchange_strong(expected, signal);
}

}  // namespace

StopOnSignals::StopOnSignals() {
  if (g_installed.exchange(true)) throw std::logic_error("StopOnSignals: one guard at a time");
  g_stop_signal.store(0);
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (int i = 0; i < kCount; ++i) sigaction(kStopSignals[i], &action, &g_previous[i]);
}

StopOnSignals::~StopOnSignals() {
  for (int i = 0; i < kCount; ++i) sigaction(kStopSignals[i], &g_previous[i], nullptr);
  g_installed.store(false);
}

const std::atomic<int>& StopOnSignals::flag() const noexcept { return g_stop_signal; }

const char* StopSignalName(int signal) noexcept {
  switch (signal) {
    case 0:
      return "";
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "another signal";
  }
}

const char* StopSignalReason(int signal) noexcept {
  switch (signal) {
    case SIGINT:
      return "interrupted by SIGINT (Ctrl-C)";
    case SIGTERM:
      return "interrupted by SIGTERM";
    case SIGHUP:
      return "interrupted by SIGHUP (the terminal or session closed)";
    default:
      return "interrupted by the operator";
  }
}

}  // namespace brachio
