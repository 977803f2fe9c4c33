#include "brachio/model/dynamics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "brachio/common/error.h"

namespace brachio::model {

namespace {

// M(θ2) from cos θ2 and sin θ2. With the offsets e off (0), every product they enter is an exact
// 0 and the sums are those of the on-axis model, bit for bit; the armature Ia adds to m22.
Matrix2 MassFrom(const Parameters& p, double c2, double s2) noexcept {
  const double rc2_squared = p.lc2 * p.lc2 + p.e2 * p.e2;
  const double coupling = p.l1 * p.lc2 * c2 - p.l1 * p.e2 * s2;  // l1 rc2 cos(θ2 + δ2)
  const double m22 = p.m2 * p.lc2 * p.lc2 + p.m2 * p.e2 * p.e2 + p.I2 + p.Ia;
  const double m12 = p.m2 * (rc2_squared + coupling) + p.I2;
  const double m11 = p.m1 * p.lc1 * p.lc1 + p.m1 * p.e1 * p.e1 + p.I1 +
                     p.m2 * (p.l1 * p.l1 + 2.0 * coupling + rc2_squared) + p.I2;
  Matrix2 m;
  m << m11, m12, m12, m22;
  return m;
}

}  // namespace

Matrix2 MassMatrix(const Parameters& p, double theta2) noexcept {
  return MassFrom(p, std::cos(theta2), std::sin(theta2));
}

Matrix2 InverseMassMatrix(const Parameters& p, double theta2) noexcept {
  const Matrix2 m = MassMatrix(p, theta2);
  const double det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
  Matrix2 inv;
  inv << m(1, 1), -m(0, 1), -m(1, 0), m(0, 0);
  return inv / det;
}

Vector2 CoriolisCentrifugal(const Parameters& p, const State& x) noexcept {
  // −m2 l1 rc2 sin(θ2 + δ2)
  const double h = -p.m2 * p.l1 * p.lc2 * std::sin(x[1]) - p.m2 * p.l1 * p.e2 * std::cos(x[1]);
  return Vector2(h * (2.0 * x[2] * x[3] + x[3] * x[3]), -h * x[2] * x[2]);
}

Vector2 Gravity(const Parameters& p, const Vector2& q) noexcept {
  const double s1 = std::sin(q[0]), c1 = std::cos(q[0]);
  const double s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
  return Vector2(p.m1 * p.g * p.lc1 * s1 + p.m2 * p.g * (p.l1 * s1 + p.lc2 * s12) + p.m1 * p.g * p.e1 * c1 +
                     p.m2 * p.g * p.e2 * c12,
                 p.m2 * p.g * p.lc2 * s12 + p.m2 * p.g * p.e2 * c12);
}

Vector2 ViscousFriction(const Parameters& p, const Vector2& qdot) noexcept {
  return Vector2(p.d1 * qdot[0], p.d2 * qdot[1]);
}

Vector2 CoulombFriction(const Parameters& p, const Vector2& sign) noexcept {
  return Vector2(p.c1 * sign[0], p.c2 * sign[1]);
}

Vector2 VelocitySign(const State& x) noexcept {
  const auto sgn = [](double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); };
  return Vector2(sgn(x[2]), sgn(x[3]));
}

Vector2 NonCoulombForce(const Parameters& p, const State& x, double voltage) noexcept {
  Vector2 h = -CoriolisCentrifugal(p, x) - Gravity(p, x.head<2>()) - ViscousFriction(p, x.tail<2>());
  h[1] += p.K * voltage;
  return h;
}

