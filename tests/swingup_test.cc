// Tests of the swing-up design layer (brachio::design, swingup.h and optimizers.h): capture
// detection by event, capture maps against serial evaluations, the capture constraint's
// CVODES sensitivities against finite differences, the Ipopt exact-capture refinement checked
// by an independent simulation, the search objective, and the NLopt/Ipopt adapters on toy
// problems with closed-form answers.
//
// Expected values come from analytic facts, finite differences or independent runs of
// brachio::sim::Simulate, never from the function under test. Measured values are printed
// ("[measured] ...") so that the report can quote them.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/design/optimizers.h"
#include "brachio/design/swingup.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"

namespace {

namespace design = brachio::design;
using brachio::control::LawVoltage;
using brachio::control::TargetDynamics;
using brachio::control::TargetDynamicsLaw;
using brachio::model::Parameters;
using brachio::model::State;
using brachio::model::Vector2;
using design::SwingUpEvaluation;
using design::SwingUpProblem;

// ω of the ladder design for swingup-tuned at d = 0.6 m (brachio design ladder); an input here.
constexpr double kOmega = 3.335357723323351;
// A design that captures the front bar at about 2.46 s (found with `design swingup --search`);
// an input, its outcome is checked independently below.
constexpr double kFastKe = 0.2374;
constexpr double kFastRatio = 1.0569;

SwingUpProblem Problem(double ke = kFastKe, double ratio = kFastRatio) {
  const brachio::model::RobotModel m = brachio::model::LoadModel("swingup-tuned");
  SwingUpProblem p = brachio::design::SwingUpProblemFor(m, 0.6, kOmega);
  p.ke = ke;
  p.energy_ratio = ratio;
  p.kick.speed = 0.5;
  p.tolerance = 0.02;
  p.horizon = 15.0;
  return p;
}

// The law of eq. (9) built directly from the control layer, for independent simulations.
LawVoltage Law(const SwingUpProblem& p, double ke, double ratio) {
  return LawVoltage(TargetDynamicsLaw(p.controller, TargetDynamics::SwingUp(p.omega, ke, ratio, p.pumping)));
}

// Options of an independent run with the problem's tolerances and both bars.
brachio::sim::SimulationOptions IndependentOptions(const SwingUpProblem& p, double t_final, double rate) {
  brachio::sim::SimulationOptions o;
  o.t_final = t_final;
  o.integrator.rtol = o.integrator.atol = p.rtol;
  o.output_rate = rate;
  o.bars = {Vector2(p.spacing, 0.0), Vector2(-p.spacing, 0.0)};
  o.capture_tolerance = p.tolerance;
  o.theta2_limit = p.limits.theta2;
  return o;
}

State Kicked(const SwingUpProblem& p) { return brachio::sim::ApplyElbowImpulse(p.plant, State::Zero(), p.kick.speed); }

double BarDistance(const Parameters& p, const State& x, const Vector2& bar) {
  return (brachio::model::GripperPosition(p, x.head<2>()) - bar).norm();
}

double NearestBarDistance(const SwingUpProblem& p, const State& x) {
  return std::min(BarDistance(p.plant, x, Vector2(p.spacing, 0.0)), BarDistance(p.plant, x, Vector2(-p.spacing, 0.0)));
}

// --- 1. capture detection ------------------------------------------------------------------

// At 5 Hz output the samples are 0.2 s apart; the gripper crosses the 2 cm tolerance circle in
// a few hundredths of a second, so a sample-based test would miss the capture. The event
// catches it: the dip is shown independently with a 5 Hz run (every sample outside the
// tolerance up to the first sample after the capture) and a 5 kHz run (the dip exists, covers
// the capture time and lasts less than one 5 Hz sample period).
TEST(SwingUpCapture, CatchesADipShorterThanOneOutputSample) {
  SwingUpProblem p = Problem();
  p.output_rate = 5.0;
  const double period = 1.0 / p.output_rate;
  const SwingUpEvaluation e = design::EvaluateSwingUp(p);
  ASSERT_TRUE(e.ok) << e.message;
  ASSERT_TRUE(e.captured) << "closest approach " << e.min_miss;
  EXPECT_EQ(e.side, 1);
  // The run stops at the capture, so the closest approach seen is the tolerance itself
  // (event located by root finding; 1e-9 m is far above its accuracy at rtol 1e-9).
  EXPECT_NEAR(e.min_miss, p.tolerance, 1e-9);
  EXPECT_NEAR(e.min_miss_time, e.capture_time, 1e-12);
  EXPECT_NEAR(e.t_end, e.capture_time, 1e-12);

  const LawVoltage law = Law(p, p.ke, p.energy_ratio);
  // (a) The 5 Hz samples of the same run, not stopped at capture: all outside the tolerance
  // from the start up to the first sample after the capture.
  brachio::sim::SimulationOptions coarse = IndependentOptions(p, p.horizon, p.output_rate);
  coarse.stop_at_capture = false;
  const brachio::sim::SimulationResult rc = brachio::sim::Simulate(p.plant, law, Kicked(p), coarse);
  ASSERT_TRUE(rc.ok()) << rc.message;
  double closest_sample = std::numeric_limits<double>::infinity();
  int checked = 0;
  for (const auto& s : rc.trajectory) {
    if (s.t > e.capture_time + period + 1e-9) break;
    closest_sample = std::min(closest_sample, NearestBarDistance(p, s.x));
    ++checked;
  }
  EXPECT_GE(checked, static_cast<int>(e.capture_time / period) + 1);
  // Every sample misses by more than a millimetre beyond the tolerance: clearly not captured.
  EXPECT_GT(closest_sample, p.tolerance + 1e-3) << "a 5 Hz sample is inside the tolerance";
  std::printf("[measured] capture at %.9f s; closest 5 Hz sample up to t_c + 0.2 s: %.6f m (tolerance %.3f m)\n",
              e.capture_time, closest_sample, p.tolerance);

  // (b) A fine run around the capture: the dip is real and shorter than one 5 Hz period.
  const double fine_rate = 5000.0;
  brachio::sim::SimulationOptions fine = IndependentOptions(p, e.capture_time + period, fine_rate);
  fine.stop_at_capture = false;
  const brachio::sim::SimulationResult rf = brachio::sim::Simulate(p.plant, law, Kicked(p), fine);
  ASSERT_TRUE(rf.ok()) << rf.message;
  double first_inside = -1.0, last_inside = -1.0, deepest = std::numeric_limits<double>::infinity();
  for (const auto& s : rf.trajectory) {
    const double dist = NearestBarDistance(p, s.x);
    deepest = std::min(deepest, dist);
    if (dist <= p.tolerance) {
      if (first_inside < 0.0) first_inside = s.t;
      last_inside = s.t;
    }
  }
  ASSERT_GE(first_inside, 0.0) << "no 5 kHz sample inside the tolerance; deepest " << deepest;
  // The first fine sample inside follows the capture by less than one fine sample period.
  EXPECT_GE(first_inside, e.capture_time - 1e-9);
  EXPECT_LE(first_inside, e.capture_time + 1.0 / fine_rate + 1e-9);
  const double dip = last_inside - first_inside + 1.0 / fine_rate;  // upper bound of the dip length
  EXPECT_LT(dip, period) << "the dip is not shorter than one output sample";
  EXPECT_LT(deepest, p.tolerance);
  std::printf("[measured] dip inside the tolerance: %.4f s (< %.1f s), deepest %.6f m\n", dip, period, deepest);

  // (c) The distance at the capture time itself, from an independent run ending there: the
  // tolerance, to 1e-7 m (integration error at rtol 1e-9 over 2.5 s).
  brachio::sim::SimulationOptions to_capture = IndependentOptions(p, e.capture_time, 0.0);
  to_capture.bars.clear();
  const brachio::sim::SimulationResult rt = brachio::sim::Simulate(p.plant, law, Kicked(p), to_capture);
  ASSERT_TRUE(rt.ok()) << rt.message;
  EXPECT_NEAR(BarDistance(p.plant, rt.final_state, Vector2(p.spacing, 0.0)), p.tolerance, 1e-7);
}

// The capture time does not depend on the output rate (it is an event, not a sample): 5 Hz
// and 1 kHz agree to 1e-6 s (only the integrator's stops at the samples differ).
TEST(SwingUpCapture, CaptureTimeIndependentOfOutputRate) {
  SwingUpProblem slow = Problem(), fast = Problem();
  slow.output_rate = 5.0;
  fast.output_rate = 1000.0;
  const SwingUpEvaluation a = design::EvaluateSwingUp(slow), b = design::EvaluateSwingUp(fast);
  ASSERT_TRUE(a.captured && b.captured);
  EXPECT_NEAR(a.capture_time, b.capture_time, 1e-6);
  EXPECT_EQ(a.side, b.side);
}

// Side selection: with only the rear bar counted, a design that first meets the front bar
// must not report a front capture; the independent run with only the rear bar decides.
TEST(SwingUpCapture, SideSelectionMatchesAnIndependentRun) {
  SwingUpProblem p = Problem();
  p.side = design::CaptureSide::kRear;
  const SwingUpEvaluation e = design::EvaluateSwingUp(p);
  ASSERT_TRUE(e.ok);
  brachio::sim::SimulationOptions o = IndependentOptions(p, p.horizon, 100.0);
  o.bars = {Vector2(-p.spacing, 0.0)};
  const LawVoltage law = Law(p, p.ke, p.energy_ratio);
  const brachio::sim::SimulationResult r = brachio::sim::Simulate(p.plant, law, Kicked(p), o);
  ASSERT_TRUE(r.ok());
  const brachio::sim::Event* c = r.FirstCapture();
  EXPECT_EQ(e.captured, c != nullptr);
  if (c != nullptr) {
    EXPECT_EQ(e.side, -1);
    EXPECT_NEAR(e.capture_time, c->t, 1e-9);  // same settings: the same event
  } else {
    EXPECT_EQ(e.side, 0);
    EXPECT_NEAR(e.min_miss, r.closest_approach[0], 1e-9);
  }
}

// The plant, the law and the kick are odd under the mirror x -> -x (gravity and friction signs
// are odd, eq. 9 is odd in theta and theta_dot), so kicking the other way must capture the
// other bar at the same time. 1e-9 s: the two runs differ only by rounding.
TEST(SwingUpCapture, MirroredKickCapturesTheOtherBarAtTheSameTime) {
  SwingUpProblem forward = Problem(), backward = Problem();
  backward.kick.speed = -forward.kick.speed;
  const SwingUpEvaluation a = design::EvaluateSwingUp(forward), b = design::EvaluateSwingUp(backward);
  ASSERT_TRUE(a.captured && b.captured);
  EXPECT_EQ(b.side, -a.side);
  EXPECT_NEAR(a.capture_time, b.capture_time, 1e-9);
  EXPECT_NEAR(a.capture_speed, b.capture_speed, 1e-9);
  EXPECT_NEAR(a.peak_voltage, b.peak_voltage, 1e-9);
  EXPECT_EQ(a.swings, b.swings);
  EXPECT_EQ(a.capture_consistent, b.capture_consistent);
}

// Swings are the turning points of theta before the capture plus the catching swing: counted
// here from an independent 1 kHz run (sign changes of theta_dot = theta1_dot + theta2_dot / 2).
TEST(SwingUpCapture, SwingCountMatchesAnIndependentRun) {
  for (const auto& [ke, ratio] : std::vector<std::pair<double, double>>{{kFastKe, kFastRatio}, {0.0947, 1.0537}}) {
    const SwingUpProblem p = Problem(ke, ratio);
    const SwingUpEvaluation e = design::EvaluateSwingUp(p);
    ASSERT_TRUE(e.captured) << ke << " " << ratio;
    const LawVoltage law = Law(p, ke, ratio);
    const brachio::sim::SimulationResult r =
        brachio::sim::Simulate(p.plant, law, Kicked(p), IndependentOptions(p, p.horizon, 1000.0));
    ASSERT_NE(r.FirstCapture(), nullptr);
    int turning = 0;
    double previous = 0.0;
    for (const auto& s : r.trajectory) {
      const double rate = s.x[2] + 0.5 * s.x[3];
      if (previous != 0.0 && rate * previous < 0.0) ++turning;
      if (rate != 0.0) previous = rate;
    }
    EXPECT_EQ(e.swings, turning + 1) << "K_e " << ke << ", R " << ratio;
    std::printf("[measured] K_e %.4g R %.4g: %d swings, capture at %.4f s\n", ke, ratio, e.swings, e.capture_time);
  }
}

// A voltage-pulse kick (5 V for 0.1 s, then the law): the capture time counts from the start of
// the pulse, as an independent run with control::PulseThen shows (1e-9 s: same settings).
TEST(SwingUpCapture, PulseKickMatchesAnIndependentRun) {
  SwingUpProblem p = Problem(0.0447, 1.3);
  p.kick.voltage = 5.0;
  p.kick.duration = 0.1;
  const SwingUpEvaluation e = design::EvaluateSwingUp(p);
  ASSERT_TRUE(e.ok) << e.message;
  auto law = std::make_shared<LawVoltage>(Law(p, p.ke, p.energy_ratio));
  const brachio::control::PulseThen source(5.0, 0.1, law);
  const brachio::sim::SimulationResult r =
      brachio::sim::Simulate(p.plant, source, State::Zero(), IndependentOptions(p, p.horizon, p.output_rate));
  ASSERT_TRUE(r.ok());
  const brachio::sim::Event* c = r.FirstCapture();
  ASSERT_EQ(e.captured, c != nullptr);
  ASSERT_TRUE(e.captured) << "the chosen pulse design no longer captures; closest " << e.min_miss;
  EXPECT_NEAR(e.capture_time, c->t, 1e-9);
  EXPECT_EQ(e.side, c->index == 0 ? 1 : -1);
  EXPECT_GE(e.peak_voltage, 5.0);  // the pulse itself counts
  EXPECT_NEAR(e.peak_voltage, r.peak_voltage, 1e-12);
}

// --- 2. capture map against serial evaluation -----------------------------------------------

// Each cell of a 6 x 5 map on 2 threads equals EvaluateSwingUp of that cell run serially: the
// work is deterministic, so any difference means shared state between the workers.
TEST(SwingUpMap, AgreesCellByCellWithSerialEvaluation) {
  const SwingUpProblem base = Problem();
  const std::vector<double> ke = {0.02, 0.1, 0.2374, 0.4, 0.8, 1.4};
  const std::vector<double> ratio = {0.95, 1.0, 1.0569, 1.15, 1.25};
  std::atomic<int> calls{0};
  std::size_t last_done = 0;
  bool monotone = true;
  const design::CaptureMap map = design::EvaluateCaptureMap(base, ke, ratio, 2, [&](std::size_t done, std::size_t total) {
    ++calls;
    if (done <= last_done || total != ke.size() * ratio.size()) monotone = false;
    last_done = done;
  });
  ASSERT_EQ(map.cells.size(), ke.size() * ratio.size());
  EXPECT_EQ(map.ke, ke);
  EXPECT_EQ(map.energy_ratio, ratio);
  EXPECT_EQ(calls.load(), 30);  // one progress call per cell
  EXPECT_TRUE(monotone);
  EXPECT_EQ(last_done, 30u);
  EXPECT_GE(map.wall_seconds, 0.0);
  int captured = 0, missed = 0, exact = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < ke.size(); ++i) {
    for (std::size_t j = 0; j < ratio.size(); ++j) {
      SwingUpProblem p = base;
      p.ke = ke[i];
      p.energy_ratio = ratio[j];
      const SwingUpEvaluation s = design::EvaluateSwingUp(p);
      const SwingUpEvaluation& m = map.at(i, j);
      SCOPED_TRACE("K_e " + std::to_string(ke[i]) + ", R " + std::to_string(ratio[j]));
      EXPECT_EQ(m.ok, s.ok);
      EXPECT_EQ(m.captured, s.captured);
      EXPECT_EQ(m.capture_consistent, s.capture_consistent);
      EXPECT_EQ(m.side, s.side);
      EXPECT_EQ(m.swings, s.swings);
      EXPECT_EQ(m.steps, s.steps);
      EXPECT_NEAR(m.capture_time, s.capture_time, 1e-12);
      EXPECT_NEAR(m.min_miss, s.min_miss, 1e-12);
      EXPECT_NEAR(m.capture_speed, s.capture_speed, 1e-12);
      EXPECT_NEAR(m.peak_voltage, s.peak_voltage, 1e-12);
      worst = std::max({worst, std::abs(m.capture_time - s.capture_time), std::abs(m.min_miss - s.min_miss)});
      exact += m.capture_time == s.capture_time && m.min_miss == s.min_miss;
      (s.captured ? captured : missed)++;
    }
  }
  // The grid must exercise both outcomes for the comparison to mean anything.
  EXPECT_GT(captured, 0);
  EXPECT_GT(missed, 0);
  std::printf("[measured] map vs serial: %d captured, %d missed, %d/30 bit-identical, worst |diff| %.3g\n", captured,
              missed, exact, worst);
}

