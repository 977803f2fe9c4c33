// Physics tests of brachio::model: the inertia matrix, the equations of motion of eq. (7)
// against an independent Lagrangian derivation, the controllability term of eq. (6), the
// kinematics of the free gripper (eq. 3) and the ladder start pose (docs/conventions.md).

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <random>
#include <string>
#include <vector>

#include "test_models.h"
#include "brachio/common/error.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/model/parameters.h"

namespace {

using brachio::testing::Load;
using brachio::testing::Presets;
using brachio::testing::StateSampler;

using brachio::model::Matrix2;
using brachio::model::Parameters;
using brachio::model::State;
using brachio::model::Vector2;

// ---------------------------------------------------------------------------------------------
// Independent reference: the Lagrangian of two rigid links built from link kinematics, in a
// scalar type T so that q can be complex for complex-step differentiation. Nothing here calls
// the library; only the parameter values are read from the preset.
// ---------------------------------------------------------------------------------------------
namespace reference {

using C = std::complex<double>;
constexpr double kStep = 1e-30;  // complex step: f'(x) = Im f(x + ih)/h, no cancellation error

template <typename T>
struct Vec2 {
  T x, y;
};

// Centre-of-mass positions of the two links (pivot at the origin, angles from the downward
// vertical, counter-clockwise positive).
// A centre of mass lc along its link's axis u = (sin φ, −cos φ) and e across it, on the
// counter-clockwise side n = (cos φ, sin φ).
template <typename T>
Vec2<T> CentreOfMass1(const Parameters& p, T th1, T /*th2*/) {
  return {p.lc1 * std::sin(th1) + p.e1 * std::cos(th1), -p.lc1 * std::cos(th1) + p.e1 * std::sin(th1)};
}
template <typename T>
Vec2<T> CentreOfMass2(const Parameters& p, T th1, T th2) {
  return {p.l1 * std::sin(th1) + p.lc2 * std::sin(th1 + th2) + p.e2 * std::cos(th1 + th2),
          -p.l1 * std::cos(th1) - p.lc2 * std::cos(th1 + th2) + p.e2 * std::sin(th1 + th2)};
}
template <typename T>
Vec2<T> Gripper(const Parameters& p, T th1, T th2) {
  return {p.l1 * std::sin(th1) + p.l2 * std::sin(th1 + th2),
          -p.l1 * std::cos(th1) - p.l2 * std::cos(th1 + th2)};
}

// Velocity Jacobians ∂c_i/∂q of the centres of mass, columns (∂/∂θ1, ∂/∂θ2), written out by
// hand from the positions above. ReferenceJacobiansMatchComplexStep checks them by complex step.
template <typename T>
std::array<std::array<T, 2>, 2> Jacobian1(const Parameters& p, T th1, T /*th2*/) {
  const T c1 = std::cos(th1), s1 = std::sin(th1);
  return {{{p.lc1 * c1 - p.e1 * s1, T(0.0)}, {p.lc1 * s1 + p.e1 * c1, T(0.0)}}};
}
template <typename T>
std::array<std::array<T, 2>, 2> Jacobian2(const Parameters& p, T th1, T th2) {
  const T c12 = std::cos(th1 + th2), s12 = std::sin(th1 + th2);
  const T x2 = p.lc2 * c12 - p.e2 * s12, y2 = p.lc2 * s12 + p.e2 * c12;
  return {{{p.l1 * std::cos(th1) + x2, x2}, {p.l1 * std::sin(th1) + y2, y2}}};
}

// Kinetic energy T = Σ ½ m_i |v_ci|² + ½ I_i ω_i² + ½ Ia θ̇2² with ω1 = θ̇1, ω2 = θ̇1 + θ̇2 (the
// last term the drive's rotor turning n θ̇2 against its stator, reflected: the armature) is
// ½ q̇ᵀ M q̇ with M = Σ m_i J_iᵀ J_i + I1 e1 e1ᵀ + I2 (1,1)(1,1)ᵀ + Ia e2 e2ᵀ.
template <typename T>
std::array<std::array<T, 2>, 2> Inertia(const Parameters& p, T th1, T th2) {
  const auto j1 = Jacobian1(p, th1, th2);
  const auto j2 = Jacobian2(p, th1, th2);
  std::array<std::array<T, 2>, 2> m{};
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      m[a][b] = p.m1 * (j1[0][a] * j1[0][b] + j1[1][a] * j1[1][b]) +
                p.m2 * (j2[0][a] * j2[0][b] + j2[1][a] * j2[1][b]);
    }
  }
  const double w1[2] = {1.0, 0.0};  // ∂ω1/∂q̇
  const double w2[2] = {1.0, 1.0};  // ∂ω2/∂q̇
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) m[a][b] += p.I1 * w1[a] * w1[b] + p.I2 * w2[a] * w2[b];
  }
  m[1][1] += p.Ia;
  return m;
}

