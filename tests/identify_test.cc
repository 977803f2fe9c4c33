// Identification (brachio::ident) on synthetic logs with a known answer.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "brachio/common/error.h"
#include "brachio/control/voltage_source.h"
#include "brachio/ident/identify.h"
#include "brachio/model/dynamics.h"
#include "brachio/sim/simulator.h"
#include "test_models.h"

namespace brachio {

// Table 1 with m2 +8 %, lc2 −5 %, c2 0.62 N·m, d1 0.03 N·m·s/rad.
model::Parameters Perturbed() {
  model::Parameters p = testing::Load("table1");
  p.m2 *= 1.08;
  p.lc2 *= 0.95;
  p.c2 = 0.62;
  p.d1 = 0.03;
  return p;
}

TEST(Identify, RegressorReproducesTheInverseDynamics) {
  // The base-parameter regressor times β(p) is eq. (7)'s inverse dynamics for any state.
  const model::Parameters p = Perturbed();
  testing::StateSampler sampler(3);
  for (int k = 0; k < 50; ++k) {
    const model::State x = sampler.Next();
    const model::Vector2 qdd(sampler.Uniform(-20, 20), sampler.Uniform(-20, 20));
    const model::Vector2 expected = model::MassMatrix(p, x[1]) * qdd + model::CoriolisCentrifugal(p, x) +
                                    model::Gravity(p, x.head<2>()) + model::ViscousFriction(p, x.tail<2>()) +
                                    model::CoulombFriction(p, model::VelocitySign(x));
    const ident::BaseVector b = ident::BaseParameters(p);
    const double c2 = std::cos(x[1]), s2 = std::sin(x[1]);
    const double tau1 = (b[0] + b[1] + 2 * b[2] * c2) * qdd[0] + (b[1] + b[2] * c2) * qdd[1] -
                        b[2] * s2 * (2 * x[2] * x[3] + x[3] * x[3]) + b[3] * std::sin(x[0]) +
                        b[4] * std::sin(x[0] + x[1]) + b[5] * x[2] + b[7] * (x[2] > 0 ? 1 : -1);
    const double tau2 = (b[1] + b[2] * c2) * qdd[0] + b[1] * qdd[1] + b[2] * s2 * x[2] * x[2] +
                        b[4] * std::sin(x[0] + x[1]) + b[6] * x[3] + b[8] * (x[3] > 0 ? 1 : -1);
    EXPECT_NEAR(tau1, expected[0], 1e-9 * (1 + std::abs(expected[0])));
    EXPECT_NEAR(tau2, expected[1], 1e-9 * (1 + std::abs(expected[1])));
  }
}

TEST(Identify, SmoothingDifferentiatesIrregularSamples) {
  ident::MotionLog log;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> dt(0.003, 0.006);
  for (double t = 0.0; t < 2.0; t += dt(rng)) {
    log.t.push_back(t);
    log.theta1.push_back(std::sin(3 * t));
    log.theta2.push_back(0.5 * std::cos(2 * t));
    log.input.push_back(t);
  }
  log.segments = {{0, log.t.size()}};
  const ident::SmoothedSegment s = ident::Smooth(log, 0, log.t.size(), 0.03);
  ASSERT_GT(s.t.size(), 300u);
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    const double t = s.t[k];
    EXPECT_NEAR(s.q[k][0], std::sin(3 * t), 1e-5);
    EXPECT_NEAR(s.qd[k][0], 3 * std::cos(3 * t), 2e-3);
    EXPECT_NEAR(s.qdd[k][0], -9 * std::sin(3 * t), 0.05);
    EXPECT_NEAR(s.qdd[k][1], -2 * std::cos(2 * t), 0.05);
  }
}

TEST(Identify, RecoversPerturbedParametersFromNoisyLogs) {
  // A sum-of-sines voltage from hanging at rest, 8 s, angles with 0.2 mrad noise and rates with
  // 4 mrad/s, sampled every 3-5 ms: each parameter within 3 σ of the truth (measured: within 1.4).
  const model::Parameters truth = Perturbed();
  const model::Parameters base = testing::Load("table1");
  std::vector<ident::MotionLog> logs = {ident::SyntheticSwingLog(truth, 8.0, 2e-4, 1)};
  ASSERT_GT(logs[0].size(), 1500u);
  ident::IdentifyOptions o;
  o.fit = {"m2", "lc2", "I1", "I2", "d1", "d2", "c1", "c2"};
  const ident::IdentifyResult r = ident::Identify(logs, base, o);
  EXPECT_EQ(r.status, ident::IdentifyStatus::kConverged) << r.message;
  EXPECT_TRUE(r.refined);
  EXPECT_TRUE(r.undetermined.empty()) << r.undetermined.front();
  for (const ident::FittedParameter& p : r.table) {
    double truth_value = 0;
    if (p.name == "m2") truth_value = truth.m2;
    if (p.name == "lc2") truth_value = truth.lc2;
    if (p.name == "I1") truth_value = truth.I1;
    if (p.name == "I2") truth_value = truth.I2;
    if (p.name == "d1") truth_value = truth.d1;
    if (p.name == "d2") truth_value = truth.d2;
    if (p.name == "c1") truth_value = truth.c1;
    if (p.name == "c2") truth_value = truth.c2;
    if (p.name == "K") truth_value = truth.K;
    ASSERT_TRUE(p.determined) << p.name;
    EXPECT_TRUE(p.bound.empty()) << p.bound;
    EXPECT_LE(std::abs(p.value - truth_value), 3.0 * p.sigma) << p.name << " = " << p.value << " ± " << p.sigma << ", truth " << truth_value;
  }
  // The identified model reproduces the log to about its noise, the base model does not.
  ASSERT_EQ(r.fit_errors.size(), 1u);
  ASSERT_EQ(r.base_errors.size(), 1u);
  EXPECT_LT(r.fit_errors[0].theta2_rms, 0.25 * r.base_errors[0].theta2_rms);
}