DynamicsTerms Terms(const Parameters& p, const State& x) noexcept {
  const double s2 = std::sin(x[1]), c2 = std::cos(x[1]);
  const double s1 = std::sin(x[0]), s12 = std::sin(x[0] + x[1]);
  DynamicsTerms t;
  // The on-axis model's expressions; a centre-of-mass offset e adds its own terms (an exact 0
  // when it is 0, so the sums stay bit for bit those of the model without it).
  t.mass = MassFrom(p, c2, s2);
  const double m11 = t.mass(0, 0), m12 = t.mass(0, 1), m22 = t.mass(1, 1);
  const double det = m11 * m22 - m12 * m12;
  t.inverse_mass << m22 / det, -m12 / det, -m12 / det, m11 / det;
  double h = -p.m2 * p.l1 * p.lc2 * s2;  // −m2 l1 rc2 sin(θ2 + δ2)
  double gravity1 = p.m1 * p.g * p.lc1 * s1 + p.m2 * p.g * (p.l1 * s1 + p.lc2 * s12);
  double gravity2 = p.m2 * p.g * p.lc2 * s12;
  if (p.e1 != 0.0 || p.e2 != 0.0) {
    const double c1 = std::cos(x[0]), c12 = std::cos(x[0] + x[1]);
    h -= p.m2 * p.l1 * p.e2 * c2;
    gravity1 += p.m1 * p.g * p.e1 * c1 + p.m2 * p.g * p.e2 * c12;
    gravity2 += p.m2 * p.g * p.e2 * c12;
  }
  t.passive_force[0] = -h * (2.0 * x[2] * x[3] + x[3] * x[3]) - gravity1 - p.d1 * x[2];
  t.passive_force[1] = h * x[2] * x[2] - gravity2 - p.d2 * x[3];
  return t;
}

Vector2 ForwardDynamics(const Parameters& p, const State& x, double voltage,
                        const Vector2& friction_sign) noexcept {
  const DynamicsTerms t = Terms(p, x);
  return t.inverse_mass * (t.passive_force + Vector2(0.0, p.K * voltage) - CoulombFriction(p, friction_sign));
}

double KineticEnergy(const Parameters& p, const State& x) noexcept {
  const Vector2 qdot = x.tail<2>();
  return 0.5 * qdot.dot(MassMatrix(p, x[1]) * qdot);
}

double PotentialEnergy(const Parameters& p, const Vector2& q) noexcept {
  const double c1 = std::cos(q[0]);
  const double c12 = std::cos(q[0] + q[1]);
  return -p.m1 * p.g * p.lc1 * c1 - p.m2 * p.g * (p.l1 * c1 + p.lc2 * c12) + p.m1 * p.g * p.e1 * std::sin(q[0]) +
         p.m2 * p.g * p.e2 * std::sin(q[0] + q[1]);
}

double MechanicalEnergy(const Parameters& p, const State& x) noexcept {
  return KineticEnergy(p, x) + PotentialEnergy(p, x.head<2>());
}

Vector2 ElbowPosition(const Parameters& p, const Vector2& q) noexcept {
  return Vector2(p.l1 * std::sin(q[0]), -p.l1 * std::cos(q[0]));
}

Vector2 GripperPosition(const Parameters& p, const Vector2& q) noexcept {
  const double a = q[0] + q[1];
  return Vector2(p.l1 * std::sin(q[0]) + p.l2 * std::sin(a),
                 -p.l1 * std::cos(q[0]) - p.l2 * std::cos(a));
}

Matrix2 GripperJacobian(const Parameters& p, const Vector2& q) noexcept {
  const double a = q[0] + q[1];
  const double c1 = std::cos(q[0]), s1 = std::sin(q[0]);
  const double ca = std::cos(a), sa = std::sin(a);
  Matrix2 j;
  j << p.l1 * c1 + p.l2 * ca, p.l2 * ca, p.l1 * s1 + p.l2 * sa, p.l2 * sa;
  return j;
}

Vector2 GripperVelocity(const Parameters& p, const State& x) noexcept {
  return GripperJacobian(p, x.head<2>()) * x.tail<2>();
}

double PolarRadius(const Parameters& p, double theta2) noexcept {
  return 2.0 * p.l1 * std::abs(std::cos(0.5 * theta2));
}

double PolarRadiusSlope(const Parameters& p, double theta2) noexcept {
  const double half = 0.5 * theta2;
  return -p.l1 * (std::cos(half) >= 0.0 ? 1.0 : -1.0) * std::sin(half);
}

Polar PolarCoordinates(const Parameters& p, const State& x) noexcept {
  Polar out;
  out.r = PolarRadius(p, x[1]);
  out.r_dot = PolarRadiusSlope(p, x[1]) * x[3];
  out.theta = PolarAngle(x);
  out.theta_dot = PolarRate(x);
  return out;
}

double PolarControlGain(const Parameters& p, double theta2) noexcept {
  const Matrix2 n = InverseMassMatrix(p, theta2);
  return n(0, 1) + 0.5 * n(1, 1);
}

bool Reachable(const Parameters& p, double spacing) noexcept {
  return spacing > 0.0 && spacing < p.l1 + p.l2 && std::isfinite(spacing);
}