// More threads than cells, and one thread, give the same map.
TEST(SwingUpMap, ThreadCountDoesNotChangeTheMap) {
  const SwingUpProblem base = Problem();
  const std::vector<double> ke = {0.1, 0.2374}, ratio = {1.0569, 1.2};
  const design::CaptureMap one = design::EvaluateCaptureMap(base, ke, ratio, 1, nullptr);
  const design::CaptureMap many = design::EvaluateCaptureMap(base, ke, ratio, 8, nullptr);
  ASSERT_EQ(one.cells.size(), 4u);
  ASSERT_EQ(many.cells.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(one.cells[k].captured, many.cells[k].captured);
    EXPECT_EQ(one.cells[k].capture_time, many.cells[k].capture_time);  // deterministic: bit-identical
    EXPECT_EQ(one.cells[k].min_miss, many.cells[k].min_miss);
  }
}

// --- 3. capture-constraint derivatives -------------------------------------------------------

struct FdPoint {
  double ke, ratio, t_c;
  int side;
};

// Points where no joint sticks before t_c (a stuck joint invalidates the sensitivities).
const std::vector<FdPoint>& FdPoints() {
  static const std::vector<FdPoint> points = {
      {kFastKe, kFastRatio, 2.47, 1},  // near the capture of the fast design, front bar
      {0.0947, 1.0537, 8.01, 1},       // a slow design, many swings and friction reversals
      {0.5, 1.2, 2.0, -1},             // an arbitrary point, rear bar
  };
  return points;
}