// Kinetic energy evaluated directly as Σ ½ m |v_c|² + ½ I ω² (not through M).
double Kinetic(const Parameters& p, const State& x) {
  const auto j1 = Jacobian1(p, x[0], x[1]);
  const auto j2 = Jacobian2(p, x[0], x[1]);
  const double v1x = j1[0][0] * x[2] + j1[0][1] * x[3], v1y = j1[1][0] * x[2] + j1[1][1] * x[3];
  const double v2x = j2[0][0] * x[2] + j2[0][1] * x[3], v2y = j2[1][0] * x[2] + j2[1][1] * x[3];
  const double w1 = x[2], w2 = x[2] + x[3];
  return 0.5 * p.m1 * (v1x * v1x + v1y * v1y) + 0.5 * p.m2 * (v2x * v2x + v2y * v2y) +
         0.5 * p.I1 * w1 * w1 + 0.5 * p.I2 * w2 * w2 + 0.5 * p.Ia * x[3] * x[3];
}

// Potential V = g (m1 y_c1 + m2 y_c2): zero with both centres of mass at the pivot height.
template <typename T>
T Potential(const Parameters& p, T th1, T th2) {
  return p.g * (p.m1 * CentreOfMass1(p, th1, th2).y + p.m2 * CentreOfMass2(p, th1, th2).y);
}

struct Terms {
  double m[2][2];
  double dm[2][2][2];  // dm[a][b][k] = ∂M_ab/∂q_k
  double b[2];         // Coriolis/centrifugal vector
  double k[2];         // gravity ∂V/∂q
};

Terms Evaluate(const Parameters& p, const State& x) {
  Terms t{};
  const auto m = Inertia(p, x[0], x[1]);
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) t.m[a][b] = m[a][b];
  }
  for (int k = 0; k < 2; ++k) {
    const C th1(x[0], k == 0 ? kStep : 0.0);
    const C th2(x[1], k == 1 ? kStep : 0.0);
    const auto mc = Inertia(p, th1, th2);
    for (int a = 0; a < 2; ++a) {
      for (int b = 0; b < 2; ++b) t.dm[a][b][k] = mc[a][b].imag() / kStep;
    }
    t.k[k] = Potential(p, th1, th2).imag() / kStep;
  }
  // B_i = Σ_jk Γ_ijk q̇_j q̇_k, Γ_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i).
  const double qd[2] = {x[2], x[3]};
  for (int i = 0; i < 2; ++i) {
    double sum = 0.0;
    for (int j = 0; j < 2; ++j) {
      for (int k = 0; k < 2; ++k) {
        const double gamma = 0.5 * (t.dm[i][j][k] + t.dm[i][k][j] - t.dm[j][k][i]);
        sum += gamma * qd[j] * qd[k];
      }
    }
    t.b[i] = sum;
  }
  return t;
}

// q̈ = M⁻¹ (τ − B − k − D q̇ − C s), τ = (0, K v), by Cramer's rule.
std::array<double, 2> Acceleration(const Parameters& p, const State& x, double v, const Vector2& s) {
  const Terms t = Evaluate(p, x);
  const double f0 = -t.b[0] - t.k[0] - p.d1 * x[2] - p.c1 * s[0];
  const double f1 = p.K * v - t.b[1] - t.k[1] - p.d2 * x[3] - p.c2 * s[1];
  const double det = t.m[0][0] * t.m[1][1] - t.m[0][1] * t.m[1][0];
  return {{(t.m[1][1] * f0 - t.m[0][1] * f1) / det, (t.m[0][0] * f1 - t.m[1][0] * f0) / det}};
}

}  // namespace reference

double MaxAbs(const Matrix2& m) { return m.cwiseAbs().maxCoeff(); }

// Every preset, and two with the optional terms of a real robot on: the paper's robot with its
// centres of mass off their links (2 cm, −3 cm) and an armature of a fifth of its m22, and
// AcroMonk with the offsets its URDF has (5.8 and 8.8 mm) and an armature.
std::vector<std::pair<std::string, Parameters>> Cases() {
  std::vector<std::pair<std::string, Parameters>> cases;
  for (const std::string& name : Presets()) cases.emplace_back(name, Load(name));
  Parameters table1 = Load("table1");
  table1.e1 = 0.02;
  table1.e2 = -0.03;
  table1.Ia = 0.2 * (table1.m2 * table1.lc2 * table1.lc2 + table1.I2);
  cases.emplace_back("table1 with offsets and armature", table1);
  Parameters acromonk = Load("acromonk");
  acromonk.e1 = 0.0058;
  acromonk.e2 = 0.0088;
  acromonk.Ia = 0.003;
  cases.emplace_back("acromonk with offsets and armature", acromonk);
  return cases;
}

// ---------------------------------------------------------------------------------------------

