// Identification of the optional terms of a real robot (armature, centre-of-mass offsets, drive
// lag, sensor offsets) and of both arms' swings (brachio::ident), on logs with a known answer.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "brachio/control/voltage_source.h"
#include "brachio/ident/identify.h"
#include "brachio/ident/motion_log.h"
#include "brachio/model/dynamics.h"
#include "brachio/sim/simulator.h"
#include "ident/ident_internal.h"
#include "test_models.h"

namespace brachio {
namespace {

// A log of the robot `robot` held by `arm`: driven from hanging at rest by the sum of sines of
// SyntheticSwingLog through the drive's lag robot.Td (the lagged torque is what moves it, the
// commanded voltage is what the log records), sampled every 3-5 ms, the angles as its sensors
// read them (θ + o of the arm's parameters) with Gaussian noise `noise`, the rates with 20·noise.
ident::MotionLog TermsLog(const model::Parameters& robot, int arm, double duration, double noise, unsigned seed) {
  const model::Parameters plant = ident::ForArm(robot, arm);
  const auto command = [](double t) {
    return 3.0 * std::sin(2 * M_PI * 0.7 * t) + 2.0 * std::sin(2 * M_PI * 1.9 * t + 1.0) +
           1.0 * std::sin(2 * M_PI * 3.3 * t + 2.0);
  };
  std::vector<double> times, volts;
  for (double t = 0.0; t <= duration + 1e-9; t += 0.0005) {
    times.push_back(t);
    volts.push_back(command(t));
  }
  const control::TableVoltage lagged(times, ident::LaggedInput(times, volts, plant.Td), "lagged");
  model::Parameters rigid = plant;
  rigid.Td = 0.0;
  sim::SimulationOptions o;
  o.t_final = duration;
  o.output_rate = 1000.0;
  o.stop_at_capture = false;
  o.stop_at_joint_limit = false;
  o.integrator.rtol = 1e-10;
  o.integrator.atol = 1e-11;
  const sim::SimulationResult r = sim::Simulate(rigid, lagged, model::State::Zero(), o);
  ident::MotionLog log;
  if (!r.ok()) return log;
  log.path = "terms-" + std::to_string(seed);
  log.format = "synthetic";
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise);
  std::uniform_int_distribution<int> skip(3, 5);
  for (std::size_t i = 0; i < r.trajectory.size(); i += static_cast<std::size_t>(skip(rng))) {
    const sim::Sample& s = r.trajectory[i];
    log.t.push_back(s.t);
    log.theta1.push_back(s.x[0] + plant.o1 + gauss(rng));
    log.theta2.push_back(s.x[1] + plant.o2 + gauss(rng));
    log.theta1_dot.push_back(s.x[2] + 20 * gauss(rng));
    log.theta2_dot.push_back(s.x[3] + 20 * gauss(rng));
    log.input.push_back(command(s.t));
    log.arm.push_back(arm);
  }
  log.segments = {{0, log.t.size()}};
  return log;
}

double Truth(const model::Parameters& p, const std::string& name) {
  for (const model::ParameterField& f : model::ParameterFields())
    if (name == f.name) return p.*f.member;
  return NAN;
}

// Every fitted parameter determined and within `k` standard deviations of the truth; returns the
// largest |error| / σ.
double ExpectWithinSigmas(const ident::IdentifyResult& r, const model::Parameters& truth, double k) {
  double worst = 0.0;
  for (const ident::FittedParameter& p : r.table) {
    EXPECT_TRUE(p.determined) << p.name;
    const double error = std::abs(p.value - Truth(truth, p.name));
    EXPECT_LE(error, k * p.sigma) << p.name << " = " << p.value << " ± " << p.sigma << ", truth " << Truth(truth, p.name);
    worst = std::max(worst, error / p.sigma);
  }
  return worst;
}

// Table 1 with an armature, centre-of-mass offsets across both links, a drive lag and sensor
// offsets (each as a real drive and its sensors may have them).
model::Parameters WithTerms() {
  model::Parameters p = testing::Load("table1");
  p.m2 *= 1.08;
  p.lc2 *= 0.95;
  p.d1 = 0.03;
  p.Ia = 0.03;
  p.e1 = 0.02;
  p.e2 = -0.015;
  p.Td = 0.02;
  p.o1 = 0.03;
  p.o2 = -0.02;
  return p;
}

// Identifies `fit` from an 8 s log of `truth` (1 mrad angle noise) starting at `base`: converged,
// every parameter determined and within 3 σ of the truth (ten at once; measured: the largest
// |error|/σ, printed, is 2.3 for the first test below and 2.1 for the second), and the log
// reproduced far better than by the base model.
void ExpectRecovered(const model::Parameters& truth, const model::Parameters& base, const std::vector<std::string>& fit,
                     unsigned seed) {
  const std::vector<ident::MotionLog> logs = {TermsLog(truth, 0, 8.0, 1e-3, seed)};
  ASSERT_GT(logs[0].size(), 1500u);
  ident::IdentifyOptions o;
  o.fit = fit;
  const ident::IdentifyResult r = ident::Identify(logs, base, o);
  EXPECT_EQ(r.status, ident::IdentifyStatus::kConverged) << r.message;
  EXPECT_TRUE(r.refined);
  for (const std::string& u : r.undetermined) ADD_FAILURE() << u;
  std::cout << "largest |error|/sigma " << ExpectWithinSigmas(r, truth, 3.0) << "\n";
  ASSERT_EQ(r.fit_errors.size(), 1u);
  EXPECT_LT(r.fit_errors[0].theta2_rms, 0.2 * r.base_errors[0].theta2_rms);
}

TEST(IdentifyTerms, TheRegressorWithTheTermsIsTheInverseDynamicsOfBothArms) {
  // row · β(ForArm(p, arm)) is eq. (7)'s inverse dynamics with Ia, e1, e2, for either arm, at any
  // state: the equations' residuals vanish (rows made from one sample read at the sensor offsets).
  const model::Parameters p = WithTerms();
  testing::StateSampler sampler(5);
  for (int arm = 0; arm < 2; ++arm) {
    const model::Parameters a = ident::ForArm(p, arm);
    for (int k = 0; k < 50; ++k) {
      const model::State x = sampler.Next();
      const model::Vector2 qdd(sampler.Uniform(-20, 20), sampler.Uniform(-20, 20));
      const double u = sampler.Uniform(-5, 5);
      const model::Vector2 tau = model::MassMatrix(a, x[1]) * qdd + model::CoriolisCentrifugal(a, x) +
                                 model::Gravity(a, x.head<2>()) + model::ViscousFriction(a, x.tail<2>()) +
                                 model::CoulombFriction(a, model::VelocitySign(x));
      // One sample, read by the sensors (θ + o), the elbow's input the torque over K.
      ident::SmoothedSegment s;
      s.t = {0.0};
      s.q = {model::Vector2(x[0] + a.o1, x[1] + a.o2)};
      s.qd = {x.tail<2>()};
      s.qdd = {qdd};
      s.input = {tau[1] / a.K};
      s.joint1_torque = {tau[0]};
      ident::internal::Equations eq;
      eq.segments = {s};
      eq.segment_arm = {arm};
      eq.segment = {0, 0};
      eq.sample = {0, 0};
      eq.joint = {0, 1};
      eq.arm = {arm, arm};
      eq.rhs = {tau[0], 0.0};
      eq.t = {0.0, 0.0};
      eq.built_at = p;
      eq.rows = ident::internal::RowsAt(eq, p);
      const ident::BaseVector beta = ident::BaseParameters(a);
      const double joint1 = ident::internal::EquationResidual(eq, 0, beta) * a.K;
      const double elbow = ident::internal::EquationResidual(eq, 1, beta) * a.K;
      EXPECT_NEAR(joint1, 0.0, 1e-9 * (1 + std::abs(tau[0]))) << "arm " << arm;
      EXPECT_NEAR(elbow, 0.0, 1e-9 * (1 + std::abs(tau[1]))) << "arm " << arm;
    }
  }
}
TEST(IdentifyTerms, TheLaggedInputIsTheFirstOrderLagExactly) {
  // A ramp from rest at 0 V: y(t) = s (t − Td (1 − e^(−t/Td))), on any sampling.
  const double Td = 0.03, slope = 2.0;
  std::vector<double> t = {0.0}, u = {0.0};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> dt(0.001, 0.02);
  while (t.back() < 0.5) {
    t.push_back(t.back() + dt(rng));
    u.push_back(slope * t.back());
  }
  const std::vector<double> y = ident::LaggedInput(t, u, Td);
  for (std::size_t i = 0; i < t.size(); ++i)
    EXPECT_NEAR(y[i], slope * (t[i] - Td * (1 - std::exp(-t[i] / Td))), 1e-12) << t[i];
  // A step held from 0.1 s (two samples 1e-9 s apart, as a held input's table has): e^(−t/Td).
  const std::vector<double> ts = {0.0, 0.1 - 1e-9, 0.1, 0.13, 0.2}, us = {0.0, 0.0, 1.0, 1.0, 1.0};
  const std::vector<double> ys = ident::LaggedInput(ts, us, Td);
  EXPECT_NEAR(ys[3], 1 - std::exp(-0.03 / Td), 1e-7);
  EXPECT_NEAR(ys[4], 1 - std::exp(-0.1 / Td), 1e-7);
  // Without a lag, the input itself.
  EXPECT_EQ(ident::LaggedInput(ts, us, 0.0), us);
}

TEST(IdentifyTerms, AllMeansEqSevenAndTheTermsOnlyWhenNamed) {
  const std::vector<std::string> all = ident::ResolveFit({"all"}, ident::InputUnit::kVolt);
  for (const std::string& term : ident::AddedTerms())
    EXPECT_EQ(std::find(all.begin(), all.end(), term), all.end()) << term;
  EXPECT_EQ(ident::ResolveFit({"Td", "m2", "e2"}, ident::InputUnit::kVolt), (std::vector<std::string>{"m2", "e2", "Td"}));
}

TEST(IdentifyTerms, TheArmatureTheCentreOfMassOffsetsAndTheLagAreRecovered) {
  model::Parameters truth = WithTerms();
  truth.o1 = truth.o2 = 0.0;
  ExpectRecovered(truth, testing::Load("table1"), {"m2", "lc2", "I1", "I2", "d1", "d2", "Ia", "e1", "e2", "Td"}, 11);
}

TEST(IdentifyTerms, TheSensorOffsetsAndTheLagAreRecovered) {
  // The centre-of-mass offsets known (from the robot's description, as `model import` gives them).
  const model::Parameters truth = WithTerms();
  model::Parameters base = testing::Load("table1");
  base.e1 = truth.e1;
  base.e2 = truth.e2;
  ExpectRecovered(truth, base, {"m2", "lc2", "I1", "I2", "d1", "d2", "Ia", "Td", "o1", "o2"}, 12);
}

TEST(IdentifyTerms, AnElbowOffsetAndLinkTwosCentreOfMassOffsetAreOneDirection) {
  // The elbow sensor's zero o2 turns link 2's centre of mass about the elbow exactly as e2 with lc2
  // does: every term of eq. (7) that θ2 enters is one of link 2's centre of mass. The fit says
  // so instead of returning numbers along it.
  const model::Parameters truth = WithTerms();
  const std::vector<ident::MotionLog> logs = {TermsLog(truth, 0, 6.0, 1e-3, 13)};
  ident::IdentifyOptions o;
  o.fit = {"m2", "lc2", "I2", "e2", "o2"};
  o.refine = false;
  const ident::IdentifyResult r = ident::Identify(logs, testing::Load("table1"), o);
  bool named = false;
  for (const std::string& u : r.undetermined)
    named = named || (u.find("e2") != std::string::npos && u.find("o2") != std::string::npos &&
                      u.find("cannot separate") != std::string::npos);
  EXPECT_TRUE(named) << (r.undetermined.empty() ? std::string("nothing undetermined") : r.undetermined.front());
}

TEST(IdentifyTerms, ArmBsSwingsSeparateWhatArmAsCannot) {
  // From arm A's swings alone m1, lc1 and I1 enter only as m1 lc1 and m1 lc1² + I1; the same robot
  // held by arm B (model::Flipped) swings with m1 in link 2's place, and the two logs together
  // determine all three within 2 σ (measured: 1.0 σ at most).
  model::Parameters truth = testing::Load("table1");
  truth.m1 *= 0.9;
  truth.lc1 *= 1.05;
  truth.I1 *= 1.2;
  const model::Parameters base = testing::Load("table1");
  ident::IdentifyOptions o;
  o.fit = {"m1", "I1", "lc1", "m2", "lc2"};
  o.refine = false;
  const std::vector<ident::MotionLog> a = {TermsLog(truth, 0, 6.0, 1e-3, 21)};
  EXPECT_FALSE(ident::Identify(a, base, o).undetermined.empty());
  const std::vector<ident::MotionLog> both = {a[0], TermsLog(truth, 1, 6.0, 1e-3, 22)};
  o.refine = true;
  const ident::IdentifyResult r = ident::Identify(both, base, o);
  EXPECT_EQ(r.status, ident::IdentifyStatus::kConverged) << r.message;
  for (const std::string& u : r.undetermined) ADD_FAILURE() << u;
  std::cout << "largest |error|/sigma " << ExpectWithinSigmas(r, truth, 2.0) << "\n";
  // Each arm's log is reproduced with its own model (arm B's through Flipped), far better than
  // by the base model.
  ASSERT_EQ(r.fit_errors.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_LT(r.fit_errors[i].theta2_rms, 0.2 * r.base_errors[i].theta2_rms) << i;
}

TEST(IdentifyTerms, AColumnMapsWindowIsReadWithItsArmSignsAndOffsets) {
  // Rows 2 ms apart; from 0.4 to 0.8 s the window reads theta2 and the input negated and marks
  // arm B: those rows form their own segment, the others are read as the map's columns say.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "identify_terms_windows";
  std::filesystem::create_directories(dir);
  {
    std::ofstream csv(dir / "log.csv");
    csv << "t,a,b,u\n";
    for (int i = 0; i < 600; ++i) csv << 0.002 * i << "," << 0.1 * std::sin(0.01 * i) << "," << 0.3 << "," << 1.5 << "\n";
    std::ofstream map(dir / "map.yaml");
    map << "columns:\n  time: {column: t, unit: s}\n  theta1: {column: a, unit: rad}\n"
           "  theta2: {column: b, unit: rad, offset: 0.1 rad}\n  input: {column: u, unit: V}\n"
           "windows:\n  - {log: log.csv, from: 0.4 s, to: 0.8 s, arm: B, theta2: {sign: -1}, input: {sign: -1}}\n"
           "  - {log: other.csv, from: 0.0 s, to: 1.0 s, arm: B}\n";
  }
  const ident::ColumnMap map = ident::ReadColumnMap((dir / "map.yaml").string());
  ASSERT_EQ(map.windows.size(), 2u);
  const ident::MotionLog log = ident::ReadMotionLog((dir / "log.csv").string(), &map);
  ASSERT_EQ(log.arm.size(), log.size());
  ASSERT_EQ(log.segments.size(), 3u);
  for (std::size_t s = 0; s < 3; ++s) EXPECT_EQ(ident::SegmentArm(log, log.segments[s].first), s == 1 ? 1 : 0) << s;
  for (std::size_t i = 0; i < log.size(); ++i) {
    const bool inside = log.t[i] >= 0.4 && log.t[i] <= 0.8;
    EXPECT_DOUBLE_EQ(log.theta2[i], inside ? -0.3 + 0.1 : 0.3 + 0.1) << log.t[i];  // the window keeps the map's offset
    EXPECT_DOUBLE_EQ(log.input[i], inside ? -1.5 : 1.5) << log.t[i];
    EXPECT_EQ(log.arm[i], inside ? 1 : 0) << log.t[i];
  }
  // A window keeps its arm through ident::Window.
  const ident::MotionLog w = ident::Window(log, 0.5, 0.7);
  ASSERT_EQ(w.segments.size(), 1u);
  EXPECT_EQ(ident::SegmentArm(w, w.segments[0].first), 1);
  std::filesystem::remove_all(dir);
}

TEST(IdentifyTerms, HeldOutDataSupportsATermTheRobotHasAndNotOneItLacks) {
  // The robot has an armature and no drive lag. Fitted with both, on one log and held out on
  // another: the armature lowers the held-out errors (supported), the lag does not (measured:
  // the printed errors with / without each).
  model::Parameters truth = testing::Load("table1");
  truth.m2 *= 1.08;
  truth.Ia = 0.03;
  const std::vector<ident::MotionLog> train = {TermsLog(truth, 0, 6.0, 1e-3, 31)};
  const std::vector<ident::MotionLog> held_out = {TermsLog(truth, 0, 4.0, 1e-3, 32)};
  ident::IdentifyOptions o;
  o.fit = {"m2", "I2", "Ia", "Td"};
  const model::Parameters base = testing::Load("table1");
  const ident::IdentifyResult r = ident::Identify(train, base, o);
  const ident::TermSupportReport report = ident::AssessAddedTerms(train, held_out, base, o, r);
  EXPECT_EQ(report.held_out, "the --validate logs");
  ASSERT_EQ(report.terms.size(), 2u);
  for (const ident::TermSupport& t : report.terms)
    std::cout << t.term << ": theta2 " << t.theta2_with << " / " << t.theta2_without << " rad, torque " << t.torque_with
              << " / " << t.torque_without << " N*m\n";
  EXPECT_EQ(report.terms[0].term, "Ia");
  EXPECT_TRUE(report.terms[0].supported);
  EXPECT_LT(report.terms[0].theta2_with, 0.5 * report.terms[0].theta2_without);
  EXPECT_EQ(report.terms[1].term, "Td");
  EXPECT_FALSE(report.terms[1].supported);
  // Without held-out logs and with one window there is nothing to hold out: no verdict.
  EXPECT_TRUE(ident::AssessAddedTerms(train, {}, base, o, r).terms.empty());
}

}  // namespace
}  // namespace brachio
