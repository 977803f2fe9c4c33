#pragma once
/// @file Robot parameters of the two-link brachiating robot (eq. 7 of the paper), in SI units.
///
/// Conventions (docs/conventions.md, "Coordinates and signs"): the robot hangs from the bar held by gripper 1 (the pivot, joint 1,
/// unactuated, at the origin). θ1 is the angle of link 1 from the downward vertical, θ2 the
/// elbow angle of link 2 relative to link 1, both counter-clockwise positive; x points right,
/// y up. The elbow (joint 2) is driven by a motor whose torque is τ = K·v_r.
///
/// The polar output θ = θ1 + θ2/2 of eq. (4) is the polar angle of the free gripper only when
/// the two links are equally long, so the target-dynamics laws require l1 = l2
/// (ValidateForTargetDynamics() enforces it where a law is designed or configured; a model
/// with unequal links still loads, for identification and simulation).

#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "brachio/common/fields.h"

namespace brachio::model {

/// Physical parameters, an immutable value type. Every field is SI.
struct Parameters {
  double m1 = 0.0;   ///< mass of link 1 (pivot side, includes the elbow motors), kg
  double m2 = 0.0;   ///< mass of link 2, kg
  double I1 = 0.0;   ///< moment of inertia of link 1 about its centre of mass, kg·m²
  double I2 = 0.0;   ///< moment of inertia of link 2 about its centre of mass, kg·m²
  double l1 = 0.0;   ///< length of link 1 (pivot to elbow), m
  double l2 = 0.0;   ///< length of link 2 (elbow to free gripper), m
  double lc1 = 0.0;  ///< distance from the pivot to the centre of mass of link 1, m
  double lc2 = 0.0;  ///< distance from the elbow to the centre of mass of link 2, m
  double d1 = 0.0;   ///< viscous friction coefficient at the pivot (joint 1), N·m·s/rad
  double d2 = 0.0;   ///< viscous friction coefficient at the elbow (joint 2), N·m·s/rad
  double c1 = 0.0;   ///< Coulomb friction torque at the pivot (joint 1), N·m
  double c2 = 0.0;   ///< Coulomb friction torque at the elbow (joint 2), N·m
  double K = 0.0;    ///< elbow torque constant, τ = K·v_r, N·m/V
  double g = 9.81;   ///< gravitational acceleration, m/s² (a choice: docs/conventions.md)

  /// m11/2 − m12 = (m1·lc1² + I1 + m2·l1² − m2·lc2² − I2)/2, kg·m². Derived: the θ2-dependent
  /// terms of m11/2 and m12 cancel, so this is configuration independent. The controllability
  /// term of eq. (6) is n12 + n22/2 = (m11/2 − m12)/det M, which is therefore non-zero over the
  /// whole configuration space exactly when this is non-zero (det M > 0 always).
  double ControllabilityNumerator() const noexcept;

  /// The fields as files spell them, each with its unit, bounds and meaning (kParameterFields).
  template <class Self, class V>
  static void VisitFields(Self& self, V& v);

  bool operator==(const Parameters& other) const noexcept;
  bool operator!=(const Parameters& other) const noexcept { return !(*this == other); }
};

/// Limits of the actuator and the joints, part of a robot model. SI units.
struct Limits {
  double voltage = 0.0;      ///< largest |v_r| the motor driver accepts, V
  double elbow_speed = 0.0;  ///< largest |θ̇2| the elbow drive reaches, rad/s
  double theta2 = 0.0;       ///< largest |θ2| before the links hit the mechanical stop, rad

  /// The fields as files spell them (kLimitFields).
  template <class Self, class V>
  static void VisitFields(Self& self, V& v);

