// Tests of brachio::control: the target-dynamics laws (eqs. 2, 8, 9) and the voltage sources.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "test_models.h"
#include "brachio/common/error.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"

namespace {

using brachio::testing::Load;
using brachio::testing::Presets;
using brachio::testing::StateSampler;

using brachio::control::EnergyPumping;
using brachio::control::TargetDynamics;
using brachio::control::TargetDynamicsLaw;
using brachio::model::Parameters;
using brachio::model::State;
using brachio::model::Vector2;

double PolarAcceleration(const Vector2& qdd) { return qdd[0] + 0.5 * qdd[1]; }

// The size of the terms the law cancels: the zero-voltage output acceleration and the target.
double CancellationScale(const Parameters& p, const State& x, const Vector2& s, double target) {
  return 1.0 + std::abs(target) +
         std::abs(PolarAcceleration(brachio::model::ForwardDynamics(p, x, 0.0, s)));
}

TEST(LadderLaw, PlantEqualsControllerGivesHarmonicOutputAtRandomStates) {
  for (const std::string& name : Presets()) {
    SCOPED_TRACE(name);
    const Parameters p = Load(name);
    const double omega = 3.36;
    const TargetDynamicsLaw law(p, TargetDynamics::Ladder(omega));
    StateSampler sampler(101);
    double worst = 0.0;
    for (int n = 0; n < 1000; ++n) {
      const State x = sampler.Next();
      const Vector2 s(sampler.Sign(), sampler.Sign());
      const double v = law.Voltage(x, s);
      const double theta_ddot = PolarAcceleration(brachio::model::ForwardDynamics(p, x, v, s));
      const double target = -omega * omega * (x[0] + 0.5 * x[1]);
      const double scale = CancellationScale(p, x, s, target);
      worst = std::max(worst, std::abs(theta_ddot - target) / scale);
      // Exact cancellation up to rounding of the cancelled terms: 1e-10 relative.
      ASSERT_NEAR(theta_ddot, target, 1e-10 * scale) << "state " << x.transpose();
    }
    RecordProperty("worst_relative_error_" + name, std::to_string(worst));
  }
}

TEST(LadderLaw, StateSignOverloadUsesVelocitySigns) {
  const Parameters p = Load("table1");
  const TargetDynamicsLaw law(p, TargetDynamics::Ladder(3.36));
  StateSampler sampler(5);
  for (int n = 0; n < 100; ++n) {
    State x = sampler.Next();
    if (n % 4 == 0) x[2] = 0.0;  // sgn 0 = 0
    if (n % 4 == 1) x[3] = 0.0;
    const Vector2 s(x[2] > 0 ? 1.0 : (x[2] < 0 ? -1.0 : 0.0), x[3] > 0 ? 1.0 : (x[3] < 0 ? -1.0 : 0.0));
    EXPECT_EQ(law.Voltage(x), law.Voltage(x, s));  // same computation, bit for bit
  }
}

TEST(LadderLaw, VoltageMatchesExpandedFormOfEquationEight) {
  // v = [−ω²θ + (n11 + n21/2)(B1 + k1 + d1 θ̇1 + c1 s1)] / (K (n12 + n22/2))
  //     + (B2 + k2 + d2 θ̇2 + c2 s2)/K, with B, k and n written out from Table 1's equations.
  for (const std::string& name : Presets()) {
    SCOPED_TRACE(name);
    const Parameters p = Load(name);
    const double omega = 3.36;
    const TargetDynamicsLaw law(p, TargetDynamics::Ladder(omega));
    StateSampler sampler(202);
    for (int n = 0; n < 500; ++n) {
      const State x = sampler.Next();
      const Vector2 s(sampler.Sign(), sampler.Sign());
      const double c2 = std::cos(x[1]);
      const double m11 = p.m1 * p.lc1 * p.lc1 + p.I1 +
                         p.m2 * (p.l1 * p.l1 + 2.0 * p.l1 * p.lc2 * c2 + p.lc2 * p.lc2) + p.I2;
      const double m12 = p.m2 * (p.lc2 * p.lc2 + p.l1 * p.lc2 * c2) + p.I2;
      const double m22 = p.m2 * p.lc2 * p.lc2 + p.I2;
      const double det = m11 * m22 - m12 * m12;
      const double n11 = m22 / det, n12 = -m12 / det, n21 = -m12 / det, n22 = m11 / det;
      const double hh = -p.m2 * p.l1 * p.lc2 * std::sin(x[1]);
      const double b1 = hh * (2.0 * x[2] * x[3] + x[3] * x[3]);
      const double b2 = -hh * x[2] * x[2];
      const double k1 = p.m1 * p.g * p.lc1 * std::sin(x[0]) +
                        p.m2 * p.g * (p.l1 * std::sin(x[0]) + p.lc2 * std::sin(x[0] + x[1]));
      const double k2 = p.m2 * p.g * p.lc2 * std::sin(x[0] + x[1]);
      const double theta = x[0] + 0.5 * x[1];
      const double term1 = (-omega * omega * theta +
                            (n11 + 0.5 * n21) * (b1 + k1 + p.d1 * x[2] + p.c1 * s[0])) /
                           (p.K * (n12 + 0.5 * n22));
      const double term2 = (b2 + k2 + p.d2 * x[3] + p.c2 * s[1]) / p.K;
      const double expected = term1 + term2;
      // The two forms differ by rounding of the larger of the two terms: 1e-10 relative.
      const double scale = 1.0 + std::abs(term1) + std::abs(term2);
      ASSERT_NEAR(law.Voltage(x, s), expected, 1e-10 * scale);
    }
  }
}

TEST(LadderLaw, MismatchedControllerModelDoesNotCancelExactly) {
  // The law uses the controller's model: with a different plant the output acceleration is not
  // the target. Checks that the law really evaluates its own model (not the plant's).
  const Parameters plant = Load("table1");
  const Parameters controller = Load("ladder-tuned");
  const TargetDynamicsLaw law(controller, TargetDynamics::Ladder(3.36));
  EXPECT_EQ(law.controller_model(), controller);
  StateSampler sampler(17);
  int mismatched = 0;
  for (int n = 0; n < 100; ++n) {
    const State x = sampler.Next();
    const Vector2 s(1.0, 1.0);
    const double v = law.Voltage(x, s);
    const double target = -3.36 * 3.36 * (x[0] + 0.5 * x[1]);
    const double with_controller =
        PolarAcceleration(brachio::model::ForwardDynamics(controller, x, v, s));
    const double with_plant = PolarAcceleration(brachio::model::ForwardDynamics(plant, x, v, s));
    // Exact under the controller's own model (1e-10 relative, as above) ...
    ASSERT_NEAR(with_controller, target, 1e-10 * CancellationScale(controller, x, s, target));
    // ... and off by far more than rounding under the plant (the masses differ by 5%).
    if (std::abs(with_plant - target) > 1e-6 * CancellationScale(plant, x, s, target)) ++mismatched;
  }
  EXPECT_GT(mismatched, 90);
}

TEST(SwingUpTarget, AccelerationIsHarmonicPlusVelocityEnergyPumping) {
  StateSampler sampler(303);
  for (int n = 0; n < 1000; ++n) {
    const double omega = sampler.Uniform(1.0, 6.0);
    const double ke = sampler.Uniform(0.01, 1.0);
    const double ratio = sampler.Uniform(0.5, 1.5);
    const double theta = sampler.Uniform(-3.0, 3.0);
    const double theta_dot = sampler.Uniform(-10.0, 10.0);
    const TargetDynamics t = TargetDynamics::SwingUp(omega, ke, ratio);
    EXPECT_EQ(t.pumping, EnergyPumping::kVelocity);  // the default is the correct eq. (9) form
    const double e = 0.5 * theta_dot * theta_dot + 0.5 * omega * omega * theta * theta;
    const double e_star = ratio * 0.5 * omega * omega * (M_PI / 2) * (M_PI / 2);
    const double expected = -omega * omega * theta - ke * (e - e_star) * theta_dot;
    const double scale = omega * omega * std::abs(theta) + ke * (e + e_star) * std::abs(theta_dot);
    // Same arithmetic in a different order: 1e-13 relative to the size of the terms.
    ASSERT_NEAR(t.Acceleration(theta, theta_dot), expected, 1e-13 * scale);

    // The printed eq. (10) form multiplies the K_e term by θ instead.
    const TargetDynamics printed =
        TargetDynamics::SwingUp(omega, ke, ratio, EnergyPumping::kPrintedEq10);
    const double expected_printed = -omega * omega * theta - ke * (e - e_star) * theta;
    const double scale_printed = omega * omega * std::abs(theta) + ke * (e + e_star) * std::abs(theta);
    ASSERT_NEAR(printed.Acceleration(theta, theta_dot), expected_printed, 1e-13 * scale_printed);

    // Pseudo-energy helper.
    ASSERT_NEAR(brachio::control::PseudoEnergy(omega, theta, theta_dot), e, 1e-14 * e);
  }
}

TEST(SwingUpTarget, PseudoEnergyRateAlongTargetIsMinusKeExcessThetaDotSquared) {
  // Along θ̈ = θ̈*(θ, θ̇): dĒ/dt = θ̇ θ̈ + ω² θ θ̇, analytically. For the eq. (9) form it must equal
  // −K_e (Ē − Ē*) θ̇², so Ē moves toward Ē* whenever θ̇ ≠ 0.
  StateSampler sampler(404);
  int printed_wrong_way = 0;
  for (int n = 0; n < 1000; ++n) {
    const double omega = sampler.Uniform(1.0, 6.0);
    const double ke = sampler.Uniform(0.01, 1.0);
    const double ratio = 1.1;
    const double theta = sampler.Uniform(-2.0, 2.0);
    const double theta_dot = sampler.Uniform(-10.0, 10.0);
    const TargetDynamics t = TargetDynamics::SwingUp(omega, ke, ratio);
    const double e = brachio::control::PseudoEnergy(omega, theta, theta_dot);
    const double e_dot =
        theta_dot * t.Acceleration(theta, theta_dot) + omega * omega * theta * theta_dot;
    const double expected = -ke * (e - t.energy_target) * theta_dot * theta_dot;
    // The ω²θθ̇ terms cancel: rounding relative to |θ̇|·ω²|θ| + |expected|.
    const double scale = std::abs(theta_dot) * omega * omega * std::abs(theta) + std::abs(expected);
    ASSERT_NEAR(e_dot, expected, 1e-12 * scale);
    // Convergence: dĒ/dt has the sign of Ē* − Ē.
    if (std::abs(theta_dot) > 1e-3 && std::abs(e - t.energy_target) > 1e-6) {
      ASSERT_GT(e_dot * (t.energy_target - e), 0.0);
    }
    // The printed form's rate −K_e (Ē − Ē*) θ θ̇ has the sign of −θθ̇, not of Ē* − Ē.
    const TargetDynamics printed = TargetDynamics::SwingUp(omega, ke, ratio, EnergyPumping::kPrintedEq10);
    const double e_dot_printed =
        theta_dot * printed.Acceleration(theta, theta_dot) + omega * omega * theta * theta_dot;
    if (e_dot_printed * (t.energy_target - e) < 0.0) ++printed_wrong_way;
  }
  // Half of the random points move the wrong way under the printed form (about 500 of 1000).
  EXPECT_GT(printed_wrong_way, 300);
}

TEST(SwingUpLaw, ClosedLoopPseudoEnergyRateUnderMatchedPlant) {
  // Plant = controller: the plant's own θ̈ under the swing-up voltage gives
  // dĒ/dt = −K_e (Ē − Ē*) θ̇².
  for (const std::string& name : Presets()) {
    SCOPED_TRACE(name);
    const Parameters p = Load(name);
    const double omega = 3.36, ke = 0.47;
    const TargetDynamics target = TargetDynamics::SwingUp(omega, ke, 1.1);
    const TargetDynamicsLaw law(p, target);
    StateSampler sampler(505);
    for (int n = 0; n < 500; ++n) {
      State x = sampler.Next();
      x[2] = sampler.Uniform(-3.0, 3.0);
      x[3] = sampler.Uniform(-3.0, 3.0);
      const Vector2 s(sampler.Sign(), sampler.Sign());
      const double v = law.Voltage(x, s);
      const double theta = x[0] + 0.5 * x[1], theta_dot = x[2] + 0.5 * x[3];
      const double theta_ddot = PolarAcceleration(brachio::model::ForwardDynamics(p, x, v, s));
      const double e = brachio::control::PseudoEnergy(omega, theta, theta_dot);
      const double e_dot = theta_dot * theta_ddot + omega * omega * theta * theta_dot;
      const double expected = -ke * (e - target.energy_target) * theta_dot * theta_dot;
      const double target_acc = target.Acceleration(theta, theta_dot);
      // θ̈ is exact to 1e-10 of the cancelled terms (as in the ladder test), times |θ̇|.
      const double scale = std::abs(theta_dot) * CancellationScale(p, x, s, target_acc) +
                           std::abs(theta_dot) * omega * omega * std::abs(theta);
      ASSERT_NEAR(e_dot, expected, 1e-10 * scale);
    }
  }
}

TEST(TargetDynamicsFactories, SwingUpEnergyTargetIsRatioTimesNominal) {
  for (double omega : {1.0, 3.36, 4.2}) {
    for (double ratio : {0.9, 1.0, 1.1}) {
      const TargetDynamics t = TargetDynamics::SwingUp(omega, 0.47, ratio);
      const double nominal = 0.5 * omega * omega * (M_PI / 2.0) * (M_PI / 2.0);
      // Closed form evaluated in a different order: a few ulps, 1e-14 relative.
      EXPECT_NEAR(t.energy_target, ratio * nominal, 1e-14 * nominal);
      EXPECT_NEAR(brachio::control::NominalPseudoEnergy(omega), nominal, 1e-14 * nominal);
      EXPECT_EQ(t.omega, omega);
      EXPECT_EQ(t.ke, 0.47);
    }
  }
  // Ē*_nom is the pseudo-energy of the ladder orbit θ = −(π/2) cos ωt at t = 0 (θ̇ = 0).
  EXPECT_NEAR(brachio::control::NominalPseudoEnergy(3.36),
              brachio::control::PseudoEnergy(3.36, -M_PI / 2.0, 0.0), 1e-14 * 14.0);
  const TargetDynamics ladder = TargetDynamics::Ladder(3.36);
  EXPECT_EQ(ladder.omega, 3.36);
  EXPECT_EQ(ladder.ke, 0.0);
  // With K_e = 0 the target is the pure oscillator at any (θ, θ̇), exact.
  EXPECT_EQ(ladder.Acceleration(0.7, 5.0), -3.36 * 3.36 * 0.7);
}

// --- Voltage sources ------------------------------------------------------------------------

const State kAnyState = (State() << 0.3, -0.2, 1.0, -2.0).finished();
const Vector2 kAnySign(1.0, -1.0);
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(VoltageSources, ZeroAndStepAreConstant) {
  const brachio::control::ZeroVoltage zero;
  const brachio::control::StepVoltage step(2.5);
  for (double t : {0.0, 0.1, 1.0, 100.0}) {
    EXPECT_EQ(zero.Voltage(t, kAnyState, kAnySign), 0.0);
    EXPECT_EQ(step.Voltage(t, kAnyState, kAnySign), 2.5);
  }
  EXPECT_EQ(zero.NextBreakpoint(0.0), kInf);
  EXPECT_EQ(step.NextBreakpoint(0.0), kInf);
  EXPECT_FALSE(zero.IsFeedback());
  EXPECT_FALSE(step.IsFeedback());
  EXPECT_FALSE(step.ReadsFrictionSign(0));
  EXPECT_FALSE(step.ReadsFrictionSign(1));
}

TEST(VoltageSources, SineIsAmplitudeTimesSinTwoPiFT) {
  const double amplitude = 3.0, hz = 0.75;
  const brachio::control::SineVoltage sine(amplitude, hz);
  for (int i = 0; i <= 400; ++i) {
    const double t = 0.01 * i;
    // Same formula, rounding of sin at arguments up to 20 rad: 1e-14·amplitude.
    EXPECT_NEAR(sine.Voltage(t, kAnyState, kAnySign), amplitude * std::sin(2.0 * M_PI * hz * t),
                1e-14 * amplitude);
  }
  // Quarter period is the peak, half period a zero (period 1/0.75 s): rounding of π, 1e-14.
  EXPECT_NEAR(sine.Voltage(1.0 / (4.0 * hz), kAnyState, kAnySign), amplitude, 1e-14 * amplitude);
  EXPECT_NEAR(sine.Voltage(1.0 / (2.0 * hz), kAnyState, kAnySign), 0.0, 1e-14 * amplitude);
  // Breakpoints at the quarter periods (1/3 s here), where v is at a zero or a peak.
  EXPECT_NEAR(sine.NextBreakpoint(0.3), 1.0 / (4.0 * hz), 1e-15);
  EXPECT_NEAR(sine.NextBreakpoint(1.0 / (4.0 * hz)), 2.0 / (4.0 * hz), 1e-15);
}

TEST(VoltageSources, TableInterpolatesLinearlyAndHoldsEnds) {
  const brachio::control::TableVoltage table({0.5, 1.0, 2.0}, {1.0, 3.0, -1.0}, "test-table");
  auto v = [&](double t) { return table.Voltage(t, kAnyState, kAnySign); };
  // Before the first node: the first value; after the last: the last value. Exact.
  EXPECT_EQ(v(0.0), 1.0);
  EXPECT_EQ(v(0.49), 1.0);
  EXPECT_EQ(v(2.5), -1.0);
  EXPECT_EQ(v(100.0), -1.0);
  // At the nodes: the node values (rounding of the weight 0 or 1: exact to 1e-15 V).
  EXPECT_NEAR(v(0.5), 1.0, 1e-15);
  EXPECT_NEAR(v(1.0), 3.0, 1e-15);
  EXPECT_NEAR(v(2.0), -1.0, 1e-15);
  // Between nodes, linear: midpoints and a quarter point; rounding of one interpolation, 1e-14 V.
  EXPECT_NEAR(v(0.75), 2.0, 1e-14);
  EXPECT_NEAR(v(1.5), 1.0, 1e-14);
  EXPECT_NEAR(v(1.25), 2.0, 1e-14);
  // Continuity at a node from both sides (a kink, not a jump): 1e-9 change over 1e-10 s.
  EXPECT_NEAR(v(1.0 - 1e-10), v(1.0 + 1e-10), 1e-9);
  // Breakpoints: the first node strictly after t, then +inf after the last.
  EXPECT_EQ(table.NextBreakpoint(0.0), 0.5);
  EXPECT_EQ(table.NextBreakpoint(0.5), 1.0);
  EXPECT_EQ(table.NextBreakpoint(0.7), 1.0);
  EXPECT_EQ(table.NextBreakpoint(1.0), 2.0);
  EXPECT_EQ(table.NextBreakpoint(2.0), kInf);
  EXPECT_EQ(table.NextBreakpoint(5.0), kInf);
}

// Finite times so far apart that their difference overflows: the voltage between stays finite
// and linear. fuzz_voltage_csv's finite-voltage check found NaN just before the second row of a
// table from -1.7e308 s to 1.7e308 s; fuzz/corpus/voltage_csv/regress-huge-span.csv.
// Times beyond the plausible bounds (|t| <= 1e6 s) are refused, so a table from -1.7e308 s to
// 1.7e308 s (whose span overflows to inf, and whose weights were inf/inf) never reaches Voltage;
// a table across the whole plausible range interpolates finitely up to its last row.
TEST(VoltageSources, TableSpanningMostOfTheDoublesIsRefusedAndTheWidestAllowedStaysFinite) {
  const double big = 1.7e308;
  EXPECT_THROW(brachio::control::TableVoltage({-big, big}, {1.0, 3.0}, "huge-span"), brachio::InputError);
  const double widest = 1e6;
  const brachio::control::TableVoltage table({-widest, widest}, {1.0, 3.0}, "widest");
  auto v = [&](double t) { return table.Voltage(t, kAnyState, kAnySign); };
  EXPECT_EQ(v(0.0), 2.0);
  EXPECT_NEAR(v(widest / 2), 2.5, 1e-15);
  EXPECT_NEAR(v(std::nextafter(widest, 0.0)), 3.0, 1e-12);
  EXPECT_NEAR(v(std::nextafter(-widest, 0.0)), 1.0, 1e-12);
}

TEST(VoltageSources, TableRejectsBadRows) {
  using brachio::control::TableVoltage;
  EXPECT_THROW(TableVoltage({}, {}, "t"), brachio::InputError);
  EXPECT_THROW(TableVoltage({0.0, 1.0}, {1.0}, "t"), brachio::InputError);
  EXPECT_THROW(TableVoltage({0.0, 1.0, 1.0}, {1.0, 2.0, 3.0}, "t"), brachio::InputError);
  EXPECT_THROW(TableVoltage({0.0, 2.0, 1.0}, {1.0, 2.0, 3.0}, "t"), brachio::InputError);
  EXPECT_NO_THROW(TableVoltage({0.0}, {4.0}, "t"));
}

TEST(VoltageSources, PulseThenSwitchesAtDuration) {
  auto after = std::make_shared<brachio::control::TableVoltage>(
      std::vector<double>{0.0, 1.0, 3.0}, std::vector<double>{0.0, 2.0, 2.0}, "after");
  const double T = 0.25;
  const brachio::control::PulseThen pulse(5.0, T, after);
  auto v = [&](double t) { return pulse.Voltage(t, kAnyState, kAnySign); };
  // Before T: the pulse; at and after T: the following source, which sees the true time.
  EXPECT_EQ(v(0.0), 5.0);
  EXPECT_EQ(v(std::nextafter(T, 0.0)), 5.0);
  EXPECT_EQ(v(T), after->Voltage(T, kAnyState, kAnySign));
  EXPECT_NEAR(v(T), 0.5, 1e-15);  // table value at 0.25 s: 2·0.25, one interpolation's rounding
  EXPECT_NEAR(v(0.5), 1.0, 1e-15);
  // Breakpoints: T while the pulse is on, then the table's nodes.
  EXPECT_EQ(pulse.NextBreakpoint(0.0), T);
  EXPECT_EQ(pulse.NextBreakpoint(0.1), T);
  EXPECT_EQ(pulse.NextBreakpoint(T), 1.0);
  EXPECT_EQ(pulse.NextBreakpoint(1.0), 3.0);
  EXPECT_EQ(pulse.NextBreakpoint(3.0), kInf);
  EXPECT_FALSE(pulse.IsFeedback());
}

TEST(VoltageSources, PulseThenLawIsFeedbackAndReadsFrictionSigns) {
  const Parameters p = Load("table1");
  auto law = std::make_shared<brachio::control::LawVoltage>(
      TargetDynamicsLaw(p, TargetDynamics::SwingUp(3.36, 0.47, 1.1)));
  const brachio::control::PulseThen pulse(-4.0, 0.1, law);
  EXPECT_TRUE(pulse.IsFeedback());
  EXPECT_TRUE(pulse.ReadsFrictionSign(0));  // table1 has c1, c2 > 0
  EXPECT_TRUE(pulse.ReadsFrictionSign(1));
  EXPECT_EQ(pulse.Voltage(0.05, kAnyState, kAnySign), -4.0);
  EXPECT_EQ(pulse.Voltage(0.2, kAnyState, kAnySign), law->Voltage(0.2, kAnyState, kAnySign));
  EXPECT_EQ(law->Voltage(0.2, kAnyState, kAnySign), law->law().Voltage(kAnyState, kAnySign));
  EXPECT_EQ(pulse.NextBreakpoint(0.0), 0.1);
  EXPECT_EQ(pulse.NextBreakpoint(0.1), kInf);

  Parameters no_coulomb = p;
  no_coulomb.c1 = 0.0;
  const brachio::control::LawVoltage frictionless(
      TargetDynamicsLaw(no_coulomb, TargetDynamics::Ladder(3.36)));
  EXPECT_FALSE(frictionless.ReadsFrictionSign(0));
  EXPECT_TRUE(frictionless.ReadsFrictionSign(1));
}

TEST(ParseVoltageSpec, AcceptsZeroStepAndSine) {
  using brachio::control::ParseVoltageSpec;
  auto zero = ParseVoltageSpec("zero", "--voltage");
  ASSERT_NE(zero, nullptr);
  EXPECT_EQ(zero->Voltage(1.0, kAnyState, kAnySign), 0.0);

  auto step = ParseVoltageSpec("step:1.5", "--voltage");
  EXPECT_EQ(step->Voltage(0.0, kAnyState, kAnySign), 1.5);
  EXPECT_EQ(step->Voltage(7.0, kAnyState, kAnySign), 1.5);
  EXPECT_EQ(ParseVoltageSpec("step:-2", "--voltage")->Voltage(1.0, kAnyState, kAnySign), -2.0);

  auto sine = ParseVoltageSpec("sin:2,0.5", "--voltage");
  for (double t : {0.1, 0.5, 1.3}) {
    // sin:V,HZ means V sin(2π·HZ·t); rounding 1e-14 V.
    EXPECT_NEAR(sine->Voltage(t, kAnyState, kAnySign), 2.0 * std::sin(2.0 * M_PI * 0.5 * t), 1e-14);
  }
  EXPECT_FALSE(sine->Describe().empty());
}

TEST(ParseVoltageSpec, ReadsCsvTable) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("brachio_control_test_" +
                    std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "input.csv").string();
  {
    std::ofstream out(path);
    out << "t,voltage\n0,0\n1,2\n2,-2\n";
  }
  auto table = brachio::control::ParseVoltageSpec(path, "--voltage");
  // One interpolation's rounding.
  EXPECT_NEAR(table->Voltage(0.5, kAnyState, kAnySign), 1.0, 1e-15);
  EXPECT_NEAR(table->Voltage(1.5, kAnyState, kAnySign), 0.0, 1e-15);
  EXPECT_EQ(table->Voltage(3.0, kAnyState, kAnySign), -2.0);
  EXPECT_EQ(table->NextBreakpoint(0.2), 1.0);
  {
    std::ofstream out(path);
    out << "t,voltage\n0,0\n1,abc\n";
  }
  EXPECT_THROW(brachio::control::ParseVoltageSpec(path, "--voltage"), brachio::InputError);
  EXPECT_THROW(brachio::control::ParseVoltageSpec((dir / "missing.csv").string(), "--voltage"),
               brachio::InputError);
  std::filesystem::remove_all(dir);
}