TEST(Identify, TheScaleIsUndeterminedWithKFittedAndNoJoint1Torque) {
  // Every mass, inertia, friction and K scaled together leaves the motion unchanged when joint 1
  // is passive: the fit must report that direction, not a number along it.
  const model::Parameters truth = Perturbed();
  std::vector<ident::MotionLog> logs = {ident::SyntheticSwingLog(truth, 6.0, 2e-4, 2)};
  ident::IdentifyOptions o;
  o.fit = {"m2", "lc2", "I1", "I2", "d1", "d2", "c1", "c2", "K"};
  o.refine = false;
  const ident::IdentifyResult r = ident::Identify(logs, testing::Load("table1"), o);
  ASSERT_FALSE(r.undetermined.empty());
  bool structural = false;
  for (const std::string& u : r.undetermined) structural = structural || u.find("cannot separate") != std::string::npos;
  EXPECT_TRUE(structural) << r.undetermined.front();
  // It is named for what it is: the model's overall scale.
  bool scale = false;
  for (const std::string& u : r.undetermined) scale = scale || u.find("the model's overall scale") != std::string::npos;
  EXPECT_TRUE(scale) << r.undetermined.front();
  // With K known (a voltage log and a motor constant measured on the bench) the same log
  // determines every parameter.
  o.fit.pop_back();
  EXPECT_TRUE(ident::Identify(logs, testing::Load("table1"), o).undetermined.empty());
}

TEST(Identify, AParameterPushedOntoItsBoundIsReportedAtBound) {
  // A plant whose link-2 centre of mass lies 6 cm beyond the link's end (a mass hung past the
  // gripper): the fit pushes lc2 to its bound l2 and must say so, not "converged".
  model::Parameters plant = testing::Load("table1");
  plant.lc2 = plant.l2 + 0.06;
  std::vector<ident::MotionLog> logs = {ident::SyntheticSwingLog(plant, 6.0, 2e-4, 4)};
  ASSERT_GT(logs[0].size(), 1000u);
  ident::IdentifyOptions o;
  o.fit = {"m2", "lc2", "I2"};
  const ident::IdentifyResult r = ident::Identify(logs, testing::Load("table1"), o);
  EXPECT_EQ(r.status, ident::IdentifyStatus::kAtBound) << r.message;
  EXPECT_NE(r.message.find("lc2 = 0.5 m is on its upper bound 0.5 m"), std::string::npos) << r.message;
  for (const ident::FittedParameter& p : r.table) {
    if (p.name == "lc2") {
      EXPECT_EQ(p.value, plant.l2);
      EXPECT_NE(p.bound.find("upper bound"), std::string::npos) << p.bound;
    } else {
      EXPECT_TRUE(p.bound.empty()) << p.bound;
    }
  }
}

TEST(Identify, AnInertiaNoOnAxisLinkCanHaveIsReported) {
  // I2 = 0.1 kg*m^2 with m2 = 1.232 kg, lc2 = 0.333 m on a 0.5 m link: above m2 lc2 (l2 - lc2) =
  // 0.0685 kg*m^2, the most a mass between the elbow and the link's end can have. The fit
  // recovers it (inside its bounds, I2 >= 0; measured 0.09997) and flags it implausible with a
  // note; a motor or a hook past the link's end can give it, so the fit stays converged.
  model::Parameters plant = testing::Load("table1");
  plant.I2 = 0.1;
  std::vector<ident::MotionLog> logs = {ident::SyntheticSwingLog(plant, 6.0, 2e-4, 5)};
  ident::IdentifyOptions o;
  o.fit = {"I2"};
  const ident::IdentifyResult r = ident::Identify(logs, testing::Load("table1"), o);
  ASSERT_EQ(r.table.size(), 1u);
  EXPECT_NEAR(r.table[0].value, 0.1, 1e-3);
  EXPECT_EQ(r.status, ident::IdentifyStatus::kConverged) << r.message;
  EXPECT_FALSE(r.table[0].on_bound);
  EXPECT_NE(r.table[0].bound.find("exceeds m2*lc2*(l2 - lc2) = 0.06851 kg*m^2"), std::string::npos) << r.table[0].bound;
  bool noted = false;
  for (const std::string& n : r.notes) noted = noted || n.find("possible only with mass past the joint") != std::string::npos;
  EXPECT_TRUE(noted);
}

