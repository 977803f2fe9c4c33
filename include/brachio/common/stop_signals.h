#pragma once
/// @file Stop signals: SIGINT, SIGTERM and SIGHUP as a request to stop safely.
///
/// Ctrl-C (SIGINT), a service manager (SIGTERM) and a dropped terminal or ssh session (SIGHUP)
/// all mean "stop now, cleanly": a long command holds a StopOnSignals while it works, polls
/// `flag()` (or `signal()`) at its safe points and, once set, stops the way it stops for any
/// other reason (a robot's disable command, results flushed, a manifest completed), saying which
/// signal in its record (StopSignalName). The handler only stores the signal's number into one
/// lock-free atomic; the dispositions in force before are restored when the guard ends.
///
///   brachio::StopOnSignals stop;  // SIGINT, SIGTERM, SIGHUP now set stop.flag()
///   while (work_left && stop.signal() == 0) { ... }
///   if (stop.signal() != 0) record(StopSignalName(stop.signal()));
///
/// One guard at a time (a second one while the first lives throws std::logic_error). A second
/// signal while stopping changes nothing: the first one's number is kept.

#include <atomic>

namespace brachio {

class StopOnSignals {
 public:
  /// Installs the handlers (sigaction, SA_RESTART) and clears the flag.
  StopOnSignals();
  /// Restores the dispositions that were in force before.
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

  /// 0 until SIGINT, SIGTERM or SIGHUP arrives, then that signal's number.
  const std::atomic<int>& flag() const noexcept;
  /// flag()'s value: 0 (no stop asked) or the signal's number.
  int signal() const noexcept { return flag().load(); }
  /// A stop was asked.
  bool stopped() const noexcept { return signal() != 0; }
};

/// "SIGINT", "SIGTERM", "SIGHUP", or "another signal" for another number (a static string, safe to
/// keep; "" for 0).
const char* StopSignalName(int signal) noexcept;

/// The reason a stop by `signal` is recorded with: "interrupted by SIGTERM" and the like (a
/// static string; "interrupted by the operator" for 0 or another number).
const char* StopSignalReason(int signal) noexcept;

}  // namespace brachio