TEST(MassMatrix, SymmetricPositiveDefiniteAtRandomStatesForEveryPreset) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(12345);
    for (int n = 0; n < 1000; ++n) {
      const State x = sampler.Next();
      const Matrix2 m = brachio::model::MassMatrix(p, x[1]);
      // Symmetry is structural (m12 and m21 are the same expression): exact.
      ASSERT_EQ(m(0, 1), m(1, 0));
      Eigen::SelfAdjointEigenSolver<Matrix2> eig(m);
      const double lo = eig.eigenvalues().minCoeff();
      const double hi = eig.eigenvalues().maxCoeff();
      // Positive definite with margin: the smallest eigenvalue must exceed rounding noise of the
      // largest (1e-12 relative) by far; the physical lower bound is of order 1e-2 kg·m².
      ASSERT_GT(lo, 1e-6 * hi) << "theta2 = " << x[1];
      ASSERT_GT(m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0), 0.0);
    }
  }
}

TEST(ReferenceDerivation, HandWrittenJacobiansMatchComplexStepOfPositions) {
  // The reference's own velocity Jacobians are checked against the positions, so that the
  // reference rests on the positions alone.
  const Parameters p = Load("table1");
  StateSampler sampler(7);
  for (int n = 0; n < 200; ++n) {
    const State x = sampler.Next();
    const auto j1 = reference::Jacobian1(p, x[0], x[1]);
    const auto j2 = reference::Jacobian2(p, x[0], x[1]);
    for (int k = 0; k < 2; ++k) {
      const reference::C th1(x[0], k == 0 ? reference::kStep : 0.0);
      const reference::C th2(x[1], k == 1 ? reference::kStep : 0.0);
      const auto c1 = reference::CentreOfMass1(p, th1, th2);
      const auto c2 = reference::CentreOfMass2(p, th1, th2);
      // Complex step is exact to rounding; 1e-14 m/rad is a few ulps of the 0.5 m lengths.
      EXPECT_NEAR(c1.x.imag() / reference::kStep, j1[0][k], 1e-14);
      EXPECT_NEAR(c1.y.imag() / reference::kStep, j1[1][k], 1e-14);
      EXPECT_NEAR(c2.x.imag() / reference::kStep, j2[0][k], 1e-14);
      EXPECT_NEAR(c2.y.imag() / reference::kStep, j2[1][k], 1e-14);
    }
  }
}

TEST(Dynamics, AgreesWithIndependentLagrangianDerivationAtRandomStates) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(2024);
    for (int n = 0; n < 1000; ++n) {
      const State x = sampler.Next();
      const double v = sampler.Uniform(-10.0, 10.0);
      const Vector2 s(sampler.Sign(), sampler.Sign());
      const reference::Terms ref = reference::Evaluate(p, x);

      // All comparisons at 1e-9 relative to the natural scale of each quantity: both sides are
      // rounding-exact (complex step has no truncation error), so any real discrepancy (a wrong
      // sign, factor or term) shows up at order 1, far above 1e-9.
      const Matrix2 m = brachio::model::MassMatrix(p, x[1]);
      const double m_scale = MaxAbs(m);
      for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 2; ++b) ASSERT_NEAR(m(a, b), ref.m[a][b], 1e-9 * m_scale);
      }

      const Vector2 b = brachio::model::CoriolisCentrifugal(p, x);
      const double b_scale = m_scale * x.tail<2>().squaredNorm();
      ASSERT_NEAR(b[0], ref.b[0], 1e-9 * b_scale);
      ASSERT_NEAR(b[1], ref.b[1], 1e-9 * b_scale);

      const Vector2 k = brachio::model::Gravity(p, x.head<2>());
      const double k_scale = p.g * (p.m1 * p.lc1 + p.m2 * (p.l1 + p.lc2));
      ASSERT_NEAR(k[0], ref.k[0], 1e-9 * k_scale);
      ASSERT_NEAR(k[1], ref.k[1], 1e-9 * k_scale);

      // Energies: T from Σ ½ m |v_c|² + ½ I ω², V from the heights.
      const double e_scale = 0.5 * m_scale * x.tail<2>().squaredNorm() + k_scale;
      ASSERT_NEAR(brachio::model::KineticEnergy(p, x), reference::Kinetic(p, x), 1e-9 * e_scale);
      ASSERT_NEAR(brachio::model::PotentialEnergy(p, x.head<2>()),
                  reference::Potential(p, x[0], x[1]), 1e-9 * e_scale);

      // Forward dynamics with the voltage and the Coulomb friction signs. The scale is the size
      // of the forces being balanced times the largest entry of M⁻¹ (bounded by 1/λ_min(M)).
      const auto qdd_ref = reference::Acceleration(p, x, v, s);
      const Vector2 qdd = brachio::model::ForwardDynamics(p, x, v, s);
      const double det = ref.m[0][0] * ref.m[1][1] - ref.m[0][1] * ref.m[1][0];
      const double force_scale = b_scale + k_scale + p.d1 * std::abs(x[2]) +
                                 p.d2 * std::abs(x[3]) + p.c1 + p.c2 + p.K * std::abs(v);
      const double qdd_scale = force_scale * m_scale / det;
      ASSERT_NEAR(qdd[0], qdd_ref[0], 1e-9 * qdd_scale) << "state " << x.transpose();
      ASSERT_NEAR(qdd[1], qdd_ref[1], 1e-9 * qdd_scale) << "state " << x.transpose();
    }
  }
}

