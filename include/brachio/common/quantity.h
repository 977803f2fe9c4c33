#pragma once
/// @file Physical quantities written with their unit in data files ("3.499 kg", "170 deg").
///
/// Model and config files state the unit of every number so that a value in the wrong unit is
/// rejected instead of silently misread. Each field has one SI unit; angles also accept degrees
/// (converted to radians). Spaces, `·` and `*` are interchangeable in products.

#include <string>
#include <string_view>

namespace brachio {

/// The units brachio files use, each with its canonical spelling.
enum class Unit {
  kKilogram,          ///< kg
  kKilogramMeter2,    ///< kg*m^2
  kMeter,             ///< m
  kNewtonMeterSecond, ///< N*m*s/rad (viscous friction)
  kNewtonMeter,       ///< N*m
  kNewtonMeterPerVolt,///< N*m/V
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

/// Parses "<number> <unit>" and returns the value in SI units. Throws InputError naming
/// `source` and `field` when the text is not a number followed by the expected unit.
double ParseQuantity(std::string_view text, Unit unit, const std::string& source,
                     const std::string& field);

/// Parses a fraction written as a percentage ("30 %") or bare ("0.3") and returns it (0.3).
/// Throws InputError(source, field) when the text is neither; the range is the caller's.
double ParseFraction(std::string_view text, const std::string& source, const std::string& field);

/// Writes a value in SI units with its canonical unit, with round-trip precision ("3.499 kg").
std::string FormatQuantity(double value, Unit unit);

}  // namespace brachio
