#pragma once
/// @file One description of a data structure's fields, read by every tool that needs them.
///
/// A type that describes itself has a static member template
///
///     template <class Self, class Visitor>
///     static void VisitFields(Self& self, Visitor& v) {
///       v.Quantity("omega", self.omega, Unit::kRadianPerSecond, Bounds::Positive(), "target frequency");
///       v.Choice("pumping", self.pumping, control::kEnergyPumpingNames, "which factor multiplies the K_e term");
///       v.Group("kick", "the pulse before the law starts", [&] {
///         v.Quantity("voltage", self.kick.voltage, Unit::kVolt, Bounds::NonZero(), "pulse voltage");
///       });
///       v.List("rungs", self.rungs, 1, 64, "one entry per bar");  // elements: Rung::VisitFields
///       v.TextMap("provenance", self.provenance, "texts saying where it came from");
///     }
///
/// (Self is T or const T). Every field has a name, a unit (Quantity), the interval its value
/// must lie in (Bounds, with an optional plausible largest value), a default (the value of a
/// default-constructed object, for a field marked optional) and a doc line. The same call list
/// reads the fields from YAML (each number with its unit, unknown and repeated keys rejected,
/// the field named in every error), writes them as YAML with their units and doc lines, checks
/// their bounds, writes them as JSON and as the format reference (docs/formats.md), so a field
/// is described exactly once. The visitors live in the library (src/common/yaml_io.h); this
/// header has no dependency on a YAML library.

#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <type_traits>

#include "brachio/common/enum_names.h"
#include "brachio/common/error.h"
#include "brachio/common/quantity.h"

namespace brachio {

/// The interval a field's value must lie in (always finite), and how an error says it. A value
/// inside it but above `plausible` is refused as implausible (a typo or a wrong unit: a robot a
/// person can carry, not a crane), and so is a value other than 0 nearer to 0 than
/// `plausible_least` (a link of 1e-300 m is no robot either).
struct Bounds {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool lower_open = false;
  bool upper_open = false;
  bool non_zero = false;  ///< 0 is excluded (a signed quantity whose sign matters)
  double plausible = std::numeric_limits<double>::infinity();  ///< the largest plausible value
  double plausible_least = 0.0;  ///< the smallest plausible magnitude other than 0

  static constexpr Bounds Any() { return {}; }
  static constexpr Bounds Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false, false}; }
  /// 0 < x ≤ most.
  static constexpr Bounds PositiveUpTo(double most) { return {0.0, most, true, false, false}; }
  static constexpr Bounds NonNegative() { return {0.0, std::numeric_limits<double>::infinity(), false, false, false}; }
  static constexpr Bounds NonZero() {
    Bounds b;
    b.non_zero = true;
    return b;
  }
  /// lower ≤ x ≤ upper (open ends as asked).
  static constexpr Bounds Between(double lower, double upper, bool lower_open = false, bool upper_open = false) {
    return {lower, upper, lower_open, upper_open, false};
  }
  /// The same interval, with values above `most` refused as implausible.
  constexpr Bounds PlausibleUpTo(double most) const {
    Bounds b = *this;
    b.plausible = most;
    return b;
  }

  /// The same interval, with values other than 0 of a magnitude below `least` refused as
  /// implausible.
  constexpr Bounds PlausibleFrom(double least) const {
    Bounds b = *this;
    b.plausible_least = least;
    return b;
  }

  /// Within the interval (finite, and not 0 when non_zero); says nothing of plausibility.
  bool Contains(double x) const noexcept {
    if (!std::isfinite(x)) return false;
    if (non_zero && x == 0.0) return false;
    if (lower_open ? !(x > lower) : !(x >= lower)) return false;
    if (upper_open ? !(x < upper) : !(x <= upper)) return false;
    return true;
  }
  bool Plausible(double x) const noexcept {
    return !(x > plausible) && !(x != 0.0 && std::fabs(x) < plausible_least);
  }
  /// "> 0 rad/s", "0 < x <= 2 s", "50 to 20000 Hz", "a non-zero number of V".
  std::string Describe(Unit unit) const;
  /// Describe(), with the plausible smallest and largest values when there are ("> 0 kg, at
  /// least 1e-06 kg, at most 1000 kg").
  std::string DescribeWithPlausible(Unit unit) const;
};

/// A field's doc line. It is a row of the format reference, and a comment beside the field in
/// the files brachio writes, unless made with ReferenceOnly (fields whose written lines are kept
/// bare: a config's rungs, timing and capture, a provenance's texts).
struct Doc {
  constexpr Doc(const char* line) : text(line ? line : "") {}  // NOLINT: implicit by design
  const char* text;
  bool in_files = true;
};

/// True for a visitor that writes files (it declares `static constexpr bool kOmitsZeroOptional =
/// true`): an optional field whose default is 0 and whose value is 0 is then left out, so that a
/// term added to a format later changes none of the files written before it.
template <class V, class = void>
struct OmitsZeroOptional : std::false_type {};
template <class V>
struct OmitsZeroOptional<V, std::void_t<decltype(V::kOmitsZeroOptional)>> : std::bool_constant<V::kOmitsZeroOptional> {};

/// A doc line for the reference only, not written into files as a comment.
constexpr Doc ReferenceOnly(const char* line) {
  Doc doc(line);
  doc.in_files = false;
  return doc;
}

}  // namespace brachio
