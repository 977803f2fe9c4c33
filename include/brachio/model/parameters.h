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
#include <optional>
#include <cmath>
#include <string>
#include <string_view>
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

  // Optional terms of a real robot (docs/model.md). Each is 0 by default and then changes no
  // number: a file that omits it reads 0, and a file written from a model where it is 0 omits it.
  double Ia = 0.0;   ///< armature: the rotor's inertia reflected through the gear, I_m·n², added to m22, kg·m²
  double e1 = 0.0;   ///< centre of mass of link 1 off its axis, along the axis turned +90° (counter-clockwise), m
  double e2 = 0.0;   ///< the same for link 2, m
  double Td = 0.0;   ///< the drive's torque lag: τ̇ = (K v_r − τ)/Td, a first-order state of the drive, s
  double o1 = 0.0;   ///< constant offset of the θ1 sensor: it reads θ1 + o1, rad
  double o2 = 0.0;   ///< constant offset of the θ2 sensor (the elbow encoder's zero): it reads θ2 + o2, rad

  /// The distance from the pivot to link 1's centre of mass, sqrt(lc1² + e1²), m.
  double Rc1() const noexcept { return std::sqrt(lc1 * lc1 + e1 * e1); }
  /// The distance from the elbow to link 2's centre of mass, sqrt(lc2² + e2²), m.
  double Rc2() const noexcept { return std::sqrt(lc2 * lc2 + e2 * e2); }

  /// m11/2 − m12 = (m1·rc1² + I1 + m2·l1² − m2·rc2² − I2)/2, kg·m² (rc = |centre of mass|). Derived: the θ2-dependent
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
  /// The drive's torque–speed line (optional, 0: none): the voltage it can apply in the
  /// direction the elbow turns falls linearly from `voltage` at rest to 0 at this elbow speed;
  /// against the motion the whole `voltage` remains. rad/s.
  double no_load_speed = 0.0;

  /// The largest voltage of sign `sign` (±1) the drive applies at elbow speed θ̇2, V: `voltage`,
  /// less the torque–speed line's share when one is set.
  double Available(double sign, double theta2_dot) const noexcept {
    if (!(no_load_speed > 0.0)) return voltage;
    const double along = sign * theta2_dot;  // > 0: the voltage drives the elbow the way it turns
    if (along <= 0.0) return voltage;
    return along >= no_load_speed ? 0.0 : voltage * (1.0 - along / no_load_speed);
  }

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
  /// The two-link parameters with arm A's gripper on the pivot bar (link 1 = arm A).
  Parameters parameters;
  /// The two-link parameters with arm B's gripper on the pivot bar (link 1 = arm B), for a
  /// robot whose arms differ. Absent: the same parameters for both pivots, the paper's "flipped
  /// over" robot (right for a robot symmetric about its elbow).
  std::optional<Parameters> pivot_b;
  Limits limits;
  /// What made the model, as (key, text) pairs in file order: for a model imported from a URDF
  /// the file, its SHA-256, the links and joints chosen, the angle offsets. Empty for a model
  /// written by hand. Written and read back by the model file's optional `provenance:` map.
  std::vector<std::pair<std::string, std::string>> provenance;

  /// The two-link parameters with `arm` (0 = A, 1 = B) on the pivot.
  const Parameters& ForPivot(int arm) const noexcept { return arm == 1 && pivot_b ? *pivot_b : parameters; }
  /// True when both pivots share one parameter set.
  bool SharesOnePivotModel() const noexcept { return !pivot_b || *pivot_b == parameters; }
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
  /// Optional in files (a missing field reads 0, a field at 0 is not written): the terms a real
  /// robot may add to eq. (7), off by default.
  bool optional = false;
};
using ParameterField = QuantityField<Parameters>;
using LimitField = QuantityField<Limits>;

/// The parameters in the order files list them.
inline constexpr std::array<ParameterField, 20> kParameterFields = {{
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
    {"Ia", &Parameters::Ia, Unit::kKilogramMeter2, Bounds::NonNegative().PlausibleUpTo(kMaxInertia),
     "armature: rotor inertia reflected through the gear (I_m n^2), on the elbow", true},
    {"e1", &Parameters::e1, Unit::kMeter, Bounds::Any().PlausibleUpTo(kMaxLength),
     "centre of mass of link 1 off its axis (counter-clockwise side)", true},
    {"e2", &Parameters::e2, Unit::kMeter, Bounds::Any().PlausibleUpTo(kMaxLength),
     "centre of mass of link 2 off its axis (counter-clockwise side)", true},
    {"Td", &Parameters::Td, Unit::kSecond, Bounds::Between(0.0, 10.0), "drive torque lag (first-order time constant)", true},
    {"o1", &Parameters::o1, Unit::kRadian, Bounds::Between(-M_PI, M_PI), "theta1 sensor offset (it reads theta1 + o1)", true},
    {"o2", &Parameters::o2, Unit::kRadian, Bounds::Between(-M_PI, M_PI), "theta2 sensor offset (it reads theta2 + o2)", true},
}};