bool Reachable(const Parameters& p, const Vector2& offset) noexcept {
  return offset.allFinite() && Reachable(p, offset.norm());
}

void RequireReachable(const Parameters& p, double spacing, const std::string& source, const std::string& field) {
  if (Reachable(p, spacing)) return;
  throw InputError(source, field,
                   fmt::format("{} m is unreachable: expected 0 < d < l1 + l2 = {} m", FormatNumber(spacing),
                               FormatNumber(p.l1 + p.l2)));
}

void RequirePlausibleState(const State& x, const std::string& source, const std::string& field) {
  const bool ok = x.allFinite() && std::abs(x[0]) <= 100.0 && std::abs(x[1]) <= 100.0 && std::abs(x[2]) <= kMaxSpeed &&
                  std::abs(x[3]) <= kMaxSpeed;
  if (ok) return;
  throw InputError(source, field,
                   fmt::format("({}, {}, {}, {}) is implausible (expected finite angles within 100 rad and rates within {} rad/s)",
                               FormatNumber(x[0]), FormatNumber(x[1]), FormatNumber(x[2]), FormatNumber(x[3]),
                               FormatNumber(kMaxSpeed)));
}

DerivedQuantities Derive(const Parameters& p) noexcept {
  const Matrix2 hanging = MassMatrix(p, 0.0);
  const auto det = [](const Matrix2& m) { return m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0); };
  // det M = A B + m2 l1² I2 + k² sin²(θ2 + δ2) + Ia m11(θ2): without an offset or an armature its
  // extremes are at θ2 = 0 and π/2; with them, found on a grid of 0.1° (a report, not a bound).
  double det_min = std::min(det(hanging), det(MassMatrix(p, 0.5 * M_PI)));
  double det_max = std::max(det(hanging), det(MassMatrix(p, 0.5 * M_PI)));
  if (p.e2 != 0.0 || p.Ia != 0.0) {
    for (int i = 0; i < 3600; ++i) {
      const double d = det(MassMatrix(p, -M_PI + i * (2.0 * M_PI / 3600.0)));
      det_min = std::min(det_min, d);
      det_max = std::max(det_max, d);
    }
  }
  DerivedQuantities d;
  d.total_mass = p.m1 + p.m2;
  d.mass_ratio = p.m1 / p.m2;
  d.reach = p.l1 + p.l2;
  d.m22 = hanging(1, 1);
  d.m11_hanging = hanging(0, 0);
  d.m12_hanging = hanging(0, 1);
  d.det_min = det_min;
  d.det_max = det_max;
  d.controllability_numerator = p.ControllabilityNumerator();
  d.controllability_gain_hanging = d.controllability_numerator / det(hanging);
  d.pendulum_frequency_straight = StraightArmPendulumFrequency(p);
  return d;
}

double StraightArmPendulumFrequency(const Parameters& p) noexcept {
  // The arm's first moment about the pivot, |m1 c1 + m2 (l1 u + c2)| with the offsets across it.
  const double along = p.m1 * p.lc1 + p.m2 * (p.l1 + p.lc2), across = p.m1 * p.e1 + p.m2 * p.e2;
  return std::sqrt(p.g * std::hypot(along, across) / MassMatrix(p, 0.0)(0, 0));
}


State TwoBarPose(const Parameters& p, const Vector2& offset) noexcept {
  const double a = std::acos(std::min(1.0, offset.norm() / (p.l1 + p.l2)));
  const double theta = std::atan2(offset[0], -offset[1]);  // the output θ = θ1 + θ2/2 at the bar
  State x;
  if (offset[0] >= 0.0) {
    x << theta - a, 2.0 * a, 0.0, 0.0;
  } else {
    x << theta + a, -2.0 * a, 0.0, 0.0;
  }
  return x;
}

State TwoBarPose(const Parameters& p, double offset) noexcept { return TwoBarPose(p, Vector2(offset, 0.0)); }

State LadderStartState(const Parameters& p, double spacing) noexcept { return TwoBarPose(p, -spacing); }

double WrapAngle(double angle) noexcept {
  const double wrapped = std::remainder(angle, 2.0 * M_PI);  // in [−π, π]
  return wrapped <= -M_PI ? wrapped + 2.0 * M_PI : wrapped;
}

State SwapArms(const State& x) noexcept {
  State out;
  out << WrapAngle(x[0] + x[1] + M_PI), -x[1], x[2] + x[3], -x[3];
  return out;
}

}  // namespace brachio::model