TEST(ParseVoltageSpec, RejectsBadSpecsWithInputError) {
  using brachio::control::ParseVoltageSpec;
  for (const char* bad : {"", "zeros", "step", "step:", "step:abc", "step:1 s", "step:1,2", "sin:",
                          "sin:1", "sin:1,", "sin:,1", "sin:1,0", "sin:1,-2", "sin:a,b", "sine:1,1",
                          "ramp:1", "step:nan", "step:inf"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(ParseVoltageSpec(bad, "--voltage"), brachio::InputError);
  }
  try {
    ParseVoltageSpec("step:x", "--voltage");
    FAIL() << "no exception";
  } catch (const brachio::InputError& e) {
    EXPECT_EQ(e.source(), "--voltage");  // the flag is named in the error
  }
}

// A voltage and a frequency may carry their unit, as every numeric flag does: the same source.
TEST(ParseVoltageSpec, UnitsReadAsTheirSiValue) {
  using brachio::control::ParseVoltageSpec;
  EXPECT_EQ(ParseVoltageSpec("step:500mV", "--voltage")->Describe(), ParseVoltageSpec("step:0.5", "--voltage")->Describe());
  EXPECT_EQ(ParseVoltageSpec("sin:1 V,0.5 kHz", "--voltage")->Describe(), ParseVoltageSpec("sin:1,500", "--voltage")->Describe());
}

TEST(LinearisationAtRest, OscillatesBelowTwoOmegaAndRunsAwayAbove) {
  // λ² − K_e Ē* λ + ω² = 0. Below 2ω: a complex pair with real part K_e Ē*/2; above: two real
  // roots with sum K_e Ē* and product ω² (Vieta), both positive.
  const double omega = 3.3354;
  const double energy_target = 1.1 * brachio::control::NominalPseudoEnergy(omega);
  const auto slow = brachio::control::LinearisationAtRest(omega, 0.03, energy_target);
  EXPECT_TRUE(slow.oscillates);
  EXPECT_NEAR(slow.pumping_rate, 0.03 * energy_target, 1e-15);
  EXPECT_NEAR(slow.growth_rate, 0.5 * 0.03 * energy_target, 1e-15);
  for (const double ke : {0.47, 0.9}) {
    const auto fast = brachio::control::LinearisationAtRest(omega, ke, energy_target);
    ASSERT_FALSE(fast.oscillates) << ke;
    EXPECT_NEAR(fast.fast_root + fast.slow_root, ke * energy_target, 1e-12);
    EXPECT_NEAR(fast.fast_root * fast.slow_root, omega * omega, 1e-11);
    EXPECT_GT(fast.slow_root, 0.0);
    for (const double l : {fast.fast_root, fast.slow_root}) {
      EXPECT_NEAR(l * l - ke * energy_target * l + omega * omega, 0.0, 1e-10) << ke;
    }
  }
  // The boundary: K_e Ē* = 2ω is the first gain that does not oscillate.
  EXPECT_FALSE(brachio::control::LinearisationAtRest(omega, 2.0 * omega / energy_target, energy_target).oscillates);
  EXPECT_TRUE(brachio::control::LinearisationAtRest(omega, 0.999 * 2.0 * omega / energy_target, energy_target).oscillates);
}

}  // namespace