std::string Describe(const FdPoint& pt) {
  return "K_e " + std::to_string(pt.ke) + ", R " + std::to_string(pt.ratio) + ", t_c " + std::to_string(pt.t_c);
}

// Relative error of a against b, scaled by |b| (vectors).
double RelError(const Vector2& a, const Vector2& b) { return (a - b).norm() / std::max(b.norm(), 1e-12); }

design::CaptureConstraint ConstraintAt(const SwingUpProblem& p, double ke, double ratio, double t, int side) {
  design::CaptureConstraint o;
  EXPECT_TRUE(design::EvaluateCaptureConstraint(p, ke, ratio, t, side, o)) << ke << " " << ratio << " " << t;
  return o;
}

// Central differences of the constraint's offset and velocity in K_e, R and t_c.
struct Differences {
  Vector2 d_ke, d_ratio, velocity, dv_ke, dv_ratio, acceleration;
};

Differences CentralDifferences(const SwingUpProblem& p, const FdPoint& pt, double h_rel, double h_t) {
  const double hk = h_rel * pt.ke, hr = h_rel * pt.ratio;
  const auto kp = ConstraintAt(p, pt.ke + hk, pt.ratio, pt.t_c, pt.side);
  const auto km = ConstraintAt(p, pt.ke - hk, pt.ratio, pt.t_c, pt.side);
  const auto rp = ConstraintAt(p, pt.ke, pt.ratio + hr, pt.t_c, pt.side);
  const auto rm = ConstraintAt(p, pt.ke, pt.ratio - hr, pt.t_c, pt.side);
  const auto tp = ConstraintAt(p, pt.ke, pt.ratio, pt.t_c + h_t, pt.side);
  const auto tm = ConstraintAt(p, pt.ke, pt.ratio, pt.t_c - h_t, pt.side);
  Differences d;
  d.d_ke = (kp.offset - km.offset) / (2 * hk);
  d.d_ratio = (rp.offset - rm.offset) / (2 * hr);
  d.velocity = (tp.offset - tm.offset) / (2 * h_t);
  d.dv_ke = (kp.velocity - km.velocity) / (2 * hk);
  d.dv_ratio = (rp.velocity - rm.velocity) / (2 * hr);
  d.acceleration = (tp.velocity - tm.velocity) / (2 * h_t);
  return d;
}

struct Errors {
  double d_ke, d_ratio, velocity, acceleration, dv_ke, dv_ratio;
  double sensitivity_max() const { return std::max({d_ke, d_ratio, dv_ke, dv_ratio}); }
};

Errors Compare(const design::CaptureConstraint& c, const Differences& d) {
  return {RelError(c.d_ke, d.d_ke),
          RelError(c.d_ratio, d.d_ratio),
          RelError(c.velocity, d.velocity),
          RelError(c.acceleration, d.acceleration),
          RelError(c.dvelocity.col(0), d.dv_ke),
          RelError(c.dvelocity.col(1), d.dv_ratio)};
}