TEST(Dynamics, NonCoulombForceAndFrictionTermsComposeTheEquationOfMotion) {
  // M q̈ + B + k + D q̇ + C s = (0, K v): the library's pieces satisfy eq. (7) with its own q̈.
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(99);
    for (int n = 0; n < 200; ++n) {
      const State x = sampler.Next();
      const double v = sampler.Uniform(-10.0, 10.0);
      const Vector2 s(sampler.Sign(), sampler.Sign());
      const Vector2 qdd = brachio::model::ForwardDynamics(p, x, v, s);
      const Vector2 lhs = brachio::model::MassMatrix(p, x[1]) * qdd +
                          brachio::model::CoriolisCentrifugal(p, x) +
                          brachio::model::Gravity(p, x.head<2>()) +
                          brachio::model::ViscousFriction(p, x.tail<2>()) +
                          brachio::model::CoulombFriction(p, s);
      // Scale: the largest term of the balance, |M||q̈| plus the forces (N·m).
      const double scale = MaxAbs(brachio::model::MassMatrix(p, x[1])) *
                               (qdd.cwiseAbs().sum() + x.tail<2>().squaredNorm()) +
                           p.g * (p.m1 + 2.0 * p.m2) * p.l1 + p.K * std::abs(v) + p.c1 + p.c2 +
                           (p.d1 + p.d2) * x.tail<2>().cwiseAbs().maxCoeff();
      // Residual of a 2×2 solve: rounding only, 1e-12 of that scale.
      EXPECT_NEAR(lhs[0], 0.0, 1e-12 * scale);
      EXPECT_NEAR(lhs[1], p.K * v, 1e-12 * scale);
      // The viscous and Coulomb pieces are D q̇ and C s exactly.
      EXPECT_EQ(brachio::model::ViscousFriction(p, x.tail<2>())[1], p.d2 * x[3]);
      EXPECT_EQ(brachio::model::CoulombFriction(p, s)[0], p.c1 * s[0]);
    }
  }
}

TEST(MassMatrix, InverseIsTheInverse) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(3);
    for (int n = 0; n < 200; ++n) {
      const double th2 = sampler.Next()[1];
      const Matrix2 prod =
          brachio::model::MassMatrix(p, th2) * brachio::model::InverseMassMatrix(p, th2);
      // Condition number of M is below 1e3 for these presets: 1e-12 covers the rounding.
      EXPECT_LT((prod - Matrix2::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

// The fused terms the right-hand side uses are the separate functions' values: M exactly (the
// same expressions), M⁻¹ and the passive force to rounding.
TEST(Dynamics, FusedTermsEqualTheSeparateFunctions) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(77);
    for (int n = 0; n < 500; ++n) {
      const State x = sampler.Next();
      const brachio::model::DynamicsTerms t = brachio::model::Terms(p, x);
      ASSERT_EQ(t.mass, brachio::model::MassMatrix(p, x[1]));
      const Matrix2 inverse = brachio::model::InverseMassMatrix(p, x[1]);
      ASSERT_LT((t.inverse_mass - inverse).cwiseAbs().maxCoeff(), 1e-14 * MaxAbs(inverse));
      const Vector2 h = brachio::model::NonCoulombForce(p, x, 0.0);
      ASSERT_LT((t.passive_force - h).cwiseAbs().maxCoeff(), 1e-13 * (1.0 + h.cwiseAbs().maxCoeff()));
    }
  }
}

TEST(Controllability, NumeratorIsConfigurationIndependentAndGivesTheGain) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    const double numerator = p.ControllabilityNumerator();
    StateSampler sampler(11);
    double lo = 1e300, hi = -1e300;
    for (int n = 0; n < 1000; ++n) {
      const double th2 = sampler.Next()[1];
      const Matrix2 m = brachio::model::MassMatrix(p, th2);
      const double value = 0.5 * m(0, 0) - m(0, 1);
      lo = std::min(lo, value);
      hi = std::max(hi, value);
      // m11/2 − m12 from the matrix, against the closed form: rounding of entries of size
      // MaxAbs(M), so 1e-13 of that.
      ASSERT_NEAR(value, numerator, 1e-13 * MaxAbs(m));
      const Matrix2 n_inv = brachio::model::InverseMassMatrix(p, th2);
      const double det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
      // n12 + n22/2 = (m11/2 − m12)/det M, relative rounding 1e-12.
      ASSERT_NEAR(n_inv(0, 1) + 0.5 * n_inv(1, 1), numerator / det,
                  1e-12 * std::abs(numerator / det));
    }
    // Independent of θ2: the spread over 1000 configurations is pure rounding.
    EXPECT_LE(hi - lo, 1e-13 * (std::abs(numerator) + 1.0));
    EXPECT_NE(numerator, 0.0);  // every preset is controllable (eq. 6)
  }
}

