#include "brachio/model/parameters.h"

#include <fmt/format.h>

#include <cmath>

#include "brachio/common/error.h"
#include "common/yaml_io.h"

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

void Validate(const Parameters& p, const std::string& source, const std::string& where) {
  yaml::CheckFields(p, source, where);
  if (p.lc1 > p.l1) {
    throw InputError(source, where + "lc1",
                     fmt::format("lc1 = {} m exceeds l1 = {} m (the centre of mass lies on the link)",
                                 FormatNumber(p.lc1), FormatNumber(p.l1)));
  }
  if (p.lc2 > p.l2) {
    throw InputError(source, where + "lc2",
                     fmt::format("lc2 = {} m exceeds l2 = {} m (the centre of mass lies on the link)",
                                 FormatNumber(p.lc2), FormatNumber(p.l2)));
  }
  // Mass matrix positive definite for every θ2: m22 > 0 and det M > 0. With A = m1 lc1² + I1 and
  // k = m2 l1 lc2, det M = A m22 + m2 l1² I2 + k² sin²θ2 (l2 does not enter), least at θ2 = 0.
  const double m22 = p.m2 * p.lc2 * p.lc2 + p.I2;
  if (!(m22 > 0.0)) {
    throw InputError(source, where + "I2",
                     "m2*lc2^2 + I2 must be > 0 (link 2 needs inertia about the elbow)");
  }
  const double det_least = (p.m1 * p.lc1 * p.lc1 + p.I1) * m22 + p.m2 * p.l1 * p.l1 * p.I2;
  if (!(det_least > 0.0)) {
    throw InputError(source, where + "I1",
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

void Validate(const Limits& limits, const std::string& source, const std::string& where) {
  yaml::CheckFields(limits, source, where);
}

}  // namespace brachio::model