// The reference derivatives: central differences of runs at rtol 1e-11 with h = 1e-4 relative
// in (K_e, R) and 1e-4 s in t_c. Measured while writing this test: these quotients agree with
// h = 1e-3 and 1e-5 and with rtol 1e-12 to <= 3e-6 relative (truncation O(h^2) ~ 1e-8, noise
// ~ integration error / h).
Differences ReferenceDerivatives(const FdPoint& pt) {
  SwingUpProblem fine = Problem(pt.ke, pt.ratio);
  fine.rtol = 1e-11;
  return CentralDifferences(fine, pt, 1e-4, 1e-4);
}

// With a voltage-pulse kick (5 V for 0.1 s) the sensitivities start at the end of the pulse:
// checked like the others at the default rtol. Tolerance 1e-5 relative (as below).
TEST(SwingUpCaptureConstraint, PulseKickDerivativesMatchCentralDifferences) {
  const FdPoint pt{0.0447, 1.3, 4.2, 1};
  SwingUpProblem p = Problem(pt.ke, pt.ratio), fine = Problem(pt.ke, pt.ratio);
  p.kick.voltage = fine.kick.voltage = 5.0;
  p.kick.duration = fine.kick.duration = 0.1;
  fine.rtol = 1e-11;
  design::CaptureConstraint c;
  ASSERT_TRUE(design::EvaluateCaptureConstraint(p, pt.ke, pt.ratio, pt.t_c, pt.side, c));
  const Errors e = Compare(c, CentralDifferences(fine, pt, 1e-4, 1e-4));
  EXPECT_LT(e.d_ke, 1e-5);
  EXPECT_LT(e.d_ratio, 1e-5);
  EXPECT_LT(e.velocity, 1e-5);
  EXPECT_LT(e.acceleration, 1e-5);
  EXPECT_LT(e.dv_ke, 1e-5);
  EXPECT_LT(e.dv_ratio, 1e-5);
  std::printf("[measured] pulse kick, rtol 1e-9 vs FD: d_ke %.2e d_ratio %.2e velocity %.2e acceleration %.2e "
              "dv/dke %.2e dv/dR %.2e\n",
              e.d_ke, e.d_ratio, e.velocity, e.acceleration, e.dv_ke, e.dv_ratio);
}

// The constraint at the problem's default rtol (1e-9, what the Ipopt refinement uses): the
// offset and velocity against an independent run, and the CVODES sensitivities, d velocity and
// the acceleration against the reference differences. Tolerance 1e-5 relative: 3x the
// reference's own uncertainty (the sensitivities measured ~1e-7 to 1e-6 here).
TEST(SwingUpCaptureConstraint, DerivativesMatchCentralDifferences) {
  for (const FdPoint& pt : FdPoints()) {
    SCOPED_TRACE(Describe(pt));
    const SwingUpProblem p = Problem(pt.ke, pt.ratio);
    design::CaptureConstraint c;
    ASSERT_TRUE(design::EvaluateCaptureConstraint(p, pt.ke, pt.ratio, pt.t_c, pt.side, c));
    // The offset and velocity against an independent run to t_c (no bars, but with the theta2
    // limit guard, so its steps differ slightly): 1e-8, ten times rtol.
    brachio::sim::SimulationOptions o = IndependentOptions(p, pt.t_c, 0.0);
    o.bars.clear();
    o.stop_at_joint_limit = false;
    const LawVoltage law = Law(p, pt.ke, pt.ratio);
    const brachio::sim::SimulationResult r = brachio::sim::Simulate(p.plant, law, Kicked(p), o);
    ASSERT_TRUE(r.ok());
    const Vector2 bar(pt.side >= 0 ? p.spacing : -p.spacing, 0.0);
    EXPECT_LT((c.offset - (brachio::model::GripperPosition(p.plant, r.final_state.head<2>()) - bar)).norm(), 1e-8);
    EXPECT_LT((c.velocity - brachio::model::GripperVelocity(p.plant, r.final_state)).norm(), 1e-8);

    const Errors e = Compare(c, ReferenceDerivatives(pt));
    EXPECT_LT(e.d_ke, 1e-5);
    EXPECT_LT(e.d_ratio, 1e-5);
    EXPECT_LT(e.velocity, 1e-5);
    EXPECT_LT(e.acceleration, 1e-5);
    EXPECT_LT(e.dv_ke, 1e-5);
    EXPECT_LT(e.dv_ratio, 1e-5);
    std::printf("[measured] rtol 1e-9 vs FD at (%.4g, %.4g, %.3g): d_ke %.2e d_ratio %.2e velocity %.2e "
                "acceleration %.2e dv/dke %.2e dv/dR %.2e\n",
                pt.ke, pt.ratio, pt.t_c, e.d_ke, e.d_ratio, e.velocity, e.acceleration, e.dv_ke, e.dv_ratio);
  }
}

// The brief's setting: rtol 1e-11 in the problem. Tightening the tolerance must not make the
// sensitivities less accurate than at the default 1e-9: error(1e-11) <= max(2 error(1e-9), 1e-5)
// against the same reference differences. (CVODES forms the sensitivity right-hand side by
// internal difference quotients whose state increment scales with the error weights
// 1/(rtol|y| + atol), so their roundoff grows like 1/rtol; see the report.) Central differences
// with h = 1e-6 relative at rtol 1e-11 are printed too, and checked loosely (1e-3) against the
// reference as a sanity check of the reference itself.
TEST(SwingUpCaptureConstraint, TighterToleranceDoesNotDegradeSensitivities) {
  for (const FdPoint& pt : FdPoints()) {
    SCOPED_TRACE(Describe(pt));
    const Differences ref = ReferenceDerivatives(pt);
    SwingUpProblem tight = Problem(pt.ke, pt.ratio);
    tight.rtol = 1e-11;
    design::CaptureConstraint ct;
    ASSERT_TRUE(design::EvaluateCaptureConstraint(tight, pt.ke, pt.ratio, pt.t_c, pt.side, ct));
    const Differences small_h = CentralDifferences(tight, pt, 1e-6, 1e-6 * pt.t_c);
    EXPECT_LT(RelError(small_h.d_ke, ref.d_ke), 1e-3);
    EXPECT_LT(RelError(small_h.d_ratio, ref.d_ratio), 1e-3);
    const Errors brief = Compare(ct, small_h);

    design::CaptureConstraint cd;
    ASSERT_TRUE(design::EvaluateCaptureConstraint(Problem(pt.ke, pt.ratio), pt.ke, pt.ratio, pt.t_c, pt.side, cd));
    const Errors at_default = Compare(cd, ref), at_tight = Compare(ct, ref);
    const double allowed = std::max(2.0 * at_default.sensitivity_max(), 1e-5);
    EXPECT_LE(at_tight.d_ke, allowed);
    EXPECT_LE(at_tight.d_ratio, allowed);
    EXPECT_LE(at_tight.dv_ke, allowed);
    EXPECT_LE(at_tight.dv_ratio, allowed);
    EXPECT_LT(at_tight.acceleration, 1e-5);  // no sensitivities involved
    std::printf("[measured] rtol 1e-11 at (%.4g, %.4g, %.3g): vs reference d_ke %.2e d_ratio %.2e dv/dke %.2e "
                "dv/dR %.2e (at rtol 1e-9 worst %.2e); vs h = 1e-6 FD d_ke %.2e d_ratio %.2e dv/dke %.2e "
                "dv/dR %.2e velocity %.2e\n",
                pt.ke, pt.ratio, pt.t_c, at_tight.d_ke, at_tight.d_ratio, at_tight.dv_ke, at_tight.dv_ratio,
                at_default.sensitivity_max(), brief.d_ke, brief.d_ratio, brief.dv_ke, brief.dv_ratio, brief.velocity);
  }
}

