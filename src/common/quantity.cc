#include "brachio/common/quantity.h"

#include "brachio/common/fields.h"

#include <fmt/format.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "brachio/common/error.h"

namespace brachio {
namespace {

constexpr double kDegree = M_PI / 180.0;

// One spelling of a unit: value in SI = number · 10^exponent · factor. A decimal prefix is an
// exponent (applied to the number's text, so correctly rounded); other conversions a factor.
struct Spelling {
  std::string_view text;
  int exponent = 0;
  double factor = 1.0;
};

// Every unit's dimension (for messages) and spellings, the canonical one first.
struct Dimension {
  const char* name;
  std::vector<Spelling> spellings;
};

const Dimension& DimensionOf(Unit unit) {
  static const Dimension kKilogram{"a mass", {{"kg"}, {"g", -3}, {"mg", -6}}};
  static const Dimension kKilogramMeter2{
      "a moment of inertia", {{"kg*m^2"}, {"g*m^2", -3}, {"kg*cm^2", -4}, {"g*cm^2", -7}, {"kg*mm^2", -6}, {"g*mm^2", -9}}};
  static const Dimension kMeter{"a length", {{"m"}, {"km", 3}, {"cm", -2}, {"mm", -3}, {"um", -6}}};
  static const Dimension kNewtonMeterSecond{
      "a viscous friction", {{"N*m*s/rad"}, {"N*m*s"}, {"mN*m*s/rad", -3}, {"mN*m*s", -3}}};
  static const Dimension kNewtonMeter{"a torque", {{"N*m"}, {"Nm"}, {"mN*m", -3}, {"mNm", -3}}};
  static const Dimension kNewtonMeterPerVolt{"a torque constant", {{"N*m/V"}, {"Nm/V"}, {"mN*m/V", -3}, {"mNm/V", -3}}};
  static const Dimension kMeterPerSecond{"a speed", {{"m/s"}, {"cm/s", -2}, {"mm/s", -3}}};
  static const Dimension kMeterPerSecond2{"an acceleration", {{"m/s^2"}, {"cm/s^2", -2}, {"mm/s^2", -3}}};
  static const Dimension kVolt{"a voltage", {{"V"}, {"mV", -3}}};
  static const Dimension kRadian{"an angle", {{"rad"}, {"mrad", -3}, {"deg", 0, kDegree}}};
  static const Dimension kRadianPerSecond{
      "an angular speed", {{"rad/s"}, {"mrad/s", -3}, {"deg/s", 0, kDegree}, {"rpm", 0, M_PI / 30.0}}};
  static const Dimension kSecond{"a time", {{"s"}, {"ms", -3}, {"us", -6}, {"min", 0, 60.0}}};
  static const Dimension kHertz{"a frequency", {{"Hz"}, {"kHz", 3}}};
  static const Dimension kSecondPerRadian2{"a gain", {{"s/rad^2"}}};
  static const Dimension kDimensionless{"a number", {{""}}};
  switch (unit) {
    case Unit::kKilogram: return kKilogram;
    case Unit::kKilogramMeter2: return kKilogramMeter2;
    case Unit::kMeter: return kMeter;
    case Unit::kNewtonMeterSecond: return kNewtonMeterSecond;
    case Unit::kNewtonMeter: return kNewtonMeter;
    case Unit::kNewtonMeterPerVolt: return kNewtonMeterPerVolt;
    case Unit::kMeterPerSecond: return kMeterPerSecond;
    case Unit::kMeterPerSecond2: return kMeterPerSecond2;
    case Unit::kVolt: return kVolt;
    case Unit::kRadian: return kRadian;
    case Unit::kRadianPerSecond: return kRadianPerSecond;
    case Unit::kSecond: return kSecond;
    case Unit::kHertz: return kHertz;
    case Unit::kSecondPerRadian2: return kSecondPerRadian2;
    case Unit::kDimensionless: break;
  }
  return kDimensionless;
}

// The two bytes of a UTF-8 character (U+0080..U+07FF) at text[i], or 0.
unsigned Utf8Pair(std::string_view unit, std::size_t i) {
  if (i + 1 >= unit.size()) return 0;
  return static_cast<unsigned>(static_cast<unsigned char>(unit[i])) << 8 | static_cast<unsigned char>(unit[i + 1]);
}

// YAML's spellings of infinity and not-a-number (.inf, -.inf, +.inf, .nan, in any case), which
// from_chars does not read: a YAML reader takes them for numbers, so they are refused as
// non-finite, not as text.
bool IsYamlNonFinite(std::string_view number) {
  std::string lower;
  for (const char c : number.substr(0, number.find_first_of(" \t"))) {
    lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return lower == ".inf" || lower == "-.inf" || lower == "+.inf" || lower == ".nan";
}

// Normalises a unit spelling: drops spaces, maps '·' and ' ' products to '*', '²' to '^2',
// 'µ' (micro or mu) to 'u' and '°' to "deg".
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
    const char* replacement = nullptr;
    switch (Utf8Pair(unit, i)) {
      case 0xC2B7: replacement = "*"; break;    // U+00B7 middle dot
      case 0xC2B2: replacement = "^2"; break;   // U+00B2 superscript two
      case 0xC2B5:                              // U+00B5 micro sign
      case 0xCEBC: replacement = "u"; break;    // U+03BC Greek small mu
      case 0xC2B0: replacement = "deg"; break;  // U+00B0 degree sign
      default: break;
    }
    if (replacement) {
      out += replacement;
      ++i;
      continue;
    }
    out += static_cast<char>(c);
  }
  return out;
}

const Spelling* FindSpelling(const std::string& spelled, Unit unit) {
  for (const Spelling& s : DimensionOf(unit).spellings) {
    if (s.text == spelled) return &s;
  }
  return nullptr;
}

// The message for a unit of the wrong dimension (or none known): what was given, what is taken.
std::string WrongUnit(const std::string& spelled, const std::string& expected) {
  return fmt::format("unit '{}' is wrong (expected {})", spelled, expected);
}

// The number `digits` (as from_chars read it) times 10^shift, rounded once: the shift is added
// to the exponent written in the text. False when the result is out of range.
bool ShiftedNumber(std::string_view digits, int shift, double& value) {
  if (shift == 0) return true;
  const std::size_t e = digits.find_first_of("eE");
  long exponent = 0;
  if (e != std::string_view::npos) {
    const char* first = digits.data() + e + 1;
    if (first < digits.data() + digits.size() && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, digits.data() + digits.size(), exponent);
    if (ec != std::errc() || ptr != digits.data() + digits.size()) return false;
  }
  const std::string text = fmt::format("{}e{}", digits.substr(0, e), exponent + shift);
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && ptr == text.data() + text.size();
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
    case Unit::kMeterPerSecond: return "m/s";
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

double UnitScale(std::string_view spelling, Unit unit) {
  const Spelling* s = FindSpelling(Normalise(spelling), unit);
  return s ? std::pow(10.0, s->exponent) * s->factor : 0.0;
}

std::string UnitExpectation(Unit unit) {
  const Dimension& d = DimensionOf(unit);
  if (unit == Unit::kDimensionless) return d.name;
  std::string out = fmt::format("{}: {}", d.name, d.spellings.front().text);
  for (std::size_t i = 1; i < d.spellings.size(); ++i) {
    out += fmt::format("{}{}", i + 1 == d.spellings.size() ? " or " : ", ", d.spellings[i].text);
  }
  return out;
}

std::string UnitExpectation(const std::vector<Unit>& units) {
  std::string out;
  for (const Unit unit : units) out += (out.empty() ? "" : ", or ") + UnitExpectation(unit);
  return out;
}

SpelledUnit ParseUnit(std::string_view spelled, const std::vector<Unit>& units, const std::string& source,
                      const std::string& field) {
  const std::string normal = Normalise(spelled);
  for (const Unit unit : units) {
    const Spelling* s = normal.empty() ? nullptr : FindSpelling(normal, unit);
    if (s) return {unit, std::pow(10.0, s->exponent) * s->factor};
  }
  if (normal.empty()) throw InputError(source, field, fmt::format("empty (expected {})", UnitExpectation(units)));
  throw InputError(source, field, WrongUnit(normal, UnitExpectation(units)));
}

double ParseFraction(std::string_view text, const std::string& source, const std::string& field) {
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  const bool percent = !text.empty() && text.back() == '%';
  if (percent) text.remove_suffix(1);
  return ParseQuantity(text, Unit::kDimensionless, source, field) * (percent ? 0.01 : 1.0);
}

double ParseQuantity(std::string_view text, Unit unit, const std::string& source, const std::string& field,
                     BareNumber bare) {
  std::size_t begin = 0;
  while (begin < text.size() && (text[begin] == ' ' || text[begin] == '\t')) ++begin;
  double value = 0.0;
  const char* first = text.data() + begin;
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (IsYamlNonFinite(std::string_view(first, static_cast<std::size_t>(last - first)))) {
    throw InputError(source, field, fmt::format("'{}' is not finite", text));
  }
  if (ec != std::errc() || ptr == first) {
    throw InputError(source, field, fmt::format("'{}' is not a quantity (expected {})", text, UnitExpectation(unit)));
  }
  if (!std::isfinite(value)) throw InputError(source, field, fmt::format("'{}' is not finite", text));
  const std::string spelled = Normalise(std::string_view(ptr, static_cast<std::size_t>(last - ptr)));
  const bool bare_taken = spelled.empty() && bare == BareNumber::kAllowed;
  const Spelling* spelling = bare_taken ? &DimensionOf(unit).spellings.front() : FindSpelling(spelled, unit);
  if (!spelling) {
    if (spelled.empty()) {
      throw InputError(source, field, fmt::format("'{}' has no unit (expected {})", text, UnitExpectation(unit)));
    }
    throw InputError(source, field, WrongUnit(spelled, UnitExpectation(unit)));
  }
  const std::string_view digits(first, static_cast<std::size_t>(ptr - first));
  if (!ShiftedNumber(digits, spelling->exponent, value) || !std::isfinite(value * spelling->factor)) {
    throw InputError(source, field, fmt::format("'{}' is out of range (expected {})", text, UnitExpectation(unit)));
  }
  return value * spelling->factor;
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
  const std::string u = unit == Unit::kDimensionless ? "" : " " + std::string(UnitName(unit));
  std::string out = Describe(unit);
  if (plausible_least > 0.0) out += fmt::format(", at least {}{}{}", FormatNumber(plausible_least), u, Contains(0.0) ? " or 0" : "");
  if (std::isfinite(plausible)) out += fmt::format(", at most {}{}", FormatNumber(plausible), u);
  return out;
}

}  // namespace brachio