  bool operator==(const Limits& other) const noexcept;
  bool operator!=(const Limits& other) const noexcept { return !(*this == other); }
};

/// A named robot model: parameters, limits, and where they came from.
struct RobotModel {
  std::string name;    ///< preset name or file stem ("table1")
  std::string source;  ///< where it was read from ("problems/models/table1.yaml")
  std::string description;
  Parameters parameters;
  Limits limits;
  /// What made the model, as (key, text) pairs in file order: for a model imported from a URDF
  /// the file, its SHA-256, the links and joints chosen, the angle offsets. Empty for a model
  /// written by hand. Written and read back by the model file's optional `provenance:` map.
  std::vector<std::pair<std::string, std::string>> provenance;
};

/// The plausible range of a brachiating robot's numbers: a larger value is a typo or a wrong
/// unit, and is refused rather than simulated into meaningless (or non-finite) results.
inline constexpr double kMaxMass = 1000.0;            ///< kg
inline constexpr double kMaxInertia = 1000.0;         ///< kg·m²
/// The smallest plausible link mass, length, centre-of-mass distance and inertia other than 0
/// (a milligram, a tenth of a millimetre, a nanometre, 1e-20 kg·m²: far below a milligram a
/// tenth of a millimetre from its axis): smaller is a typo or a wrong unit, not a robot. The
/// identification clamps masses at the same least value.
inline constexpr double kLeastMass = 1e-6;            ///< kg
inline constexpr double kLeastLength = 1e-4;          ///< m
inline constexpr double kLeastOffset = 1e-9;          ///< m
inline constexpr double kLeastInertia = 1e-20;        ///< kg·m²
inline constexpr double kMaxLength = 100.0;           ///< m
inline constexpr double kMaxFriction = 1000.0;        ///< N·m·s/rad (viscous), N·m (Coulomb)
inline constexpr double kMaxTorqueConstant = 1000.0;  ///< N·m/V
inline constexpr double kMaxGravity = 100.0;          ///< m/s²
inline constexpr double kMaxVoltage = 1000.0;         ///< V
inline constexpr double kMaxSpeed = 1000.0;           ///< rad/s

/// One field of Parameters or Limits: its name in files, the member, its unit, its bounds
/// (with the plausible largest value above) and its meaning. The one description of these
/// fields: files, checks, `model show --json`, regressors and the format reference read it.
template <class T>
struct QuantityField {
  const char* name;
  double T::*member;
  Unit unit;
  Bounds bounds;
  const char* meaning;
};
using ParameterField = QuantityField<Parameters>;
using LimitField = QuantityField<Limits>;

/// The parameters in the order files list them.
inline constexpr std::array<ParameterField, 14> kParameterFields = {{
    {"m1", &Parameters::m1, Unit::kKilogram, Bounds::Positive().PlausibleFrom(kLeastMass).PlausibleUpTo(kMaxMass),
     "mass of link 1 (pivot side, with the elbow motors)"},
    {"m2", &Parameters::m2, Unit::kKilogram, Bounds::Positive().PlausibleFrom(kLeastMass).PlausibleUpTo(kMaxMass),
     "mass of link 2"},
    {"I1", &Parameters::I1, Unit::kKilogramMeter2,
     Bounds::NonNegative().PlausibleFrom(kLeastInertia).PlausibleUpTo(kMaxInertia),
     "inertia of link 1 about its centre of mass"},
    {"I2", &Parameters::I2, Unit::kKilogramMeter2,
     Bounds::NonNegative().PlausibleFrom(kLeastInertia).PlausibleUpTo(kMaxInertia),
     "inertia of link 2 about its centre of mass"},
    {"l1", &Parameters::l1, Unit::kMeter, Bounds::Positive().PlausibleFrom(kLeastLength).PlausibleUpTo(kMaxLength),
     "length of link 1 (pivot to elbow)"},
    {"l2", &Parameters::l2, Unit::kMeter, Bounds::Positive().PlausibleFrom(kLeastLength).PlausibleUpTo(kMaxLength),
     "length of link 2 (elbow to free gripper)"},
    {"lc1", &Parameters::lc1, Unit::kMeter, Bounds::NonNegative().PlausibleFrom(kLeastOffset),
     "pivot to centre of mass of link 1"},
    {"lc2", &Parameters::lc2, Unit::kMeter, Bounds::NonNegative().PlausibleFrom(kLeastOffset),
     "elbow to centre of mass of link 2"},
    {"d1", &Parameters::d1, Unit::kNewtonMeterSecond, Bounds::NonNegative().PlausibleUpTo(kMaxFriction),
     "viscous friction at the pivot"},
    {"d2", &Parameters::d2, Unit::kNewtonMeterSecond, Bounds::NonNegative().PlausibleUpTo(kMaxFriction),
     "viscous friction at the elbow"},
    {"c1", &Parameters::c1, Unit::kNewtonMeter, Bounds::NonNegative().PlausibleUpTo(kMaxFriction),
     "Coulomb friction at the pivot"},
    {"c2", &Parameters::c2, Unit::kNewtonMeter, Bounds::NonNegative().PlausibleUpTo(kMaxFriction),
     "Coulomb friction at the elbow"},
    {"K", &Parameters::K, Unit::kNewtonMeterPerVolt, Bounds::Positive().PlausibleUpTo(kMaxTorqueConstant),
     "elbow torque constant (tau = K v_r)"},
    {"g", &Parameters::g, Unit::kMeterPerSecond2, Bounds::Positive().PlausibleUpTo(kMaxGravity),
     "gravitational acceleration"},
}};

/// The limits in the order files list them.
inline constexpr std::array<LimitField, 3> kLimitFields = {{
    {"voltage", &Limits::voltage, Unit::kVolt, Bounds::Positive().PlausibleUpTo(kMaxVoltage),
     "largest |v_r| the motor driver accepts"},
    {"elbow_speed", &Limits::elbow_speed, Unit::kRadianPerSecond, Bounds::Positive().PlausibleUpTo(kMaxSpeed),
     "largest |theta2_dot| of the elbow drive"},
    {"theta2", &Limits::theta2, Unit::kRadian, Bounds::Between(0.0, M_PI, true, false),
     "largest |theta2| before the mechanical stop"},
}};

template <class Self, class V>
void Parameters::VisitFields(Self& self, V& v) {
  for (const ParameterField& f : kParameterFields) v.Quantity(f.name, self.*f.member, f.unit, f.bounds, f.meaning);
}

template <class Self, class V>
void Limits::VisitFields(Self& self, V& v) {
  for (const LimitField& f : kLimitFields) v.Quantity(f.name, self.*f.member, f.unit, f.bounds, f.meaning);
}

/// Checks that `p` describes a physical robot: positive masses, lengths and K, non-negative
/// inertias and friction, each within its plausible range (above), lc ≤ l, g > 0, and a mass
/// matrix positive definite for every θ2 (links of unequal length included). Throws InputError
/// naming `source` and where + the field.
void Validate(const Parameters& p, const std::string& source, const std::string& where = "");

/// Checks what the target-dynamics laws (eq. 4-6) need beyond a physical robot: l1 = l2 and the
/// controllability condition of eq. (6), m11/2 − m12 ≠ 0. Called where a law is designed or
/// configured (design, config load, simulate with a law, run, map, verify, study), not when a
/// model is loaded. Throws InputError(source, where + "l2" | where + "controllability").
void ValidateForTargetDynamics(const Parameters& p, const std::string& source,
                               const std::string& where = "parameters.");

/// What keeps the target-dynamics laws from using `p` ("l2: l2 = ... differs ..."), or "".
std::string TargetDynamicsProblem(const Parameters& p);

/// Checks that every limit is positive and plausible, and the θ2 limit ≤ π. Throws InputError
/// naming where + the field ("limits.voltage").
void Validate(const Limits& limits, const std::string& source, const std::string& where = "limits.");

/// The `parameters:` and `limits:` maps a model file and a controller config's model section
/// share, described once.
template <class Self, class V>
void VisitParametersAndLimits(Self& model, V& v) {
  v.Group("parameters", ReferenceOnly("the two-link parameters of eq. (7), SI units"),
          [&] { Parameters::VisitFields(model.parameters, v); });
  v.Group("limits", ReferenceOnly("the drive's and the joints' limits"), [&] { Limits::VisitFields(model.limits, v); });
}

}  // namespace brachio::model