// The root cause of the failure above, measured directly: the CVODES adapter documents that
// CVODES perturbs the parameter "by about sqrt(rtol)·|scale|" to form the sensitivity
// right-hand side. A voltage source that records the K_e it reads shows the perturbations
// actually used. At least half of them should be within a factor 100 of sqrt(rtol)·K_e.
class ParameterSpy final : public brachio::control::VoltageSource {
 public:
  ParameterSpy(const LawVoltage& law, double nominal, double documented)
      : law_(law), nominal_(nominal), documented_(documented) {}
  double Voltage(double t, const State& x, const Vector2& s) const noexcept override { return law_.Voltage(t, x, s); }
  double VoltageWith(const brachio::control::LawParameters& p, double t, const State& x,
                     const Vector2& s) const noexcept override {
    const double d = std::abs(p[brachio::control::TargetDynamicsLaw::kKe] - nominal_);
    if (d > 0.0) {
      ++perturbed;
      if (d < 1e-2 * documented_) ++tiny;
      smallest = std::min(smallest, d);
    }
    return law_.VoltageWith(p, t, x, s);
  }
  brachio::control::LawParameters Parameters() const noexcept override { return law_.Parameters(); }
  std::string Describe() const override { return "parameter spy"; }
  bool IsFeedback() const noexcept override { return true; }
  bool ReadsFrictionSign(int joint) const noexcept override { return law_.ReadsFrictionSign(joint); }
  mutable long perturbed = 0, tiny = 0;
  mutable double smallest = std::numeric_limits<double>::infinity();

 private:
  const LawVoltage& law_;
  double nominal_, documented_;
};

TEST(SwingUpCaptureConstraint, SensitivityQuotientStepIsAsDocumented) {
  for (const double rtol : {1e-9, 1e-11}) {
    SwingUpProblem p = Problem();
    LawVoltage law = Law(p, p.ke, p.energy_ratio);
    const double documented = std::sqrt(rtol) * p.ke;
    const ParameterSpy spy(law, p.ke, documented);
    brachio::sim::SimulationOptions o;
    o.t_final = 2.47;
    o.output_rate = 0.0;
    o.integrator.rtol = o.integrator.atol = rtol;
    o.stop_at_joint_limit = false;
    o.sensitivity_parameters = {brachio::control::TargetDynamicsLaw::kKe};  // what EvaluateCaptureConstraint does
    const brachio::sim::SimulationResult r = brachio::sim::Simulate(p.plant, spy, Kicked(p), o);
    ASSERT_TRUE(r.ok() && r.sensitivity_valid);
    ASSERT_GT(spy.perturbed, 0);
    EXPECT_LE(2 * spy.tiny, spy.perturbed) << "rtol " << rtol;
    std::printf("[measured] rtol %g: %ld of %ld K_e perturbations below 1%% of sqrt(rtol)*K_e = %.3g; smallest %.3g "
                "(rtol*K_e = %.3g)\n",
                rtol, spy.tiny, spy.perturbed, documented, spy.smallest, rtol * p.ke);
  }
}

// A joint that sticks before t_c makes the sensitivities invalid: the constraint reports
// failure rather than a wrong derivative. The stick is shown by an independent run.
TEST(SwingUpCaptureConstraint, StuckJointIsReportedNotDifferentiated) {
  const SwingUpProblem p = Problem(0.5, 1.2);
  brachio::sim::SimulationOptions o = IndependentOptions(p, 4.3, 0.0);
  o.bars.clear();
  o.stop_at_joint_limit = false;
  const LawVoltage law = Law(p, 0.5, 1.2);
  const brachio::sim::SimulationResult r = brachio::sim::Simulate(p.plant, law, Kicked(p), o);
  ASSERT_TRUE(r.ok());
  const long sticks = std::count_if(r.events.begin(), r.events.end(), [](const brachio::sim::Event& e) {
    return e.kind == brachio::sim::EventKind::kStick;
  });
  ASSERT_GT(sticks, 0) << "the chosen point no longer sticks; pick another";
  design::CaptureConstraint c;
  EXPECT_FALSE(design::EvaluateCaptureConstraint(p, 0.5, 1.2, 4.3, -1, c));
}

TEST(SwingUpCaptureConstraint, RejectsNonPositiveArguments) {
  const SwingUpProblem p = Problem();
  design::CaptureConstraint c;
  EXPECT_FALSE(design::EvaluateCaptureConstraint(p, p.ke, p.energy_ratio, 0.0, 1, c));
  EXPECT_FALSE(design::EvaluateCaptureConstraint(p, 0.0, p.energy_ratio, 1.0, 1, c));
  EXPECT_FALSE(design::EvaluateCaptureConstraint(p, p.ke, -1.0, 1.0, 1, c));
  EXPECT_FALSE(design::EvaluateCaptureConstraint(p, p.ke, std::nan(""), 1.0, 1, c));
}

// --- 4. the Ipopt refinement -----------------------------------------------------------------

// The margin objective with small budgets (20 global + 5 local evaluations, about 2 s unloaded): the refinement must end with the
// gripper on the bar to 1e-6 m, and an independent simulation to the exact capture time with
// the refined gains (no bars, so it runs through) must put the gripper there too.
TEST(SwingUpSearch, MarginSearchRefinementPutsTheGripperOnTheBar) {
  const SwingUpProblem base = Problem(0.47, 1.1);
  design::SwingUpSearchOptions so;
  so.objective = design::SwingUpObjective::kMargin;
  so.global_evaluations = 20;
  so.local_evaluations = 5;
  so.threads = 2;
  const design::SwingUpDesign d = design::SearchSwingUp(base, so);
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  ASSERT_TRUE(d.refined) << d.refinement.message;
  EXPECT_TRUE(d.refinement.converged()) << d.refinement.message;
  EXPECT_LE(d.exact_capture_error, 1e-6);
  EXPECT_GE(d.ke, so.ke_min);
  EXPECT_LE(d.ke, so.ke_max);
  EXPECT_GE(d.energy_ratio, so.ratio_min);
  EXPECT_LE(d.energy_ratio, so.ratio_max);
  EXPECT_GT(d.margin, 0.0);  // a capture-consistent centre has a positive margin
  ASSERT_TRUE(d.evaluation.capture_consistent);
  ASSERT_NE(d.evaluation.side, 0);

  // Independent: simulate the refined design to exact_capture_time, no bars.
  SwingUpProblem p = base;
  p.ke = d.ke;
  p.energy_ratio = d.energy_ratio;
  brachio::sim::SimulationOptions o = IndependentOptions(p, d.exact_capture_time, 0.0);
  o.bars.clear();
  o.integrator.rtol = o.integrator.atol = 1e-11;  // tighter than the design's 1e-9
  o.stop_at_joint_limit = false;
  const LawVoltage law = Law(p, d.ke, d.energy_ratio);
  const brachio::sim::SimulationResult r = brachio::sim::Simulate(p.plant, law, Kicked(p), o);
  ASSERT_TRUE(r.ok()) << r.message;
  const Vector2 bar(d.evaluation.side * p.spacing, 0.0);
  const double miss = BarDistance(p.plant, r.final_state, bar);
  EXPECT_LE(miss, 1e-6);
  // The rollout with the refined gains enters the tolerance circle before the exact capture,
  // by at most the time to cross it at the capture speed (with a factor 2 for deceleration).
  EXPECT_LT(d.evaluation.capture_time, d.exact_capture_time);
  EXPECT_LT(d.exact_capture_time - d.evaluation.capture_time, 2.0 * p.tolerance / d.evaluation.capture_speed);
  // And the independent rollout with bars agrees with the returned evaluation.
  const brachio::sim::SimulationResult rb =
      brachio::sim::Simulate(p.plant, law, Kicked(p), IndependentOptions(p, p.horizon, p.output_rate));
  ASSERT_NE(rb.FirstCapture(), nullptr);
  EXPECT_NEAR(rb.FirstCapture()->t, d.evaluation.capture_time, 1e-9);
  std::printf("[measured] margin search: K_e %.6g R %.6g margin %.3g, exact t_c %.6f s, reported error %.3e m, "
              "independent |gripper - bar| %.3e m, %d rollouts, %.2f s\n",
              d.ke, d.energy_ratio, d.margin, d.exact_capture_time, d.exact_capture_error, miss, d.rollouts,
              d.report.solve_seconds);
}