TEST(Controllability, NumeratorMatchesIndependentInertia) {
  // Same statement with the reference M, so the closed form is checked independently.
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(5);
    for (int n = 0; n < 100; ++n) {
      const State x = sampler.Next();
      const auto m = reference::Inertia(p, x[0], x[1]);
      // Rounding of the reference M entries (≤ about 3 kg·m²): 1e-12 kg·m².
      EXPECT_NEAR(0.5 * m[0][0] - m[0][1], p.ControllabilityNumerator(), 1e-12);
    }
  }
}

TEST(Kinematics, GripperDistanceAndAngleArePolarCoordinates) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(21);
    for (int n = 0; n < 1000; ++n) {
      State x = sampler.Next();
      // Keep |θ2| < 3 rad: for |θ2| > π the gripper sits at angle θ + π (cos(θ2/2) < 0), and near
      // ±π r → 0 and the angle is undefined.
      x[1] = sampler.Uniform(-3.0, 3.0);
      const Vector2 g = brachio::model::GripperPosition(p, x.head<2>());
      const brachio::model::Polar polar = brachio::model::PolarCoordinates(p, x);
      // Distance: rounding of 0.5 m lengths, 1e-12 m.
      ASSERT_NEAR(g.norm(), polar.r, 1e-12);
      // Independent reference position.
      const auto gr = reference::Gripper(p, x[0], x[1]);
      ASSERT_NEAR(g[0], gr.x, 1e-12);
      ASSERT_NEAR(g[1], gr.y, 1e-12);
      // θ from the downward vertical: p = r (sin θ, −cos θ). Compare modulo 2π. Tolerance 1e-11
      // rad: atan2 of coordinates with 1e-16 m error at r ≥ 2l cos(1.5) = 0.07 m.
      const double angle = std::atan2(g[0], -g[1]);
      const double diff = std::remainder(angle - polar.theta, 2.0 * M_PI);
      ASSERT_NEAR(diff, 0.0, 1e-11) << "state " << x.transpose();
      ASSERT_EQ(polar.theta, x[0] + 0.5 * x[1]);
      ASSERT_EQ(polar.theta_dot, x[2] + 0.5 * x[3]);
      ASSERT_EQ(brachio::model::PolarAngle(x), x[0] + 0.5 * x[1]);
      ASSERT_EQ(brachio::model::PolarRate(x), x[2] + 0.5 * x[3]);
    }
  }
}

TEST(Kinematics, ElbowPositionIsEndOfLinkOne) {
  const Parameters p = Load("table1");
  StateSampler sampler(8);
  for (int n = 0; n < 100; ++n) {
    const State x = sampler.Next();
    const Vector2 e = brachio::model::ElbowPosition(p, x.head<2>());
    // Rounding of 0.5 m lengths.
    EXPECT_NEAR(e.norm(), p.l1, 1e-12);
    EXPECT_NEAR(e[0], p.l1 * std::sin(x[0]), 1e-12);
    EXPECT_NEAR(e[1], -p.l1 * std::cos(x[0]), 1e-12);
    // The free gripper is l2 from the elbow.
    EXPECT_NEAR((brachio::model::GripperPosition(p, x.head<2>()) - e).norm(), p.l2, 1e-12);
  }
}

TEST(Kinematics, GripperVelocityIsCentralDifferenceAlongTheMotion) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(31);
    const double h = 1e-5;  // s, along the straight-line motion q(t) = q + t q̇
    for (int n = 0; n < 1000; ++n) {
      const State x = sampler.Next();
      const Vector2 q = x.head<2>(), qd = x.tail<2>();
      const Vector2 fd = (brachio::model::GripperPosition(p, q + h * qd) -
                          brachio::model::GripperPosition(p, q - h * qd)) /
                         (2.0 * h);
      const Vector2 v = brachio::model::GripperVelocity(p, x);
      // Central difference error: truncation h²/6 |p'''| ≤ h²/6 (l1 + l2)(2|q̇|)³ ≈ 1.3e-7 at the
      // largest rates; rounding 1e-16·1 m/h = 1e-11. Tolerance 3e-7 m/s.
      ASSERT_NEAR(v[0], fd[0], 3e-7);
      ASSERT_NEAR(v[1], fd[1], 3e-7);
      // And the Jacobian times q̇ is exactly the velocity (same function by contract).
      const Vector2 jv = brachio::model::GripperJacobian(p, q) * qd;
      ASSERT_NEAR((jv - v).norm(), 0.0, 1e-12);
    }
  }
}

