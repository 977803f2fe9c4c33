#include "bounded_work.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "brachio/common/stop_signals.h"
#include "brachio/io/atomic_file.h"

namespace brachio::cli {
namespace {

// A line on stderr, over a progress bar DrawProgress may have left on a terminal.
void PrintLine(const std::string& line) {
  static const bool tty = ::isatty(STDERR_FILENO) != 0;
  std::fprintf(stderr, tty ? "\r%-78s\n" : "%s\n", line.c_str());
  std::fflush(stderr);
}

// The output of a run that stopped before its end: not moved into place.
struct Unfinished {};

}  // namespace

std::string HumanDuration(double seconds) {
  if (!(seconds >= 0.0)) seconds = 0.0;
  if (seconds < 90.0) return fmt::format("{:.0f} s", std::max(1.0, seconds));
  if (seconds < 90.0 * 60.0) return fmt::format("{:.0f} min", seconds / 60.0);
  if (seconds < 48.0 * 3600.0) return fmt::format("{:.1f} h", seconds / 3600.0);
  return fmt::format("{:.1f} days", seconds / 86400.0);
}

std::string EstimateLine(const std::string& command, ItemNoun noun, const study::WorkEstimate& e) {
  const std::string resumed = e.resumed > 0 ? fmt::format(" ({} resumed)", e.resumed) : "";
  const std::string ranks = e.ranks > 1 ? fmt::format(" x {} ranks", e.ranks) : "";
  const double per_item = e.SecondsPerItem();
  const std::string rate =
      per_item >= 1.0 ? fmt::format("{:.2g} s", per_item) : fmt::format("{:.2g} ms", 1e3 * per_item);
  return fmt::format("{}: {} {}{}; about {} to go on {} thread{}{} at {} per {} (from the first {})", command, e.total,
                     noun.many, resumed, HumanDuration(e.SecondsLeft()), e.threads, e.threads == 1 ? "" : "s", ranks,
                     rate, noun.one, e.measured);
}

void PrintEstimate(const std::string& command, ItemNoun noun, const study::WorkEstimate& e) {
  if (e.SecondsLeft() >= kEstimateAbove) PrintLine(EstimateLine(command, noun, e));
}

std::string StoppedLine(ItemNoun noun, const study::WorkEnd& end, long total, const std::string& results) {
  const char* signal = StopSignalName(end.stopped_by);
  if (results.empty()) {
    return fmt::format("stopped by {}: {} of {} {} run, none kept (no results file); give --results FILE to make a "
                       "run resumable",
                       signal, end.done(), total, noun.many);
  }
  return fmt::format("stopped by {}: {} of {} {} stored in {}; run the same command again to resume", signal,
                     end.done(), total, noun.many, results);
}

void PrintStopped(ItemNoun noun, const study::WorkEnd& end, long total, const std::string& results) {
  PrintLine(StoppedLine(noun, end, total, results));
}

void StreamOutput(const std::string& path, const std::function<bool(std::ostream&)>& work) {
  try {
    io::WriteFileAtomically(path, [&](std::ostream& out) {
      if (!work(out)) throw Unfinished{};
    });
  } catch (const Unfinished&) {
    // the temporary is removed, the target untouched
  }
}

}  // namespace brachio::cli