// The time objective: the result must be capture-consistent (checked by an independent run
// against the model limits) and at least as fast as the best capture-consistent design of a
// 12 x 9 grid over the same box, to 0.02 s (the grid is coarse; DIRECT-L sees 400 points).
TEST(SwingUpSearch, TimeSearchIsCaptureConsistentAndBeatsAGrid) {
  const SwingUpProblem base = Problem(0.47, 1.1);
  design::SwingUpSearchOptions so;
  so.objective = design::SwingUpObjective::kTime;
  const design::SwingUpDesign d = design::SearchSwingUp(base, so);
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  ASSERT_TRUE(d.evaluation.capture_consistent);

  SwingUpProblem p = base;
  p.ke = d.ke;
  p.energy_ratio = d.energy_ratio;
  const LawVoltage law = Law(p, d.ke, d.energy_ratio);
  const brachio::sim::SimulationResult r =
      brachio::sim::Simulate(p.plant, law, Kicked(p), IndependentOptions(p, p.horizon, p.output_rate));
  ASSERT_NE(r.FirstCapture(), nullptr);
  EXPECT_NEAR(r.FirstCapture()->t, d.evaluation.capture_time, 1e-9);
  EXPECT_LE(r.peak_voltage, p.limits.voltage);
  EXPECT_LE(r.peak_elbow_speed, p.limits.elbow_speed);
  if (d.refined) {
    EXPECT_LE(d.exact_capture_error, 1e-6);
  } else {
    EXPECT_FALSE(d.refinement.message.empty());
  }

  std::vector<double> ke, ratio;
  for (int i = 0; i < 12; ++i) ke.push_back(so.ke_min + (so.ke_max - so.ke_min) * i / 11.0);
  for (int j = 0; j < 9; ++j) ratio.push_back(so.ratio_min + (so.ratio_max - so.ratio_min) * j / 8.0);
  const design::CaptureMap map = design::EvaluateCaptureMap(base, ke, ratio, 2, nullptr);
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : map.cells) {
    if (c.capture_consistent) best = std::min(best, c.capture_time);
  }
  ASSERT_TRUE(std::isfinite(best)) << "no capture-consistent design on the grid";
  EXPECT_LE(d.evaluation.capture_time, best + 0.02);
  std::printf("[measured] time search: K_e %.6g R %.6g t_c %.4f s (grid best %.4f s), refined %d: %s\n", d.ke,
              d.energy_ratio, d.evaluation.capture_time, best, d.refined ? 1 : 0, d.refinement.message.c_str());
}

TEST(SwingUpSearch, BadBoundsAreInputErrors) {
  const SwingUpProblem base = Problem();
  design::SwingUpSearchOptions so;
  so.ke_min = 1.0;
  so.ke_max = 0.5;
  EXPECT_THROW(design::SearchSwingUp(base, so), brachio::InputError);
  so = {};
  so.ratio_min = 0.0;
  EXPECT_THROW(design::SearchSwingUp(base, so), brachio::InputError);
}

// --- 5. the objective ------------------------------------------------------------------------

SwingUpEvaluation Failing(double min_miss) {
  SwingUpEvaluation e;
  e.ok = true;
  e.min_miss = min_miss;
  return e;
}