TEST(Kinematics, PolarRatesMatchFiniteDifferences) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    StateSampler sampler(41);
    const double h = 1e-6;  // s
    for (int n = 0; n < 1000; ++n) {
      State x = sampler.Next();
      x[1] = sampler.Uniform(-3.0, 3.0);  // away from the kink of r = 2l|cos(θ2/2)| at ±π
      const Vector2 q = x.head<2>(), qd = x.tail<2>();
      const Vector2 gp = brachio::model::GripperPosition(p, q + h * qd);
      const Vector2 gm = brachio::model::GripperPosition(p, q - h * qd);
      const double r_fd = (gp.norm() - gm.norm()) / (2.0 * h);
      const double th_fd =
          std::remainder(std::atan2(gp[0], -gp[1]) - std::atan2(gm[0], -gm[1]), 2.0 * M_PI) /
          (2.0 * h);
      const brachio::model::Polar polar = brachio::model::PolarCoordinates(p, x);
      // Truncation h²/6·|r'''| ≤ 1e-12·(10 rad/s)³ ≈ 1e-9; rounding ≈ 1e-16/h/r ≈ 1e-9
      // at r ≥ 0.07 m. Tolerance 1e-7 (m/s and rad/s).
      ASSERT_NEAR(polar.r_dot, r_fd, 1e-7) << "state " << x.transpose();
      ASSERT_NEAR(polar.theta_dot, th_fd, 1e-7) << "state " << x.transpose();
    }
  }
}

TEST(LadderStart, MatchesPublishedPoseForSixtyCentimetreSpacing) {
  for (const std::string& name : brachio::testing::PaperPresets()) {
    SCOPED_TRACE(name);
    const Parameters p = Load(name);
    ASSERT_EQ(p.l1, 0.5);
    ASSERT_EQ(p.l2, 0.5);
    const State x = brachio::model::LadderStartState(p, 0.6);
    // docs/conventions.md prints 4 decimals, so the rounding is at most 5e-5: tolerance 1e-4 rad.
    EXPECT_NEAR(x[0], -0.6435, 1e-4);
    EXPECT_NEAR(x[1], -1.8546, 1e-4);
    EXPECT_EQ(x[2], 0.0);  // at rest
    EXPECT_EQ(x[3], 0.0);
    // Free gripper on the bar behind, at the pivot's height: rounding of 0.5 m lengths, 1e-12 m.
    const Vector2 g = brachio::model::GripperPosition(p, x.head<2>());
    EXPECT_NEAR(g[0], -0.6, 1e-12);
    EXPECT_NEAR(g[1], 0.0, 1e-12);
    // Bars at the pivot's height sit at θ = −π/2 (behind).
    EXPECT_NEAR(brachio::model::PolarAngle(x), -0.5 * M_PI, 1e-12);
    // The elbow hangs below the bars (the physical posture, not the mirror one above them).
    EXPECT_LT(brachio::model::ElbowPosition(p, x.head<2>())[1], 0.0);
  }
}

TEST(LadderStart, GripperLandsOnBarForOtherSpacings) {
  const Parameters p = Load("table1");
  for (double d : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    SCOPED_TRACE(d);
    const State x = brachio::model::LadderStartState(p, d);
    const Vector2 g = brachio::model::GripperPosition(p, x.head<2>());
    // Rounding of 0.5 m lengths.
    EXPECT_NEAR(g[0], -d, 1e-12);
    EXPECT_NEAR(g[1], 0.0, 1e-12);
    EXPECT_LT(brachio::model::ElbowPosition(p, x.head<2>())[1], 0.0);
    EXPECT_LT(x[1], 0.0);
  }
}

}  // namespace

