// Fuzz target: motion logs for identification (ident::ReadMotionLog, recognising a run log or a
// trajectory by its header) and column maps (ident::ReadColumnMap), both from the same bytes.
// An accepted log has at least 20 samples, strictly increasing finite times, every column as
// long as the times, and non-empty segments of at least 20 samples inside it; a window over its
// whole span keeps all of it.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "brachio/ident/motion_log.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace brachio;
  static fuzz::InputFile file;
  const std::string& path = file.Write(data, size);

  ident::ColumnMap map;
  if (fuzz::ParsesOrRefuses([&] { map = ident::ReadColumnMap(path); }, "ReadColumnMap")) {
    fuzz::Require(map.time.present() && map.theta1.present() && map.theta2.present() && map.input.present(),
                  "an accepted column map names time, theta1, theta2 and input");
    fuzz::Require(map.theta1.sign == 1.0 || map.theta1.sign == -1.0, "a sign is +1 or -1");
    fuzz::RequireFinite(map.theta1.offset, "theta1 offset");
  }

  ident::MotionLog log;
  if (!fuzz::ParsesOrRefuses([&] { log = ident::ReadMotionLog(path, nullptr); }, "ReadMotionLog")) return 0;
  const std::size_t n = log.size();
  fuzz::Require(n >= 20, "an accepted log has at least 20 samples");
  fuzz::Require(log.theta1.size() == n && log.theta2.size() == n && log.theta1_dot.size() == n &&
                    log.theta2_dot.size() == n && log.input.size() == n,
                "every column is as long as the times");
  for (std::size_t i = 0; i < n; ++i) {
    fuzz::RequireFinite(log.t[i], "t");
    fuzz::Require(!std::isnan(log.theta1[i]) && !std::isnan(log.theta2[i]) && !std::isnan(log.input[i]),
                  "required values are not nan");
    if (i) fuzz::Require(log.t[i] > log.t[i - 1], "times increase strictly");
  }
  fuzz::Require(!log.segments.empty(), "an accepted log has a segment");
  for (const auto& [a, b] : log.segments) {
    fuzz::Require(a < b && b <= n && b - a >= 20, "a segment lies inside the log and has at least 20 samples");
  }
  ident::MotionLog whole;
  fuzz::MustNotThrow([&] { whole = ident::Window(log, log.t.front(), log.t.back()); }, "Window over the whole log");
  fuzz::Require(whole.size() == n && whole.segments == log.segments, "a window over the whole log keeps it");
  return 0;
}
