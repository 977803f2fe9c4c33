#include "brachio/model/parameters.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "brachio/common/error.h"
#include "common/yaml_io.h"

namespace brachio::model {

double Parameters::ControllabilityNumerator() const noexcept {
  return 0.5 * (m1 * lc1 * lc1 + m1 * e1 * e1 + I1 + m2 * l1 * l1 - m2 * lc2 * lc2 - m2 * e2 * e2 - I2);
}

bool Parameters::operator==(const Parameters& o) const noexcept {
  return m1 == o.m1 && m2 == o.m2 && I1 == o.I1 && I2 == o.I2 && l1 == o.l1 && l2 == o.l2 &&
         lc1 == o.lc1 && lc2 == o.lc2 && d1 == o.d1 && d2 == o.d2 && c1 == o.c1 && c2 == o.c2 &&
         K == o.K && g == o.g && Ia == o.Ia && e1 == o.e1 && e2 == o.e2 && Td == o.Td && o1 == o.o1 && o2 == o.o2;
}

bool Limits::operator==(const Limits& o) const noexcept {
  return voltage == o.voltage && elbow_speed == o.elbow_speed && theta2 == o.theta2 && no_load_speed == o.no_load_speed;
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
  for (const auto& [e, l, name] : {std::tuple{p.e1, p.l1, "e1"}, std::tuple{p.e2, p.l2, "e2"}}) {
    if (std::abs(e) > l) {
      throw InputError(source, where + name,
                       fmt::format("|{}| = {} m exceeds the link's length {} m (a centre of mass that far off the axis is "
                                   "a typo or a wrong unit)",
                                   name, FormatNumber(std::abs(e)), FormatNumber(l)));
    }
  }
  // Mass matrix positive definite for every θ2: m22 > 0 and det M > 0. With A = m1 rc1² + I1,
  // B = m2 rc2² + I2 (rc the centre of mass's distance, the offsets e included), k = m2 l1 rc2 and
  // δ2 = atan2(e2, lc2), det M = A B + m2 l1² I2 + k² sin²(θ2 + δ2) + Ia m11 (l2 does not enter),
  // at least A B + m2 l1² I2.
  const double m22 = p.m2 * p.lc2 * p.lc2 + p.m2 * p.e2 * p.e2 + p.I2;
  if (!(m22 > 0.0)) {
    throw InputError(source, where + "I2",
                     "m2*lc2^2 + I2 must be > 0 (link 2 needs inertia about the elbow)");
  }
  const double det_least = (p.m1 * p.lc1 * p.lc1 + p.m1 * p.e1 * p.e1 + p.I1) * m22 + p.m2 * p.l1 * p.l1 * p.I2;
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

Parameters Flipped(const Parameters& p) noexcept {
  Parameters f = p;
  f.m1 = p.m2;
  f.m2 = p.m1;
  f.I1 = p.I2;
  f.I2 = p.I1;
  f.l1 = p.l2;
  f.l2 = p.l1;
  // Link 2's centre of mass seen from its own end (the new pivot), and link 1's from the elbow;
  // the axis reverses, and so does the side the offset is on.
  f.lc1 = p.l2 - p.lc2;
  f.lc2 = p.l1 - p.lc1;
  f.e1 = -p.e2;
  f.e2 = -p.e1;
  // The sensors measure the new angles θ1' = θ1 + θ2 + π and θ2' = −θ2 (SwapArms).
  f.o1 = p.o1 + p.o2;
  f.o2 = -p.o2;
  return f;
}

Parameters PivotBAfter(const Parameters& a_nominal, const Parameters& b_nominal, const Parameters& a) noexcept {
  const Parameters nominal_flipped = Flipped(a_nominal);
  Parameters b = Flipped(a);
  for (const ParameterField& f : kParameterFields) b.*f.member += b_nominal.*f.member - nominal_flipped.*f.member;
  return b;
}

void ValidatePivotPair(const Parameters& a, const Parameters& b, const std::string& source, const std::string& where) {
  const auto same = [](double x, double y) { return std::abs(x - y) <= 1e-9 * std::max(std::abs(x), std::abs(y)); };
  const struct {
    const char* field;
    double value, expected;
    const char* what;
  } checks[] = {{"l1", b.l1, a.l2, "parameters.l2 (arm B's length)"},
                {"l2", b.l2, a.l1, "parameters.l1 (arm A's length)"},
                {"K", b.K, a.K, "parameters.K (one drive)"},
                {"g", b.g, a.g, "parameters.g"},
                {"Td", b.Td, a.Td, "parameters.Td (one drive)"}};
  for (const auto& c : checks) {
    if (!same(c.value, c.expected)) {
      throw InputError(source, where + c.field,
                       fmt::format("{} differs from {} = {} (the same robot held by its other arm)", FormatNumber(c.value),
                                   c.what, FormatNumber(c.expected)));
    }
  }
}

void Validate(const RobotModel& model, const std::string& source, const std::string& where, bool for_laws) {
  Validate(model.parameters, source, where + "parameters.");
  if (for_laws) ValidateForTargetDynamics(model.parameters, source, where + "parameters.");
  if (model.pivot_b) {
    Validate(*model.pivot_b, source, where + "pivot_b.");
    ValidatePivotPair(model.parameters, *model.pivot_b, source, where + "pivot_b.");
    if (for_laws) ValidateForTargetDynamics(*model.pivot_b, source, where + "pivot_b.");
  }
  Validate(model.limits, source, where + "limits.");
}

std::string ParametersKey(const Parameters& p) {
  std::string key = fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}",
                                p.m1, p.m2, p.I1, p.I2, p.l1, p.l2, p.lc1, p.lc2, p.d1, p.d2, p.c1, p.c2, p.K, p.g);
  for (const ParameterField& f : kParameterFields) {
    if (f.optional && p.*f.member != 0.0) key += fmt::format(" {}={:.17g}", f.name, p.*f.member);
  }
  return key;
}

void Validate(const Limits& limits, const std::string& source, const std::string& where) {
  yaml::CheckFields(limits, source, where);
}

}  // namespace brachio::model