namespace {

// --- the kinematic identities' one home (model/dynamics.h) -----------------------------------

// The two-bar pose with the free gripper ahead is the mirror of the one behind, the gripper on
// the bar at the pivot's height, the elbow below, at rest; the ladder start is the pose behind.
TEST(TwoBarPose, GripperOnTheBarEitherSideWithTheElbowBelow) {
  const Parameters p = Load("table1");
  for (const double d : {0.1, 0.34, 0.6, 0.9}) {
    for (const double side : {-1.0, 1.0}) {
      SCOPED_TRACE(side * d);
      const State x = brachio::model::TwoBarPose(p, side * d);
      const Vector2 g = brachio::model::GripperPosition(p, x.head<2>());
      EXPECT_NEAR(g[0], side * d, 1e-12);  // rounding of 0.5 m lengths
      EXPECT_NEAR(g[1], 0.0, 1e-12);
      EXPECT_LT(brachio::model::ElbowPosition(p, x.head<2>())[1], 0.0);
      EXPECT_EQ(x[2], 0.0);
      EXPECT_EQ(x[3], 0.0);
      EXPECT_EQ(x[1] > 0.0, side > 0.0);  // the elbow bends toward the far bar
    }
    const State behind = brachio::model::TwoBarPose(p, -d), ahead = brachio::model::TwoBarPose(p, d);
    EXPECT_EQ(ahead[0], -behind[0]);  // exact mirror
    EXPECT_EQ(ahead[1], -behind[1]);
    EXPECT_EQ(brachio::model::LadderStartState(p, d), behind);
  }
}

// The arm swap keeps every point of the arm where it is: the new link 1 hangs from the old free
// gripper, so the old pivot is the new free gripper and the elbow stays put; twice is the
// identity (up to 2π in θ1); velocities map so that the points' velocities are kept too.
TEST(SwapArms, KeepsEveryPointOfTheArmAndIsAnInvolution) {
  const Parameters p = Load("table1");
  StateSampler sampler(77);
  for (int n = 0; n < 1000; ++n) {
    const State x = sampler.Next();
    const State y = brachio::model::SwapArms(x);
    const Vector2 old_gripper = brachio::model::GripperPosition(p, x.head<2>());
    // Positions relative to the new pivot (the old free gripper).
    const Vector2 new_elbow = old_gripper + brachio::model::ElbowPosition(p, y.head<2>());
    const Vector2 new_gripper = old_gripper + brachio::model::GripperPosition(p, y.head<2>());
    // Rounding of 0.5 m lengths through a few trigonometric evaluations: 1e-12 m.
    EXPECT_NEAR((new_elbow - brachio::model::ElbowPosition(p, x.head<2>())).norm(), 0.0, 1e-12);
    EXPECT_NEAR(new_gripper.norm(), 0.0, 1e-12);  // the old pivot
    // Velocities: the new free gripper (the old pivot, fixed) moves relative to the new pivot
    // (the old free gripper) at v(old pivot) − v(old gripper) = −v_old.
    const Vector2 v_old = brachio::model::GripperVelocity(p, x);
    const Vector2 v_new = brachio::model::GripperVelocity(p, y);
    EXPECT_NEAR((v_old + v_new).norm(), 0.0, 1e-11);  // rates up to 10 rad/s: 1e-11 m/s
    EXPECT_GT(y[0], -M_PI);
    EXPECT_LE(y[0], M_PI);
    const State back = brachio::model::SwapArms(y);
    EXPECT_NEAR(std::remainder(back[0] - x[0], 2.0 * M_PI), 0.0, 1e-12);
    EXPECT_EQ(back[1], x[1]);
    EXPECT_NEAR(back[2], x[2], 1e-12);
    EXPECT_EQ(back[3], x[3]);
  }
  EXPECT_EQ(brachio::model::WrapAngle(M_PI), M_PI);   // (−π, π]: π stays
  EXPECT_EQ(brachio::model::WrapAngle(-M_PI), M_PI);  // −π becomes π
  EXPECT_NEAR(brachio::model::WrapAngle(7.0), 7.0 - 2.0 * M_PI, 1e-15);
}

// r = 2l|cos(θ2/2)| is the gripper's distance from the pivot, and its slope is the derivative
// in θ2 (central differences away from the kink at ±π).
TEST(PolarRadius, IsTheGripperDistanceAndItsSlopeTheDerivative) {
  const Parameters p = Load("table1");
  for (double th2 = -3.0; th2 <= 3.0; th2 += 0.1) {
    EXPECT_NEAR(brachio::model::PolarRadius(p, th2), brachio::model::GripperPosition(p, Vector2(0.3, th2)).norm(), 1e-12);
    const double h = 1e-6;
    const double fd = (brachio::model::PolarRadius(p, th2 + h) - brachio::model::PolarRadius(p, th2 - h)) / (2.0 * h);
    // Truncation h²/6·l ≈ 1e-13, rounding 1e-16/h ≈ 1e-10: 1e-8.
    EXPECT_NEAR(brachio::model::PolarRadiusSlope(p, th2), fd, 1e-8) << th2;
  }
}

// n12 + n22/2 from the inverse mass matrix, and (m11/2 − m12)/det M, for every preset; it is
// how much an elbow impulse changes θ̇.
TEST(PolarControlGain, IsNTwelvePlusHalfNTwentyTwo) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    for (double th2 = -3.0; th2 <= 3.0; th2 += 0.25) {
      const Matrix2 n = brachio::model::InverseMassMatrix(p, th2);
      const Matrix2 m = brachio::model::MassMatrix(p, th2);
      const double gain = brachio::model::PolarControlGain(p, th2);
      EXPECT_EQ(gain, n(0, 1) + 0.5 * n(1, 1));
      EXPECT_NEAR(gain, p.ControllabilityNumerator() / m.determinant(), 1e-12 * std::abs(gain));
    }
  }
}