// Finite for failing designs (including degenerate closest approaches), strictly increasing
// with the closest approach, and above every capture-consistent design (whose objective is its
// capture time, at most the horizon).
TEST(SwingUpObjective, FiniteAndGraded) {
  const SwingUpProblem p = Problem();
  for (const double miss : {0.0, 0.021, 0.3, 1.0, 5.0, std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_TRUE(std::isfinite(design::SwingUpTimeObjective(p, Failing(miss)))) << miss;
  }
  SwingUpEvaluation not_ok = Failing(std::numeric_limits<double>::infinity());
  not_ok.ok = false;
  EXPECT_TRUE(std::isfinite(design::SwingUpTimeObjective(p, not_ok)));

  // Seeded random pairs of misses within reach (< l1 + l2 + d = 1.6 m): closer is smaller.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> miss(0.0, 1.6), time(0.0, p.horizon);
  for (int k = 0; k < 200; ++k) {
    double a = miss(rng), b = miss(rng);
    if (a > b) std::swap(a, b);
    if (b - a < 1e-9) continue;
    EXPECT_LT(design::SwingUpTimeObjective(p, Failing(a)), design::SwingUpTimeObjective(p, Failing(b))) << a << " " << b;
    // A capture-consistent design at any time within the horizon beats any failing one.
    SwingUpEvaluation good;
    good.ok = good.captured = good.capture_consistent = true;
    good.capture_time = time(rng);
    good.min_miss = p.tolerance;
    EXPECT_LT(design::SwingUpTimeObjective(p, good), design::SwingUpTimeObjective(p, Failing(a)));
    // A capture that exceeded a limit also ranks below every capture-consistent design.
    SwingUpEvaluation over = good;
    over.capture_consistent = false;
    over.elbow_speed_exceeded = true;
    EXPECT_LT(design::SwingUpTimeObjective(p, good), design::SwingUpTimeObjective(p, over));
  }
  SwingUpEvaluation at_horizon;
  at_horizon.ok = at_horizon.captured = at_horizon.capture_consistent = true;
  at_horizon.capture_time = p.horizon;
  EXPECT_LT(design::SwingUpTimeObjective(p, at_horizon), design::SwingUpTimeObjective(p, Failing(0.0)));
  EXPECT_DOUBLE_EQ(design::SwingUpTimeObjective(p, at_horizon), p.horizon);  // the documented value: t_c
}

// The same on real evaluations of a map: every value finite; every capture-consistent cell
// scores below every other; among failing cells that did not capture, the order follows min_miss.
TEST(SwingUpObjective, RanksRealEvaluations) {
  const SwingUpProblem base = Problem();
  const std::vector<double> ke = {0.01, 0.05, 0.1, 0.2374, 0.5, 1.0, 1.5};
  const std::vector<double> ratio = {0.9, 1.0, 1.0569, 1.15, 1.3};
  const design::CaptureMap map = design::EvaluateCaptureMap(base, ke, ratio, 2, nullptr);
  double worst_good = -1.0, best_bad = std::numeric_limits<double>::infinity();
  std::vector<std::pair<double, double>> missed;  // (min_miss, objective)
  for (const auto& c : map.cells) {
    const double f = design::SwingUpTimeObjective(base, c);
    ASSERT_TRUE(std::isfinite(f));
    if (c.capture_consistent) {
      worst_good = std::max(worst_good, f);
      EXPECT_DOUBLE_EQ(f, c.capture_time);
    } else {
      best_bad = std::min(best_bad, f);
      if (!c.captured) missed.emplace_back(c.min_miss, f);
    }
  }
  ASSERT_GE(worst_good, 0.0) << "no capture-consistent cell";
  ASSERT_TRUE(std::isfinite(best_bad)) << "no failing cell";
  EXPECT_LT(worst_good, best_bad);
  std::sort(missed.begin(), missed.end());
  for (std::size_t k = 1; k < missed.size(); ++k) {
    if (missed[k].first > missed[k - 1].first) {
      EXPECT_LT(missed[k - 1].second, missed[k].second);
    }
  }
}

// --- 6. the NLopt and Ipopt adapters ---------------------------------------------------------

double ShiftedQuadratic(const std::vector<double>& x) {
  return (x[0] - 0.3) * (x[0] - 0.3) + 2.0 * (x[1] + 0.7) * (x[1] + 0.7) + 1.5;
}

TEST(MinimizeBox, GlobalDirectFindsAShiftedQuadratic) {
  std::vector<double> x = {0.9, 0.9};
  double best = 0.0;
  const design::SolverReport r = design::MinimizeBox(ShiftedQuadratic, x, {-1.0, -1.0}, {1.0, 1.0},
                                                     design::BoxAlgorithm::kGlobalDirect, 300, 7, &best);
  EXPECT_TRUE(r.converged()) << r.message;  // a global method "converges" on its budget
  EXPECT_LE(r.iterations, 300 + 2);          // the budget is respected (DIRECT may finish its sweep)
  // DIRECT-L on a 2-D quadratic with 300 evaluations: within 1e-2 of (0.3, -0.7).
  EXPECT_NEAR(x[0], 0.3, 1e-2);
  EXPECT_NEAR(x[1], -0.7, 1e-2);
  EXPECT_NEAR(best, ShiftedQuadratic(x), 1e-15);  // the value reported is that of the point
  EXPECT_NEAR(best, 1.5, 1e-3);
}

TEST(MinimizeBox, LocalSubplexFindsAShiftedQuadratic) {
  std::vector<double> x = {0.9, 0.9};
  double best = 0.0;
  const design::SolverReport r = design::MinimizeBox(ShiftedQuadratic, x, {-1.0, -1.0}, {1.0, 1.0},
                                                     design::BoxAlgorithm::kLocalSubplex, 2000, 7, &best);
  EXPECT_TRUE(r.converged()) << r.message;
  // ftol_abs 1e-9 (or xtol_rel 1e-6): within sqrt(1e-9) = 3e-5 of the minimiser; 1e-4.
  EXPECT_NEAR(x[0], 0.3, 1e-4);
  EXPECT_NEAR(x[1], -0.7, 1e-4);
  EXPECT_NEAR(best, 1.5, 1e-9);
}

TEST(MinimizeBox, MinimumOutsideTheBoxEndsOnTheBound) {
  // Unconstrained minimum at (2, -0.7); on the box [-1, 1]² the minimiser is (1, -0.7).
  const design::BoxObjective f = [](const std::vector<double>& x) {
    return (x[0] - 2.0) * (x[0] - 2.0) + (x[1] + 0.7) * (x[1] + 0.7);
  };
  std::vector<double> x = {0.0, 0.0};
  double best = 0.0;
  design::MinimizeBox(f, x, {-1.0, -1.0}, {1.0, 1.0}, design::BoxAlgorithm::kLocalSubplex, 2000, 1, &best);
  // The polish stops at ftol_abs 1e-9 at the latest, so |x - x*| <~ sqrt(1e-9) = 3e-5 in a
  // direction of unit curvature: 1e-4.
  EXPECT_NEAR(x[0], 1.0, 1e-4);
  EXPECT_NEAR(x[1], -0.7, 1e-4);
  EXPECT_NEAR(best, 1.0, 1e-8);
}

TEST(MinimizeBox, LocalBudgetRunsOut) {
  std::vector<double> x = {0.9, 0.9};
  const design::SolverReport r = design::MinimizeBox(ShiftedQuadratic, x, {-1.0, -1.0}, {1.0, 1.0},
                                                     design::BoxAlgorithm::kLocalSubplex, 5, 1, nullptr);
  EXPECT_EQ(r.status, design::SolverStatus::kMaxIterations) << r.message;
  EXPECT_EQ(r.iterations, 5);
}

// An objective that throws or returns NaN in part of the box: no exception escapes, the search
// still finds the minimum in the good part (the bad part is treated as the worst value).
TEST(MinimizeBox, FailingEvaluationsDoNotCrash) {
  int bad_calls = 0;
  const design::BoxObjective f = [&](const std::vector<double>& x) {
    if (x[0] > 0.6) {
      ++bad_calls;
      if (x[1] > 0.0) throw std::runtime_error("cannot evaluate");
      return std::numeric_limits<double>::quiet_NaN();
    }
    return ShiftedQuadratic(x);
  };
  for (const auto algorithm : {design::BoxAlgorithm::kGlobalDirect, design::BoxAlgorithm::kLocalSubplex}) {
    std::vector<double> x = {0.9, 0.9};
    if (algorithm == design::BoxAlgorithm::kLocalSubplex) x = {0.5, 0.5};
    double best = 0.0;
    design::SolverReport r;
    EXPECT_NO_THROW(r = design::MinimizeBox(f, x, {-1.0, -1.0}, {1.0, 1.0}, algorithm, 400, 3, &best));
    EXPECT_TRUE(std::isfinite(best));
    EXPECT_NEAR(x[0], 0.3, 2e-2);
    EXPECT_NEAR(x[1], -0.7, 2e-2);
  }
  EXPECT_GT(bad_calls, 0);  // the bad region was visited
}

// min x0² + x1² + x2² s.t. x0 + x1 + x2 = 3, x0 − x1 = 1: the minimum-norm point of the affine
// set, x = Aᵀ(AAᵀ)⁻¹b = (1.5, 0.5, 1).
class ProjectionNlp : public design::SmallNlp {
 public:
  int variables() const override { return 3; }
  int constraints() const override { return 2; }
  bool Evaluate(const double* x, double& f, double* grad, double* g, double* jac) override {
    ++evaluations;
    f = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    for (int i = 0; i < 3; ++i) grad[i] = 2.0 * x[i];
    g[0] = x[0] + x[1] + x[2] - 3.0;
    g[1] = x[0] - x[1] - 1.0;
    const double j[6] = {1, 1, 1, 1, -1, 0};
    std::copy(j, j + 6, jac);
    return true;
  }
  int evaluations = 0;
};

TEST(SolveWithIpopt, LinearlyConstrainedQuadratic) {
  ProjectionNlp nlp;
  std::vector<double> x = {0.0, 0.0, 0.0};
  const design::SolverReport r = design::SolveWithIpopt(nlp, x, {-10, -10, -10}, {10, 10, 10}, design::IpoptOptions{});
  ASSERT_TRUE(r.converged()) << r.message;
  EXPECT_NEAR(x[0], 1.5, 1e-6);
  EXPECT_NEAR(x[1], 0.5, 1e-6);
  EXPECT_NEAR(x[2], 1.0, 1e-6);
  EXPECT_LE(r.residual, 1e-9);  // constr_viol_tol
  EXPECT_GT(r.iterations, 0);
}

// min x0 + x1 s.t. x0² + x1² = 2: on the circle of radius √2 the minimum is at (−1, −1), f = −2.
// With Evaluate failing (returning false) wherever x0 + x1 < -2.3, just past the optimum in the
// descent direction, where early long steps from (1, 0.8) land: Ipopt must cut those steps
// back, not crash, and still reach the optimum.
class CircleNlp : public design::SmallNlp {
 public:
  explicit CircleNlp(bool fail_right) : fail_right_(fail_right) {}
  int variables() const override { return 2; }
  int constraints() const override { return 1; }
  bool Evaluate(const double* x, double& f, double* grad, double* g, double* jac) override {
    ++evaluations;
    if (fail_right_ && x[0] + x[1] < -2.3) {
      ++failures;
      return false;
    }
    f = x[0] + x[1];
    grad[0] = grad[1] = 1.0;
    g[0] = x[0] * x[0] + x[1] * x[1] - 2.0;
    jac[0] = 2.0 * x[0];
    jac[1] = 2.0 * x[1];
    return true;
  }
  int evaluations = 0, failures = 0;

 private:
  bool fail_right_;
};

TEST(SolveWithIpopt, NonlinearEqualityConstraint) {
  CircleNlp nlp(false);
  std::vector<double> x = {1.0, 0.8};
  const design::SolverReport r = design::SolveWithIpopt(nlp, x, {-5, -5}, {5, 5}, design::IpoptOptions{});
  ASSERT_TRUE(r.converged()) << r.message;
  EXPECT_NEAR(x[0], -1.0, 1e-6);
  EXPECT_NEAR(x[1], -1.0, 1e-6);
}

TEST(SolveWithIpopt, FailingEvaluationsAreCutBackNotFatal) {
  CircleNlp nlp(true);
  std::vector<double> x = {1.0, 0.8};
  design::SolverReport r;
  EXPECT_NO_THROW(r = design::SolveWithIpopt(nlp, x, {-5, -5}, {5, 5}, design::IpoptOptions{}));
  EXPECT_TRUE(r.converged()) << r.message;
  EXPECT_NEAR(x[0], -1.0, 1e-6);
  EXPECT_NEAR(x[1], -1.0, 1e-6);
  EXPECT_GT(nlp.failures, 0);  // the failing region was hit
  std::printf("[measured] Ipopt with a failing region: %d evaluations, %d failed; %s\n", nlp.evaluations, nlp.failures,
              r.message.c_str());
}

// An NLP that cannot be evaluated even at the start: a non-converged status, no crash.
class NeverNlp : public design::SmallNlp {
 public:
  int variables() const override { return 2; }
  int constraints() const override { return 1; }
  bool Evaluate(const double*, double&, double*, double*, double*) override { return false; }
};

TEST(SolveWithIpopt, UnevaluableProblemReportsFailure) {
  NeverNlp nlp;
  std::vector<double> x = {0.5, 0.5};
  design::SolverReport r;
  EXPECT_NO_THROW(r = design::SolveWithIpopt(nlp, x, {-1, -1}, {1, 1}, design::IpoptOptions{}));
  EXPECT_FALSE(r.converged());
  EXPECT_FALSE(r.message.empty());
}

// NaN in the gradient counts as a failed evaluation too (the adapter checks finiteness).
class NanGradientNlp : public design::SmallNlp {
 public:
  int variables() const override { return 2; }
  int constraints() const override { return 1; }
  bool Evaluate(const double* x, double& f, double* grad, double* g, double* jac) override {
    f = x[0] + x[1];
    grad[0] = std::numeric_limits<double>::quiet_NaN();
    grad[1] = 1.0;
    g[0] = x[0] - x[1];
    jac[0] = 1.0;
    jac[1] = -1.0;
    return true;
  }
};

TEST(SolveWithIpopt, NanGradientReportsFailure) {
  NanGradientNlp nlp;
  std::vector<double> x = {0.5, 0.5};
  design::SolverReport r;
  EXPECT_NO_THROW(r = design::SolveWithIpopt(nlp, x, {-1, -1}, {1, 1}, design::IpoptOptions{}));
  EXPECT_FALSE(r.converged());
}

// Two threads solving at once (the adapter serialises MUMPS): both answers are right.
TEST(SolveWithIpopt, ConcurrentSolvesAreSafe) {
  std::vector<double> xa = {0.0, 0.0, 0.0}, xb = {1.0, 0.8};
  design::SolverReport ra, rb;
  std::thread t([&] {
    ProjectionNlp nlp;
    ra = design::SolveWithIpopt(nlp, xa, {-10, -10, -10}, {10, 10, 10}, design::IpoptOptions{});
  });
  CircleNlp circle(false);
  rb = design::SolveWithIpopt(circle, xb, {-5, -5}, {5, 5}, design::IpoptOptions{});
  t.join();
  ASSERT_TRUE(ra.converged() && rb.converged());
  EXPECT_NEAR(xa[0], 1.5, 1e-6);
  EXPECT_NEAR(xb[0], -1.0, 1e-6);
}

// --- validation ------------------------------------------------------------------------------

TEST(SwingUpValidate, NamesTheFlag) {
  auto expect_flag = [](SwingUpProblem p, const std::string& flag) {
    try {
      design::ValidateSwingUp(p);
      ADD_FAILURE() << "accepted, expected an error naming " << flag;
    } catch (const brachio::InputError& e) {
      EXPECT_EQ(e.source(), flag);
    }
  };
  SwingUpProblem p = Problem();
  EXPECT_NO_THROW(design::ValidateSwingUp(p));
  p.spacing = 1.0;  // = l1 + l2: unreachable
  expect_flag(p, "--spacing");
  p = Problem(0.0);
  expect_flag(p, "--ke");
  p = Problem(std::numeric_limits<double>::infinity());
  expect_flag(p, "--ke");
  p = Problem(0.2, 0.0);
  expect_flag(p, "--energy-ratio");
  p = Problem();
  p.omega = std::nan("");
  expect_flag(p, "--omega");
  p = Problem();
  p.tolerance = 0.0;
  expect_flag(p, "--tolerance");
  p = Problem();
  p.horizon = -1.0;
  expect_flag(p, "--horizon");
  p = Problem();
  p.kick.speed = 0.0;
  expect_flag(p, "--kick-speed");
  p = Problem();
  p.kick.duration = 0.1;
  p.kick.voltage = 0.0;
  expect_flag(p, "--kick-voltage");
  EXPECT_THROW(design::ParseCaptureSide("left", "--side"), brachio::InputError);
  EXPECT_THROW(design::ParseSwingUpObjective("foo", "--objective"), brachio::InputError);
  EXPECT_EQ(design::ParseCaptureSide("rear", "--side"), design::CaptureSide::kRear);
  EXPECT_EQ(design::ParseSwingUpObjective("margin", "--objective"), design::SwingUpObjective::kMargin);
}

}  // namespace
