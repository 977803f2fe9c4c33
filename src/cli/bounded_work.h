#pragma once
// What the commands whose cost grows with a flag (verify, map, study) say while they work: the
// estimate of the time left, measured on their first items, and how a stopped run ends.

#include <functional>
#include <ostream>
#include <string>

#include "brachio/study/distributed.h"

namespace brachio::cli {

/// What a command's work items are called: "sample" / "samples".
struct ItemNoun {
  const char* one;
  const char* many;
};

/// `seconds` as a person reads a duration: "40 s", "12 min", "2.1 h", "3.5 days".
std::string HumanDuration(double seconds);

/// The estimate line: "verify: 10000000 samples; about 2.1 h to go on 2 threads at 0.77 ms per
/// sample (from the first 64)" (the resumed items and the ranks said when there are any).
std::string EstimateLine(const std::string& command, ItemNoun noun, const study::WorkEstimate& e);
/// The least time left, s, that PrintEstimate states: a shorter run says nothing.
inline constexpr double kEstimateAbove = 5.0;
/// EstimateLine on stderr (never stdout, which may carry --json), on a line of its own, when at
/// least kEstimateAbove seconds are left.
void PrintEstimate(const std::string& command, ItemNoun noun, const study::WorkEstimate& e);

/// The line a stopped run ends with: "stopped by SIGTERM: 1234 of 10000 samples stored in r.txt;
/// run the same command again to resume" (`results` "" when the command keeps none).
std::string StoppedLine(ItemNoun noun, const study::WorkEnd& end, long total, const std::string& results);
/// StoppedLine on stderr, on a line of its own.
void PrintStopped(ItemNoun noun, const study::WorkEnd& end, long total, const std::string& results);

/// Writes the output `path` as `work` streams into it, by the output policy (io/atomic_file.h):
/// moved into place when `work` returns true; when it returns false (a stopped run) or throws,
/// removed and the target left as it was (a device or FIFO keeps what it was sent).
void StreamOutput(const std::string& path, const std::function<bool(std::ostream&)>& work);

}  // namespace brachio::cli
