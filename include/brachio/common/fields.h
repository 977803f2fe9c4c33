#pragma once
/// @file One description of a data structure's fields, read by every tool that needs them.
///
/// A type that describes itself has a static member template
///
///     template <class Self, class Visitor>
///     static void VisitFields(Self& self, Visitor& v) {
///       v.Quantity("omega", self.omega, Unit::kRadianPerSecond, Bounds::Positive(), "target frequency");
///       v.Choice("pumping", self.pumping, kPumpingNames, "which factor multiplies the K_e term");
///       v.Group("kick", "the pulse before the law starts", [&] {
///         v.Quantity("voltage", self.kick.voltage, Unit::kVolt, Bounds::NonZero(), "pulse voltage");
///       });
///     }
///
/// (Self is T or const T). The same call list reads the fields from YAML (each number with its
/// unit, unknown and repeated keys rejected, the field named in every error), writes them as
/// YAML with their units and meanings, checks their bounds and writes them as JSON, so a field
/// is described exactly once. The visitors live in the library (src/common/field_yaml.h); this
/// header has no dependency on a YAML library.

#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>

#include "brachio/common/enum_names.h"
#include "brachio/common/error.h"
#include "brachio/common/quantity.h"

namespace brachio {

/// The interval a field's value must lie in (always finite), and how an error says it.
struct Bounds {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool lower_open = false;
  bool upper_open = false;
  bool non_zero = false;  ///< 0 is excluded (a signed quantity whose sign matters)

  static Bounds Any() { return {}; }
  static Bounds Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false, false}; }
  /// 0 < x ≤ most.
  static Bounds PositiveUpTo(double most) { return {0.0, most, true, false, false}; }
  static Bounds NonNegative() { return {0.0, std::numeric_limits<double>::infinity(), false, false, false}; }
  static Bounds NonZero() { Bounds b; b.non_zero = true; return b; }
  /// lower ≤ x ≤ upper (open ends as asked).
  static Bounds Between(double lower, double upper, bool lower_open = false, bool upper_open = false) {
    return {lower, upper, lower_open, upper_open, false};
  }

  bool Contains(double x) const noexcept {
    if (!std::isfinite(x)) return false;
    if (non_zero && x == 0.0) return false;
    if (lower_open ? !(x > lower) : !(x >= lower)) return false;
    if (upper_open ? !(x < upper) : !(x <= upper)) return false;
    return true;
  }
  /// "> 0 rad/s", "0 < x <= 2 s", "50 to 20000 Hz", "a non-zero number of V".
  std::string Describe(Unit unit) const;
};

}  // namespace brachio