/// The limits in the order files list them.
inline constexpr std::array<LimitField, 4> kLimitFields = {{
    {"voltage", &Limits::voltage, Unit::kVolt, Bounds::Positive().PlausibleUpTo(kMaxVoltage),
     "largest |v_r| the motor driver accepts"},
    {"elbow_speed", &Limits::elbow_speed, Unit::kRadianPerSecond, Bounds::Positive().PlausibleUpTo(kMaxSpeed),
     "largest |theta2_dot| of the elbow drive"},
    {"theta2", &Limits::theta2, Unit::kRadian, Bounds::Between(0.0, M_PI, true, false),
     "largest |theta2| before the mechanical stop"},
    {"no_load_speed", &Limits::no_load_speed, Unit::kRadianPerSecond, Bounds::NonNegative().PlausibleUpTo(kMaxSpeed),
     "torque-speed line: the elbow speed where the drive's voltage along the motion reaches 0", true},
}};

template <class Self, class V>
void Parameters::VisitFields(Self& self, V& v) {
  for (const ParameterField& f : kParameterFields) {
    if (f.optional && OmitsZeroOptional<V>::value && self.*f.member == 0.0) continue;
    v.Quantity(f.name, self.*f.member, f.unit, f.bounds, f.meaning, f.optional);
  }
}

template <class Self, class V>
void Limits::VisitFields(Self& self, V& v) {
  for (const LimitField& f : kLimitFields) {
    if (f.optional && OmitsZeroOptional<V>::value && self.*f.member == 0.0) continue;
    v.Quantity(f.name, self.*f.member, f.unit, f.bounds, f.meaning, f.optional);
  }
}

/// The field of Parameters called `name` in files ("m1", "Ia"), or null for another name.
inline const ParameterField* FindParameterField(std::string_view name) noexcept {
  for (const ParameterField& f : kParameterFields)
    if (name == f.name) return &f;
  return nullptr;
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

/// The same physical robot held by its other arm: the links exchange their masses, inertias and
/// lengths, each centre of mass is measured from the other end (lc1' = l2 − lc2, lc2' = l1 − lc1)
/// and its offset changes side (e1' = −e2, e2' = −e1); friction at the pivot, the elbow, the
/// drive and g stay. The sensor offsets follow SwapArms's angles: o1' = o1 + o2, o2' = −o2.
/// Flipped(Flipped(p)) == p up to rounding. The paper (and brachio by default, for a model
/// without `pivot_b`) uses the same parameters for both pivots, which is this only for a robot
/// symmetric about its elbow (docs/model.md, "Two arms").
Parameters Flipped(const Parameters& p) noexcept;

/// The parameters with arm B on the pivot of a robot whose arm-A parameters `a_nominal` (with
/// `b_nominal` its pivot B) became `a` (drawn, identified): model::Flipped(a), plus whatever
/// b_nominal differs from Flipped(a_nominal) by (0 for a consistent pair), field by field. One
/// body: a changed mass of arm B is link 2 of one pivot and link 1 of the other.
Parameters PivotBAfter(const Parameters& a_nominal, const Parameters& b_nominal, const Parameters& a) noexcept;

/// Checks that `b` can be the same robot as `a` held by its other arm: lengths exchanged (l1 of
/// one is l2 of the other), the same K, g and drive lag. Throws InputError(source, where + field).
void ValidatePivotPair(const Parameters& a, const Parameters& b, const std::string& source,
                       const std::string& where = "pivot_b.");

/// Validate() of a whole model: its parameters, its pivot_b (and that it is the same robot,
/// ValidatePivotPair) and its limits; `where` is the prefix of the model's fields ("" in a model
/// file, "model." in a config). With `for_laws`, ValidateForTargetDynamics of each pivot too.
void Validate(const RobotModel& model, const std::string& source, const std::string& where, bool for_laws);

/// Every parameter as text that reads back exactly ("%.17g" each, space separated): the 14 of
/// eq. (7) as always, then each optional term that is not 0 as "name=value", so that a key
/// (a cache's, a results file's) made before the terms existed is unchanged.
std::string ParametersKey(const Parameters& p);

/// Checks that every limit is positive and plausible, and the θ2 limit ≤ π. Throws InputError
/// naming where + the field ("limits.voltage").
void Validate(const Limits& limits, const std::string& source, const std::string& where = "limits.");

/// The `parameters:` and `limits:` maps a model file and a controller config's model section
/// share, described once.
template <class Self, class V>
void VisitParametersAndLimits(Self& model, V& v) {
  v.Group("parameters", ReferenceOnly("the two-link parameters of eq. (7), SI units, with arm A on the pivot"),
          [&] { Parameters::VisitFields(model.parameters, v); });
  v.OptionalGroup("pivot_b",
                  "the two-link parameters with arm B on the pivot, for arms that differ (absent: the same as parameters)",
                  model.pivot_b);
  v.Group("limits", ReferenceOnly("the drive's and the joints' limits"), [&] { Limits::VisitFields(model.limits, v); });
}

}  // namespace brachio::model