// The row of `name` in a result's table (a test failure when there is none).
const ident::FittedParameter& Row(const ident::IdentifyResult& r, const std::string& name) {
  for (const ident::FittedParameter& p : r.table)
    if (p.name == name) return p;
  ADD_FAILURE() << "no row " << name;
  static const ident::FittedParameter none;
  return none;
}

TEST(Identify, APriorOnTheMassSeparatesItFromTheCentreOfMass) {
  // m1, lc1 and I1 enter the equations only as m1*lc1 and m1*lc1^2 + I1: motion alone cannot
  // separate them. A weighed m1 (its true value, sigma 10 g) determines lc1 and I1 too.
  // The base model is the truth but for link 1's mass, centre of mass and inertia.
  model::Parameters truth = Perturbed();
  truth.m1 *= 1.05;
  truth.lc1 *= 0.97;
  truth.I1 *= 1.1;
  model::Parameters base = truth;
  base.m1 = testing::Load("table1").m1;
  base.lc1 = testing::Load("table1").lc1;
  base.I1 = testing::Load("table1").I1;
  std::vector<ident::MotionLog> logs = {ident::SyntheticSwingLog(truth, 8.0, 2e-4, 6)};
  ident::IdentifyOptions o;
  o.fit = {"m1", "lc1", "I1"};
  o.refine = false;
  const ident::IdentifyResult without = ident::Identify(logs, base, o);
  EXPECT_FALSE(Row(without, "lc1").determined);
  EXPECT_FALSE(without.undetermined.empty());

  o.priors = {{"m1", truth.m1, 0.01}};
  for (const bool refine : {false, true}) {
    o.refine = refine;
    const ident::IdentifyResult r = ident::Identify(logs, base, o);
    EXPECT_EQ(r.status, ident::IdentifyStatus::kConverged) << r.message;
    EXPECT_TRUE(r.undetermined.empty()) << r.undetermined.front();
    const ident::FittedParameter& lc1 = Row(r, "lc1");
    ASSERT_TRUE(lc1.determined);
    EXPECT_TRUE(lc1.has_prior == false && Row(r, "m1").has_prior);
    EXPECT_LE(std::abs(lc1.value - truth.lc1), 2.0 * lc1.sigma) << "refine " << refine << ": lc1 = " << lc1.value << " ± "
                                                                 << lc1.sigma << ", truth " << truth.lc1;
    // The prior's σ bounds m1's: the data add to it, never remove.
    EXPECT_LE(Row(r, "m1").sigma, 0.01 * (1 + 1e-9));
    EXPECT_LE(std::abs(Row(r, "m1").value - truth.m1), 2.0 * Row(r, "m1").sigma);
  }
}

TEST(Identify, AFixedParameterStaysExactlyAtItsValueAndIsNotReportedAtABound) {
  const model::Parameters truth = Perturbed();
  std::vector<ident::MotionLog> logs = {ident::SyntheticSwingLog(truth, 6.0, 2e-4, 7)};
  ident::IdentifyOptions o;
  o.fit = {"m2", "lc2", "I2", "d1", "d2", "c1", "c2"};
  o.fixed = {{"d1", 0.03}, {"c1", 0.0}};  // d1 at the truth, c1 on its bound 0 (the truth is 0.02)
  const ident::IdentifyResult r = ident::Identify(logs, testing::Load("table1"), o);
  EXPECT_EQ(r.parameters.d1, 0.03);
  EXPECT_EQ(r.parameters.c1, 0.0);
  const ident::FittedParameter& c1 = Row(r, "c1");
  EXPECT_TRUE(c1.fixed);
  EXPECT_EQ(c1.value, 0.0);
  EXPECT_EQ(c1.sigma, 0.0);
  EXPECT_TRUE(c1.bound.empty()) << c1.bound;
  EXPECT_TRUE(Row(r, "d1").fixed);
  EXPECT_FALSE(Row(r, "m2").fixed);
  EXPECT_EQ(r.correlation.rows(), 5);  // the fitted ones only
  // Fixing every fitted parameter, or a name that is not a parameter, is refused.
  o.fit = {"d1"};
  EXPECT_THROW(ident::Identify(logs, testing::Load("table1"), o), InputError);
  o.fit = {"m2"};
  o.fixed = {{"m3", std::nullopt}};
  EXPECT_THROW(ident::Identify(logs, testing::Load("table1"), o), InputError);
}

}  // namespace brachio
