#include "brachio/control/voltage_source.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <limits>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "brachio/io/read_file.h"

namespace brachio::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool ParseDouble(const std::string& text, double& out) {
  const char* first = text.data();
  const char* last = first + text.size();
  while (first < last && *first == ' ') ++first;
  while (last > first && (last[-1] == ' ' || last[-1] == '\r')) --last;
  const auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last && ptr != first && std::isfinite(out);
}

// `text` as a flag's quantity of `unit` (a bare number in that unit, or with a unit of its
// dimension: "500mV"); false when it is no number. A unit of another dimension throws
// InputError(flag) saying so.
bool ParseFlagQuantity(const std::string& text, Unit unit, const std::string& flag, double& out) {
  try {
    out = ParseQuantity(text, unit, flag, "", BareNumber::kAllowed);
    return true;
  } catch (const InputError& e) {
    if (e.message().rfind("unit '", 0) == 0) throw;
    return false;
  }
}

}  // namespace

double VoltageSource::NextBreakpoint(double) const noexcept { return kInf; }

std::string ZeroVoltage::Describe() const { return "zero voltage"; }
std::string StepVoltage::Describe() const { return fmt::format("step: {} V", volts_); }

double SineVoltage::Voltage(double t, const State&, const Vector2&) const noexcept {
  return amplitude_ * std::sin(2.0 * M_PI * frequency_ * t);
}
double SineVoltage::NextBreakpoint(double t) const noexcept {
  if (!(std::abs(frequency_) > 0.0)) return std::numeric_limits<double>::infinity();
  const double quarter = 0.25 / std::abs(frequency_);
  double next = (std::floor(t / quarter) + 1.0) * quarter;
  if (next <= t) next += quarter;
  return next;
}

std::string SineVoltage::Describe() const {
  return fmt::format("sine: {} V, {} Hz", amplitude_, frequency_);
}

TableVoltage::TableVoltage(std::vector<double> times, std::vector<double> volts, std::string source)
    : times_(std::move(times)), volts_(std::move(volts)), source_(std::move(source)) {
  if (times_.empty() || times_.size() != volts_.size()) {
    throw InputError(source_, "", "a voltage table needs at least one row of t,voltage");
  }
  for (std::size_t i = 0; i < times_.size(); ++i) {
    if (!std::isfinite(times_[i]) || std::abs(times_[i]) > 1e6 || !(std::abs(volts_[i]) <= model::kMaxVoltage)) {
      throw InputError(source_, fmt::format("row {}", i + 1),
                       fmt::format("t = {} s, v = {} V is implausible (expected |t| <= 1e6 s, |v| <= {} V)",
                                   FormatNumber(times_[i]), FormatNumber(volts_[i]), FormatNumber(model::kMaxVoltage)));
    }
    if (i > 0 && !(times_[i] > times_[i - 1])) {
      throw InputError(source_, fmt::format("row {}", i + 1),
                       fmt::format("times must increase strictly (t = {} s after {} s)",
                                   FormatNumber(times_[i]), FormatNumber(times_[i - 1])));
    }
  }
}

std::unique_ptr<TableVoltage> TableVoltage::FromCsv(const std::string& path) {
  std::istringstream in(io::ReadRegularFile(path, "voltage table"));
  std::string line;
  std::vector<double> times, volts;
  int line_number = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (!header_seen) {
      header_seen = true;
      double probe = 0.0;
      if (comma == std::string::npos || !ParseDouble(line.substr(0, comma), probe)) continue;  // header
    }
    double t = 0.0, v = 0.0;
    if (comma == std::string::npos || !ParseDouble(line.substr(0, comma), t) ||
        !ParseDouble(line.substr(comma + 1), v)) {
      throw InputError(path, fmt::format("line {}", line_number),
                       fmt::format("expected 't,voltage' (two numbers, s and V), got '{}'", line));
    }
    times.push_back(t);
    volts.push_back(v);
  }
  return std::make_unique<TableVoltage>(std::move(times), std::move(volts), path);
}

double TableVoltage::Voltage(double t, const State&, const Vector2&) const noexcept {
  if (t <= times_.front()) return volts_.front();
  if (t >= times_.back()) return volts_.back();
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - times_.begin());
  // Rows are within the plausible bounds (|t| <= 1e6 s), so the span cannot overflow.
  const double w = (t - times_[i - 1]) / (times_[i] - times_[i - 1]);
  return (1.0 - w) * volts_[i - 1] + w * volts_[i];
}

double TableVoltage::NextBreakpoint(double t) const noexcept {
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  return it == times_.end() ? kInf : *it;
}

std::string TableVoltage::Describe() const {
  return fmt::format("voltage table {} ({} rows, {} to {} s)", source_, times_.size(),
                     times_.front(), times_.back());
}

std::string LawVoltage::Describe() const { return law_->Describe(); }

PulseThen::PulseThen(double volts, double duration, std::shared_ptr<const VoltageSource> after)
    : volts_(volts), duration_(duration), after_(std::move(after)) {}

double PulseThen::NextBreakpoint(double t) const noexcept {
  return t < duration_ ? duration_ : after_->NextBreakpoint(t);
}

std::string PulseThen::Describe() const {
  return fmt::format("kick {} V for {} s, then {}", volts_, duration_, after_->Describe());
}

std::unique_ptr<VoltageSource> ParseVoltageSpec(const std::string& spec, const std::string& flag) {
  if (spec == "zero") return std::make_unique<ZeroVoltage>();
  // Plausible inputs only: |V| ≤ 1000 V, 0 < f ≤ 10 kHz (larger is a typo, and would only fill
  // the results with meaningless or non-finite numbers).
  const auto plausible_volts = [&](double v) {
    if (std::abs(v) > model::kMaxVoltage) {
      throw InputError(flag, "", fmt::format("'{}': {} V is implausible (expected |V| <= {} V)", spec, FormatNumber(v),
                                             FormatNumber(model::kMaxVoltage)));
    }
  };
  if (spec.rfind("step:", 0) == 0) {
    double v = 0.0;
    if (!ParseFlagQuantity(spec.substr(5), Unit::kVolt, flag, v)) {
      throw InputError(flag, "", fmt::format("'{}': expected step:V with V in volts", spec));
    }
    plausible_volts(v);
    return std::make_unique<StepVoltage>(v);
  }
  if (spec.rfind("sin:", 0) == 0) {
    const std::string rest = spec.substr(4);
    const auto comma = rest.find(',');
    double amplitude = 0.0, hz = 0.0;
    if (comma == std::string::npos || !ParseFlagQuantity(rest.substr(0, comma), Unit::kVolt, flag, amplitude) ||
        !ParseFlagQuantity(rest.substr(comma + 1), Unit::kHertz, flag, hz) || !(hz > 0.0 && hz <= 1e4)) {
      throw InputError(flag, "",
                       fmt::format("'{}': expected sin:V,HZ (amplitude in volts, frequency in (0, 10000] Hz)", spec));
    }
    plausible_volts(amplitude);
    return std::make_unique<SineVoltage>(amplitude, hz);
  }
  if (spec.size() > 4 && spec.compare(spec.size() - 4, 4, ".csv") == 0) return TableVoltage::FromCsv(spec);
  throw InputError(flag, "",
                   fmt::format("'{}': expected zero, step:V, sin:V,HZ or a .csv voltage table", spec));
}

}  // namespace brachio::control