TEST(Reach, BarsStrictlyWithinTheArmsLengthAreReachable) {
  const Parameters p = Load("table1");
  EXPECT_TRUE(brachio::model::Reachable(p, 0.6));
  EXPECT_TRUE(brachio::model::Reachable(p, 0.999));
  for (const double d : {0.0, -0.1, 1.0, 1.2, std::nan(""), HUGE_VAL}) {
    EXPECT_FALSE(brachio::model::Reachable(p, d)) << d;
    try {
      brachio::model::RequireReachable(p, d, "file.yaml", "ladder.spacing");
      ADD_FAILURE() << "accepted " << d;
    } catch (const brachio::InputError& e) {
      EXPECT_EQ(e.source(), "file.yaml");
      EXPECT_EQ(e.field(), "ladder.spacing");
      EXPECT_NE(e.message().find("unreachable"), std::string::npos) << e.what();
    }
  }
}

// The same robot held by its other arm (model::Flipped): with the arm swap's coordinates
// (SwapArms) every point of the arm stays where it is and moves as before relative to the new
// pivot (the old free gripper), so the kinetic energy is the old one seen from a frame moving
// with the old gripper, T − M v_cm·v_g + ½ M |v_g|², and the potential energy (zero at the
// pivot's height) differs by the whole weight times the new pivot's height. Checked against the
// independent reference, offsets and armature included.
TEST(Flipped, IsTheSameRobotHeldByItsOtherArm) {
  for (const auto& [name, p] : Cases()) {
    SCOPED_TRACE(name);
    const Parameters f = brachio::model::Flipped(p);
    const double mass = p.m1 + p.m2;
    StateSampler sampler(31);
    for (int n = 0; n < 500; ++n) {
      const State x = sampler.Next();
      const State y = brachio::model::SwapArms(x);
      const auto j1 = reference::Jacobian1(p, x[0], x[1]);
      const auto j2 = reference::Jacobian2(p, x[0], x[1]);
      Vector2 momentum = Vector2::Zero();  // M v_cm
      for (int r = 0; r < 2; ++r) {
        momentum[r] = p.m1 * (j1[r][0] * x[2] + j1[r][1] * x[3]) + p.m2 * (j2[r][0] * x[2] + j2[r][1] * x[3]);
      }
      const Vector2 vg = brachio::model::GripperVelocity(p, x);
      const double t = reference::Kinetic(p, x) - momentum.dot(vg) + 0.5 * mass * vg.squaredNorm();
      // Rounding of energies up to a few hundred J: 1e-12 relative.
      ASSERT_NEAR(reference::Kinetic(f, y), t, 1e-12 * (1.0 + t));
      ASSERT_NEAR(brachio::model::KineticEnergy(f, y), t, 1e-11 * (1.0 + t));
      const double height = brachio::model::GripperPosition(p, x.head<2>())[1];  // the new pivot
      const double v = reference::Potential(p, x[0], x[1]);
      ASSERT_NEAR(reference::Potential(f, y[0], y[1]), v - mass * p.g * height, 1e-12 * (1.0 + std::abs(v)));
      ASSERT_NEAR(brachio::model::PotentialEnergy(f, y.head<2>()), v - mass * p.g * height, 1e-11 * (1.0 + std::abs(v)));
    }
    const Parameters back = brachio::model::Flipped(f);
    for (const auto& field : brachio::model::ParameterFields()) {
      EXPECT_NEAR(back.*field.member, p.*field.member, 1e-15 * (1.0 + std::abs(p.*field.member))) << field.name;
    }
  }
}

// The armature adds to m22 alone, so the controllability numerator m11/2 − m12 is unchanged and
// the elbow drives θ less (det M grows).
TEST(Armature, AddsToM22AloneAndWeakensTheElbowsHoldOnTheOutput) {
  Parameters p = Load("table1");
  const double numerator = p.ControllabilityNumerator();
  const double gain = brachio::model::PolarControlGain(p, 0.3);
  const Matrix2 m = brachio::model::MassMatrix(p, 0.3);
  p.Ia = 0.05;
  const Matrix2 with = brachio::model::MassMatrix(p, 0.3);
  EXPECT_EQ(with(0, 0), m(0, 0));
  EXPECT_EQ(with(0, 1), m(0, 1));
  EXPECT_NEAR(with(1, 1) - m(1, 1), 0.05, 1e-15);
  EXPECT_EQ(p.ControllabilityNumerator(), numerator);
  EXPECT_LT(std::abs(brachio::model::PolarControlGain(p, 0.3)), std::abs(gain));
}

}  // namespace
