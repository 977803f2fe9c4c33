#include "brachio/model/parameters.h"

#include <fmt/format.h>

#include <cmath>

#include "brachio/common/error.h"

namespace brachio::model {

double Parameters::ControllabilityNumerator() const noexcept {
  return 0.5 * (m1 * lc1 * lc1 + I1 + m2 * l1 * l1 - m2 * lc2 * lc2 - I2);
}

bool Parameters::operator==(const Parameters& o) const noexcept {
  return m1 == o.m1 && m2 == o.m2 && I1 == o.I1 && I2 == o.I2 && l1 == o.l1 && l2 == o.l2 &&
         lc1 == o.lc1 && lc2 == o.lc2 && d1 == o.d1 && d2 == o.d2 && c1 == o.c1 && c2 == o.c2 &&
         K == o.K && g == o.g;
}

bool Limits::operator==(const Limits& o) const noexcept {
  return voltage == o.voltage && elbow_speed == o.elbow_speed && theta2 == o.theta2;
}

namespace {

void RequireFinite(double value, const char* field, const std::string& source) {
  if (!std::isfinite(value)) throw InputError(source, field, "must be a finite number");
}

void RequirePositive(double value, const char* field, const char* unit, const std::string& source) {
  RequireFinite(value, field, source);
  if (!(value > 0.0)) {
    throw InputError(source, field,
                     fmt::format("must be > 0 {}, got {}", unit, FormatNumber(value)));
  }
}

void RequireNonNegative(double value, const char* field, const char* unit,
                        const std::string& source) {
  RequireFinite(value, field, source);
  if (value < 0.0) {
    throw InputError(source, field,
                     fmt::format("must be >= 0 {}, got {}", unit, FormatNumber(value)));
  }
}

// The plausible range of a robot of this kind (a two-link arm a person can carry, not a crane):
// larger values are a typo or a wrong unit, and would only make the numbers meaningless.
void RequireAtMost(double value, double most, const char* field, const char* unit, const std::string& source) {
  if (value > most) {
    throw InputError(source, field,
                     fmt::format("{} {} is implausible (expected at most {} {})", FormatNumber(value), unit,
                                 FormatNumber(most), unit));
  }
}

}  // namespace

void Validate(const Parameters& p, const std::string& source) {
  RequirePositive(p.m1, "m1", "kg", source);
  RequirePositive(p.m2, "m2", "kg", source);
  RequireNonNegative(p.I1, "I1", "kg*m^2", source);
  RequireNonNegative(p.I2, "I2", "kg*m^2", source);
  RequirePositive(p.l1, "l1", "m", source);
  RequirePositive(p.l2, "l2", "m", source);
  RequireNonNegative(p.lc1, "lc1", "m", source);
  RequireNonNegative(p.lc2, "lc2", "m", source);
  RequireNonNegative(p.d1, "d1", "N*m*s/rad", source);
  RequireNonNegative(p.d2, "d2", "N*m*s/rad", source);
  RequireNonNegative(p.c1, "c1", "N*m", source);
  RequireNonNegative(p.c2, "c2", "N*m", source);
  RequirePositive(p.K, "K", "N*m/V", source);
  RequirePositive(p.g, "g", "m/s^2", source);
  RequireAtMost(p.m1, kMaxMass, "m1", "kg", source);
  RequireAtMost(p.m2, kMaxMass, "m2", "kg", source);
  RequireAtMost(p.I1, kMaxInertia, "I1", "kg*m^2", source);
  RequireAtMost(p.I2, kMaxInertia, "I2", "kg*m^2", source);
  RequireAtMost(p.l1, kMaxLength, "l1", "m", source);
  RequireAtMost(p.l2, kMaxLength, "l2", "m", source);
  RequireAtMost(p.d1, kMaxFriction, "d1", "N*m*s/rad", source);
  RequireAtMost(p.d2, kMaxFriction, "d2", "N*m*s/rad", source);
  RequireAtMost(p.c1, kMaxFriction, "c1", "N*m", source);
  RequireAtMost(p.c2, kMaxFriction, "c2", "N*m", source);
  RequireAtMost(p.K, kMaxTorqueConstant, "K", "N*m/V", source);
  RequireAtMost(p.g, kMaxGravity, "g", "m/s^2", source);
  if (p.lc1 > p.l1) {
    throw InputError(source, "lc1",
                     fmt::format("lc1 = {} m exceeds l1 = {} m (the centre of mass lies on the link)",
                                 FormatNumber(p.lc1), FormatNumber(p.l1)));
  }
  if (p.lc2 > p.l2) {
    throw InputError(source, "lc2",
                     fmt::format("lc2 = {} m exceeds l2 = {} m (the centre of mass lies on the link)",
                                 FormatNumber(p.lc2), FormatNumber(p.l2)));
  }
  // Mass matrix positive definite for every θ2: m22 > 0 and det M > 0. With A = m1 lc1² + I1 and
  // k = m2 l1 lc2, det M = A m22 + m2 l1² I2 + k² sin²θ2 (l2 does not enter), least at θ2 = 0.
  const double m22 = p.m2 * p.lc2 * p.lc2 + p.I2;
  if (!(m22 > 0.0)) {
    throw InputError(source, "I2",
                     "m2*lc2^2 + I2 must be > 0 (link 2 needs inertia about the elbow)");
  }
  const double det_least = (p.m1 * p.lc1 * p.lc1 + p.I1) * m22 + p.m2 * p.l1 * p.l1 * p.I2;
  if (!(det_least > 0.0)) {
    throw InputError(source, "I1",
                     "the mass matrix is singular at theta2 = 0 ((m1*lc1^2 + I1)(m2*lc2^2 + I2) + m2*l1^2*I2 = 0): "
                     "expected I1, I2 or lc1 > 0");
  }
}

void ValidateForTargetDynamics(const Parameters& p, const std::string& source, const std::string& where) {
  if (std::abs(p.l1 - p.l2) > 1e-12 * p.l1) {
    throw InputError(source, where + "l2",
                     fmt::format("l2 = {} m differs from l1 = {} m; the polar output θ = θ1 + θ2/2 "
                                 "(eq. 4) is the gripper's polar angle only for equal links, so the "
                                 "target-dynamics laws need l1 = l2",
                                 FormatNumber(p.l2), FormatNumber(p.l1)));
  }
  const double numerator = p.ControllabilityNumerator();
  const double scale = p.m1 * p.lc1 * p.lc1 + p.I1 + p.m2 * p.l1 * p.l1 + p.m2 * p.lc2 * p.lc2 + p.I2;
  if (!(std::abs(numerator) > 1e-9 * scale)) {
    throw InputError(
        source, where + "controllability",
        fmt::format("m11/2 - m12 = (m1*lc1^2 + I1 + m2*l1^2 - m2*lc2^2 - I2)/2 = {} kg*m^2; eq. (6) "
                    "needs it non-zero so that the elbow can drive theta = theta1 + theta2/2",
                    FormatNumber(numerator)));
  }
}

std::string TargetDynamicsProblem(const Parameters& p) {
  try {
    ValidateForTargetDynamics(p, "", "");
  } catch (const InputError& e) {
    return e.field() + ": " + e.message();
  }
  return "";
}

void Validate(const Limits& limits, const std::string& source) {
  RequirePositive(limits.voltage, "limits.voltage", "V", source);
  RequirePositive(limits.elbow_speed, "limits.elbow_speed", "rad/s", source);
  RequirePositive(limits.theta2, "limits.theta2", "rad", source);
  RequireAtMost(limits.voltage, kMaxVoltage, "limits.voltage", "V", source);
  RequireAtMost(limits.elbow_speed, kMaxSpeed, "limits.elbow_speed", "rad/s", source);
  if (limits.theta2 > M_PI) {
    throw InputError(source, "limits.theta2",
                     fmt::format("must be <= pi rad (180 deg), got {} rad", FormatNumber(limits.theta2)));
  }
}

}  // namespace brachio::model
