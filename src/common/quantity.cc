#include "brachio/common/quantity.h"

#include "brachio/common/fields.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <string>

#include "brachio/common/error.h"

namespace brachio {
namespace {

constexpr double kDegree = M_PI / 180.0;

// Normalises a unit spelling: drops spaces, maps '·' and ' ' products to '*', '²' to '^2'.
std::string Normalise(std::string_view unit) {
  std::string out;
  for (std::size_t i = 0; i < unit.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(unit[i]);
    if (c == ' ' || c == '\t') {
      if (!out.empty() && out.back() != '*' && out.back() != '/' && i + 1 < unit.size() &&
          unit[i + 1] != ' ' && unit[i + 1] != '*' && unit[i + 1] != '/')
        out += '*';
      continue;
    }
    if (c == 0xC2 && i + 1 < unit.size() && static_cast<unsigned char>(unit[i + 1]) == 0xB7) {
      out += '*';  // U+00B7 middle dot
      ++i;
      continue;
    }
    if (c == 0xC2 && i + 1 < unit.size() && static_cast<unsigned char>(unit[i + 1]) == 0xB2) {
      out += "^2";  // U+00B2 superscript two
      ++i;
      continue;
    }
    out += static_cast<char>(c);
  }
  return out;
}

// Returns the factor to SI for a spelling accepted for `unit`, or 0 when not accepted.
double Factor(Unit unit, const std::string& spelled) {
  switch (unit) {
    case Unit::kKilogram: return spelled == "kg" ? 1.0 : 0.0;
    case Unit::kKilogramMeter2: return spelled == "kg*m^2" ? 1.0 : 0.0;
    case Unit::kMeter: return spelled == "m" ? 1.0 : 0.0;
    case Unit::kNewtonMeterSecond:
      return (spelled == "N*m*s/rad" || spelled == "N*m*s") ? 1.0 : 0.0;
    case Unit::kNewtonMeter: return spelled == "N*m" ? 1.0 : 0.0;
    case Unit::kNewtonMeterPerVolt: return spelled == "N*m/V" ? 1.0 : 0.0;
    case Unit::kMeterPerSecond2: return spelled == "m/s^2" ? 1.0 : 0.0;
    case Unit::kVolt: return spelled == "V" ? 1.0 : 0.0;
    case Unit::kRadian: return spelled == "rad" ? 1.0 : spelled == "deg" ? kDegree : 0.0;
    case Unit::kRadianPerSecond:
      return spelled == "rad/s" ? 1.0 : spelled == "deg/s" ? kDegree : 0.0;
    case Unit::kSecond: return spelled == "s" ? 1.0 : 0.0;
    case Unit::kHertz: return spelled == "Hz" ? 1.0 : 0.0;
    case Unit::kSecondPerRadian2: return spelled == "s/rad^2" ? 1.0 : 0.0;
    case Unit::kDimensionless: return spelled.empty() ? 1.0 : 0.0;
  }
  return 0.0;
}

}  // namespace

std::string_view UnitName(Unit unit) noexcept {
  switch (unit) {
    case Unit::kKilogram: return "kg";
    case Unit::kKilogramMeter2: return "kg*m^2";
    case Unit::kMeter: return "m";
    case Unit::kNewtonMeterSecond: return "N*m*s/rad";
    case Unit::kNewtonMeter: return "N*m";
    case Unit::kNewtonMeterPerVolt: return "N*m/V";
    case Unit::kMeterPerSecond2: return "m/s^2";
    case Unit::kVolt: return "V";
    case Unit::kRadian: return "rad";
    case Unit::kRadianPerSecond: return "rad/s";
    case Unit::kSecond: return "s";
    case Unit::kHertz: return "Hz";
    case Unit::kSecondPerRadian2: return "s/rad^2";
    case Unit::kDimensionless: return "";
  }
  return "";
}

double ParseFraction(std::string_view text, const std::string& source, const std::string& field) {
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  const bool percent = !text.empty() && text.back() == '%';
  if (percent) text.remove_suffix(1);
  return ParseQuantity(text, Unit::kDimensionless, source, field) * (percent ? 0.01 : 1.0);
}

double ParseQuantity(std::string_view text, Unit unit, const std::string& source,
                     const std::string& field) {
  const std::string expected =
      unit == Unit::kDimensionless ? std::string("a number")
                                   : fmt::format("a number with unit '{}'", UnitName(unit));
  std::size_t begin = 0;
  while (begin < text.size() && (text[begin] == ' ' || text[begin] == '\t')) ++begin;
  double value = 0.0;
  const char* first = text.data() + begin;
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || ptr == first) {
    throw InputError(source, field,
                     fmt::format("'{}' is not a quantity (expected {})", text, expected));
  }
  const std::string spelled = Normalise(std::string_view(ptr, static_cast<std::size_t>(last - ptr)));
  const double factor = Factor(unit, spelled);
  if (factor == 0.0) {
    if (spelled.empty()) {
      throw InputError(source, field,
                       fmt::format("'{}' has no unit (expected {})", text, expected));
    }
    throw InputError(source, field,
                     fmt::format("unit '{}' is wrong (expected {})", spelled, expected));
  }
  if (!std::isfinite(value)) {
    throw InputError(source, field, fmt::format("'{}' is not finite", text));
  }
  return value * factor;
}

std::string FormatQuantity(double value, Unit unit) {
  if (unit == Unit::kDimensionless) return fmt::format("{}", value);
  return fmt::format("{} {}", value, UnitName(unit));
}

}  // namespace brachio

namespace brachio {

namespace {

// A bound as Describe writes it: pi by name (a θ limit), any other number as FormatNumber does.
std::string BoundNumber(double x) { return x == M_PI ? std::string("pi") : FormatNumber(x); }

}  // namespace

std::string Bounds::Describe(Unit unit) const {
  const std::string u = unit == Unit::kDimensionless ? "" : " " + std::string(UnitName(unit));
  const bool has_lower = std::isfinite(lower), has_upper = std::isfinite(upper);
  std::string out;
  if (has_lower && has_upper) {
    if (!lower_open && !upper_open) {
      out = fmt::format("{} to {}{}", BoundNumber(lower), BoundNumber(upper), u);
    } else {
      out = fmt::format("{} {} x {} {}{}", BoundNumber(lower), lower_open ? "<" : "<=", upper_open ? "<" : "<=",
                        BoundNumber(upper), u);
    }
  } else if (has_lower) {
    out = fmt::format("{} {}{}", lower_open ? ">" : ">=", BoundNumber(lower), u);
  } else if (has_upper) {
    out = fmt::format("{} {}{}", upper_open ? "<" : "<=", BoundNumber(upper), u);
  } else {
    out = "a finite number" + (u.empty() ? std::string() : " of" + u);
  }
  if (non_zero) out += ", not 0";
  return out;
}

}  // namespace brachio

namespace brachio {

std::string Bounds::DescribeWithPlausible(Unit unit) const {
  if (!std::isfinite(plausible)) return Describe(unit);
  const std::string u = unit == Unit::kDimensionless ? "" : " " + std::string(UnitName(unit));
  return fmt::format("{}, at most {}{}", Describe(unit), FormatNumber(plausible), u);
}

}  // namespace brachio
