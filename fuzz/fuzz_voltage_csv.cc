// Fuzz target: the open-loop voltage table (control::TableVoltage::FromCsv, `--voltage x.csv`).
// The input is written to an in-memory file. An accepted table gives a finite voltage at every
// time, and its breakpoints increase strictly and are at most as many as its rows.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "brachio/control/voltage_source.h"
#include "fuzz_util.h"

namespace {

using namespace brachio;

double Probe(const control::TableVoltage& table, double t) {
  const double v = table.Voltage(t, control::State::Zero(), control::Vector2::Zero());
  fuzz::Require(std::isfinite(v), "an accepted voltage table gives a finite voltage",
                "v(" + std::to_string(t) + ") = " + std::to_string(v));
  return v;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::InputFile file;
  const std::string& path = file.Write(data, size);
  std::unique_ptr<control::TableVoltage> table;
  if (!fuzz::ParsesOrRefuses([&] { table = control::TableVoltage::FromCsv(path); }, "TableVoltage::FromCsv")) {
    return 0;
  }
  fuzz::Require(table != nullptr, "FromCsv returns a table");
  fuzz::MustNotThrow([&] { (void)table->Describe(); }, "Describe of an accepted voltage table");

  // Walk the breakpoints from before the first: each later than the last, the voltage finite at
  // each, just before each, between two, and after the end. A table has at most one row per line.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::size_t most = size / 2 + 1;
  double t = -std::numeric_limits<double>::max();
  Probe(*table, -kInf);
  Probe(*table, t);
  std::size_t count = 0;
  for (double next = table->NextBreakpoint(t); next != kInf; next = table->NextBreakpoint(t)) {
    fuzz::Require(next > t, "breakpoints increase strictly");
    fuzz::Require(++count <= most, "no more breakpoints than rows");
    Probe(*table, next);
    Probe(*table, t / 2 + next / 2);
    Probe(*table, t / 4 + next / 4 * 3);
    Probe(*table, std::nextafter(next, -kInf));
    t = next;
  }
  Probe(*table, kInf);
  Probe(*table, std::numeric_limits<double>::max());
  return 0;
}
