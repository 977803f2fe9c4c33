#pragma once
/// @file Physical quantities written with their unit in data files ("3.499 kg", "170 deg").
///
/// Model and config files state the unit of every number so that a value in the wrong unit is
/// rejected instead of silently misread. Each field has one SI unit and takes any spelling of
/// the same dimension: decimal prefixes ("35 cm", "600 g", "500 ms", "2 kHz"), degrees for
/// angles ("170 deg", "90°"), rpm for angular speeds. A decimal prefix shifts the exponent of
/// the number as written, so "60 cm" reads exactly as "0.6 m" does (correctly rounded); degrees,
/// minutes and rpm multiply by their factor. A unit of another dimension is refused. Spaces,
/// `·` and `*` are interchangeable in products; `µ` and `u` both mean micro. Command-line flags
/// read their numbers with the same parser, and also take a bare number in the flag's unit.

#include <string>
#include <string_view>
#include <vector>

namespace brachio {

/// The units brachio files use, each with its canonical spelling.
enum class Unit {
  kKilogram,          ///< kg
  kKilogramMeter2,    ///< kg*m^2
  kMeter,             ///< m
  kNewtonMeterSecond, ///< N*m*s/rad (viscous friction)
  kNewtonMeter,       ///< N*m
  kNewtonMeterPerVolt,///< N*m/V
  kMeterPerSecond,    ///< m/s
  kMeterPerSecond2,   ///< m/s^2
  kVolt,              ///< V
  kRadian,            ///< rad (also deg)
  kRadianPerSecond,   ///< rad/s (also deg/s)
  kSecond,            ///< s
  kHertz,             ///< Hz
  kSecondPerRadian2,  ///< s/rad^2 (the swing-up gain K_e)
  kDimensionless,     ///< a bare number
};

/// Canonical spelling of a unit, as written by brachio ("kg*m^2").
std::string_view UnitName(Unit unit) noexcept;

/// Whether a number written without a unit is taken in the unit of the field (flags: "0.6"
/// means 0.6 m) or refused (files, where every number states its unit).
enum class BareNumber { kRefused, kAllowed };

/// Parses "<number> <unit>" and returns the value in SI units. Throws InputError naming
/// `source` and `field` when the text is not a number followed by a unit of `unit`'s dimension
/// (or, with BareNumber::kAllowed, a bare number).
double ParseQuantity(std::string_view text, Unit unit, const std::string& source,
                     const std::string& field, BareNumber bare = BareNumber::kRefused);

/// The factor from `spelling` to `unit` ("ms" for kSecond: 0.001, "deg" for kRadian: π/180),
/// or 0 when `spelling` is not a unit of that dimension. Spelled as ParseQuantity takes it.
double UnitScale(std::string_view spelling, Unit unit);

/// What a field of `unit` takes, for messages: "a length: m, km, cm, mm or um".
std::string UnitExpectation(Unit unit);
/// What a field that takes any of `units` takes: "a voltage: V or mV, or a torque: N*m, ...".
std::string UnitExpectation(const std::vector<Unit>& units);

/// A unit as spelled in a file, read: the SI unit of its dimension and the factor to it.
struct SpelledUnit {
  Unit unit = Unit::kDimensionless;
  double factor = 1.0;
};
/// Reads a unit alone ("ms", "deg/s", "N m"), spelled as ParseQuantity takes it, as a unit of the
/// first of `units` whose dimension it spells. Throws InputError(source, field) as ParseQuantity
/// does for a unit of another dimension ("unit 'kg' is wrong (expected a time: s, ms, us or min)")
/// or none.
SpelledUnit ParseUnit(std::string_view spelled, const std::vector<Unit>& units, const std::string& source,
                      const std::string& field);

/// Parses a fraction written as a percentage ("30 %") or bare ("0.3") and returns it (0.3).
/// Throws InputError(source, field) when the text is neither; the range is the caller's.
double ParseFraction(std::string_view text, const std::string& source, const std::string& field);

/// Writes a value in SI units with its canonical unit, with round-trip precision ("3.499 kg").
std::string FormatQuantity(double value, Unit unit);

}  // namespace brachio
