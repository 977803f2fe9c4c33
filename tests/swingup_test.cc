// Tests of the swing-up design layer (brachio::design, swingup.h and optimizers.h): capture
// detection by event, capture maps against serial evaluations, the capture constraint's
// forward sensitivities (dopri5's, the default integrator) against finite differences, the
// Ipopt exact-capture refinement checked by an independent integration, the search objective,
// and the NLopt/Ipopt adapters on toy problems with closed-form answers.
//
// Expected values come from analytic facts, finite differences, or the RK4 reference below: a
// fixed-step integration of the closed loop written here, independent of brachio::sim::Simulate
// (which every evaluation runs on), never from the function under test. Measured values are
// printed ("[measured] ...") so that the report can quote them.

#include <Eigen/LU>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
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
// an input, its outcome is checked against the RK4 reference below.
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

// The law of eq. (9) built directly from the control layer.
LawVoltage Law(const SwingUpProblem& p, double ke, double ratio) {
  return LawVoltage(TargetDynamicsLaw(p.controller, TargetDynamics::SwingUp(p.omega, ke, ratio, p.pumping)));
}

State Kicked(const SwingUpProblem& p) { return brachio::sim::ApplyElbowImpulse(p.plant, State::Zero(), p.kick.speed); }

double BarDistance(const Parameters& p, const State& x, const Vector2& bar) {
  return (brachio::model::GripperPosition(p, x.head<2>()) - bar).norm();
}

double NearestBarDistance(const SwingUpProblem& p, const State& x) {
  return std::min(BarDistance(p.plant, x, Vector2(p.spacing, 0.0)), BarDistance(p.plant, x, Vector2(-p.spacing, 0.0)));
}

// --- the reference: the closed loop by fixed-step RK4 ----------------------------------------
//
// An integration of an evaluation's closed loop that shares nothing with sim::Simulate (none of
// the library's integrators, no hybrid system, no friction-mode or event code): the kick (an elbow impulse computed
// here from M⁻¹, or the voltage pulse), the plant of eq. (7) through model::ForwardDynamics with
// its Coulomb friction, and the law of eq. (9) from the control layer (a pure function of the
// state and the friction sign), stepped by classical fourth-order Runge-Kutta at a fixed step.
//
// Coulomb friction makes the right-hand side jump where a joint's velocity changes sign, which
// RK4 cannot step over accurately. The reference handles these crossings explicitly: the
// friction signs are held fixed over a step; when a slipping joint's velocity changes sign in a
// step, the zero is located by bisection on the step length, the step is cut there, and the
// integration restarts with the new sign. It does not model sticking: at every zero it checks
// whether static friction could hold the joint (the torque needed to hold it within c_i) and,
// if it could, stops and records the time in stick_time. A comparison is only meaningful when
// faithful(): the tests assert it. Capture, closest approach and the θ2 limit are located by
// bisection within the step in the same way; swings are the sign changes of θ̇ = θ̇1 + θ̇2/2 from
// step to step before the capture, plus one when captured; peaks are taken at every step.
//
// What it shares with an evaluation is the model and the law (model::ForwardDynamics and
// control::TargetDynamicsLaw, checked on their own in dynamics_test and control_test), so it
// tests the simulator and the evaluation built on it. At the steps used (1e-4 s and 5e-5 s)
// its error is at roundoff, ~1e-14 s in capture times: see ReferenceFor.
struct ReferenceRun {
  bool captured = false;
  int side = 0;                 // +1 front, -1 rear, 0 none
  double capture_time = 0.0;
  double capture_speed = 0.0;
  double min_miss = std::numeric_limits<double>::infinity();
  double min_miss_time = 0.0;
  int swings = 0;
  double peak_voltage = 0.0;
  double peak_law_voltage = 0.0;  // the same, where the law drives (after a pulse kick)
  double peak_elbow_speed = 0.0;
  int reversals = 0;            // friction sign changes (zeros of a joint velocity)
  double stick_time = -1.0;     // first zero where static friction could hold the joint, or -1
  bool ambiguous = false;       // a zero with no unique consistent slip direction
  bool joint_limit = false;
  double t_end = 0.0;
  State final_state = State::Zero();
  std::vector<std::pair<double, State>> samples;  // (t, x) at the multiples of sample_period
  bool faithful() const { return stick_time < 0.0 && !ambiguous; }
};

struct ReferenceSettings {
  double step = 1e-4;         // s
  double t_final = 0.0;       // s
  std::vector<int> sides;     // bars counted for capture: +1 at x = d, -1 at x = -d
  bool stop_at_capture = true;
  bool stop_at_joint_limit = true;  // end at |θ2| = the model's θ2 limit
  double sample_period = 0.0;       // > 0: the state at every multiple of it goes to samples, s
};

class ReferenceLoop {
 public:
  explicit ReferenceLoop(const SwingUpProblem& p)
      : p_(p), law_(p.controller, TargetDynamics::SwingUp(p.omega, p.ke, p.energy_ratio, p.pumping)) {}

  ReferenceRun Run(const ReferenceSettings& settings) const;

 private:
  // The voltage in the pulse (`pulse`: the step lies in [0, T]) or from the law.
  double Voltage(bool pulse, const State& x, const Vector2& s) const {
    return pulse ? p_.kick.voltage : law_.Voltage(x, s);
  }
  State Rate(bool pulse, const State& x, const Vector2& s) const {
    State f;
    f.head<2>() = x.tail<2>();
    f.tail<2>() = brachio::model::ForwardDynamics(p_.plant, x, Voltage(pulse, x, s), s);
    return f;
  }
  State Rk4(bool pulse, const State& x, const Vector2& s, double h) const {
    const State k1 = Rate(pulse, x, s);
    const State k2 = Rate(pulse, x + 0.5 * h * k1, s);
    const State k3 = Rate(pulse, x + 0.5 * h * k2, s);
    const State k4 = Rate(pulse, x + h * k3, s);
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  // The first tau in (0, h] (to 1e-15 h) with event(Rk4(x, tau)) <= 0, given event(x) > 0 and
  // event(Rk4(x, h)) <= 0.
  template <class Event>
  double Bisect(bool pulse, const State& x, const Vector2& s, double h, const Event& event) const {
    double lo = 0.0, hi = h;
    for (int k = 0; k < 200 && hi - lo > 1e-15 * h; ++k) {
      const double mid = 0.5 * (lo + hi);
      (event(Rk4(pulse, x, s, mid)) > 0.0 ? lo : hi) = mid;
    }
    return hi;
  }
  // The earliest event in a step of length h from x, whose end is `next` if there is none: a
  // velocity zero, a capture or the θ2 limit, each located by bisection on the step length.
  enum class EventKind { kNone, kZero, kCapture, kLimit };
  struct StepEvent {
    EventKind kind = EventKind::kNone;
    double tau = 0.0;  // s into the step (h when there is none)
    int which = -1;    // the joint (kZero) or the bar (kCapture)
  };
  StepEvent EarliestEvent(bool pulse, const State& x, const State& next, const Vector2& sign, double h,
                          const std::vector<Vector2>& bars, const ReferenceSettings& settings) const;
  // > 0 while the gripper is outside the capture tolerance of `bar`.
  double Gap(const Vector2& bar, const State& y) const {
    return (brachio::model::GripperPosition(p_.plant, y.head<2>()) - bar).squaredNorm() - p_.tolerance * p_.tolerance;
  }
  // The state just after the kick: an elbow impulse J changes q̇ by J M⁻¹ (0, 1), and θ̇ = S needs
  // J = S / (n12 + n22/2); a voltage pulse starts at rest.
  State StartState() const {
    State x = State::Zero();
    if (!p_.kick.IsPulse()) {
      const Vector2 column = brachio::model::MassMatrix(p_.plant, 0.0).inverse().col(1);
      x.tail<2>() = p_.kick.speed / (column[0] + 0.5 * column[1]) * column;
    }
    return x;
  }
  // Friction signs at a zero of the velocities of the joints in `zero` (set exactly to 0 in x):
  // a slip direction is consistent when the joint accelerates that way under it; sticking is
  // possible when, with the joint held (no friction compensation for it in the law), the torque
  // that holds it is within its friction cone.
  Vector2 Decide(bool pulse, const State& x, const Vector2& sign, const std::array<bool, 2>& zero, double t,
                 ReferenceRun& out) const;

  const SwingUpProblem& p_;
  brachio::control::TargetDynamicsLaw law_;
};

Vector2 ReferenceLoop::Decide(bool pulse, const State& x, const Vector2& sign, const std::array<bool, 2>& zero,
                              double t, ReferenceRun& out) const {
  const double cone[2] = {p_.plant.c1, p_.plant.c2};
  int slips = 0;
  Vector2 chosen = sign;
  for (int a = 0; a < (zero[0] ? 3 : 1); ++a) {
    for (int b = 0; b < (zero[1] ? 3 : 1); ++b) {
      const int choice[2] = {a, b};  // 0 held, 1 forward, 2 backward
      Vector2 s = sign;
      bool held[2] = {false, false};
      for (int i = 0; i < 2; ++i) {
        if (!zero[i]) continue;
        held[i] = choice[i] == 0;
        s[i] = choice[i] == 0 ? 0.0 : (choice[i] == 1 ? 1.0 : -1.0);
      }
      const double v = Voltage(pulse, x, s);
      bool consistent = true;
      if (!held[0] && !held[1]) {
        const Vector2 qdd = brachio::model::ForwardDynamics(p_.plant, x, v, s);
        for (int i = 0; i < 2; ++i) consistent = consistent && (!zero[i] || qdd[i] * s[i] > 0.0);
        if (consistent) {
          ++slips;
          chosen = s;
        }
        continue;
      }
      // M q̈ = h − C s − F e_held: a held joint has q̈ = 0 and takes the reaction F.
      const Vector2 h = brachio::model::NonCoulombForce(p_.plant, x, v);
      const brachio::model::Matrix2 m = brachio::model::MassMatrix(p_.plant, x[1]);
      Vector2 reaction = h;
      if (!(held[0] && held[1])) {
        const int j = held[0] ? 0 : 1, i = 1 - j;
        const double qdd_i = (h[i] - cone[i] * s[i]) / m(i, i);
        reaction[j] = h[j] - m(j, i) * qdd_i;
        if (zero[i]) consistent = qdd_i * s[i] > 0.0;
      }
      for (int i = 0; i < 2; ++i) consistent = consistent && (!held[i] || std::abs(reaction[i]) <= cone[i]);
      if (consistent && out.stick_time < 0.0) out.stick_time = t;
    }
  }
  if (slips != 1) out.ambiguous = true;
  return chosen;
}

ReferenceLoop::StepEvent ReferenceLoop::EarliestEvent(bool pulse, const State& x, const State& next,
                                                      const Vector2& sign, double h, const std::vector<Vector2>& bars,
                                                      const ReferenceSettings& settings) const {
  StepEvent found;
  found.tau = h;
  const auto consider = [&](EventKind k, int index, const auto& event) {
    if (event(x) > 0.0 && event(next) <= 0.0) {
      const double at = Bisect(pulse, x, sign, h, event);
      if (found.kind == EventKind::kNone || at < found.tau) {
        found.kind = k;
        found.tau = at;
        found.which = index;
      }
    }
  };
  for (int i = 0; i < 2; ++i) {
    if (sign[i] != 0.0) consider(EventKind::kZero, i, [&, i](const State& y) { return sign[i] * y[2 + i]; });
  }
  for (std::size_t b = 0; b < bars.size(); ++b) {
    consider(EventKind::kCapture, static_cast<int>(b), [&, b](const State& y) { return Gap(bars[b], y); });
  }
  if (settings.stop_at_joint_limit && p_.limits.theta2 > 0.0) {
    consider(EventKind::kLimit, 0, [&](const State& y) { return p_.limits.theta2 - std::abs(y[1]); });
  }
  return found;
}

ReferenceRun ReferenceLoop::Run(const ReferenceSettings& settings) const {
  ReferenceRun out;
  const brachio::model::Parameters& plant = p_.plant;
  std::vector<Vector2> bars;
  for (const int side : settings.sides) bars.emplace_back(side * p_.spacing, 0.0);
  const double pulse_end = p_.kick.IsPulse() ? p_.kick.duration : 0.0;

  State x = StartState();
  const auto sgn = [](double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); };
  Vector2 sign(sgn(x[2]), sgn(x[3]));
  double t = 0.0;
  bool pulse = pulse_end > 0.0;
  if (x[2] == 0.0 || x[3] == 0.0) sign = Decide(pulse, x, sign, {{x[2] == 0.0, x[3] == 0.0}}, t, out);

  const auto approach = [&](std::size_t b, const State& y) {  // > 0 while closing in
    const Vector2 offset = brachio::model::GripperPosition(plant, y.head<2>()) - bars[b];
    return -offset.dot(brachio::model::GripperVelocity(plant, y));
  };
  const auto note = [&](double tn, const State& y, const Vector2& s, bool in_pulse) {
    const double v = std::abs(Voltage(in_pulse, y, s));
    out.peak_voltage = std::max(out.peak_voltage, v);
    if (!in_pulse) out.peak_law_voltage = std::max(out.peak_law_voltage, v);
    out.peak_elbow_speed = std::max(out.peak_elbow_speed, std::abs(y[3]));
    for (std::size_t b = 0; b < bars.size(); ++b) {
      const double d = (brachio::model::GripperPosition(plant, y.head<2>()) - bars[b]).norm();
      if (d < out.min_miss) {
        out.min_miss = d;
        out.min_miss_time = tn;
      }
    }
  };
  note(t, x, sign, pulse);
  int turning = 0;
  double previous_rate = x[2] + 0.5 * x[3];

  long next_sample = 1;
  const auto sample_time = [&] {
    return settings.sample_period > 0.0 ? static_cast<double>(next_sample) * settings.sample_period
                                        : std::numeric_limits<double>::infinity();
  };
  if (settings.sample_period > 0.0) out.samples.emplace_back(t, x);

  while (t < settings.t_final && out.faithful()) {
    double t_stop = std::min({t + settings.step, settings.t_final, sample_time()});
    if (pulse) t_stop = std::min(t_stop, pulse_end);
    const double h = t_stop - t;
    State next = Rk4(pulse, x, sign, h);
    const StepEvent event = EarliestEvent(pulse, x, next, sign, h, bars, settings);
    const EventKind kind = event.kind;
    const double tau = event.tau;
    const int which = event.which;
    if (kind != EventKind::kNone) next = Rk4(pulse, x, sign, tau);
    // A closest approach inside the (possibly cut) step.
    for (std::size_t b = 0; b < bars.size(); ++b) {
      const auto closing = [&, b](const State& y) { return approach(b, y); };
      if (closing(x) > 0.0 && closing(next) <= 0.0) {
        const double at = Bisect(pulse, x, sign, tau, closing);
        note(t + at, Rk4(pulse, x, sign, at), sign, pulse);
      }
    }
    t = kind == EventKind::kNone ? t_stop : t + tau;
    x = next;
    note(t, x, sign, pulse);
    if (t >= sample_time()) {
      out.samples.emplace_back(t, x);
      ++next_sample;
    }
    const double rate = x[2] + 0.5 * x[3];
    if (previous_rate != 0.0 && rate != 0.0 && (rate > 0.0) != (previous_rate > 0.0)) ++turning;
    if (rate != 0.0) previous_rate = rate;

    if (kind == EventKind::kCapture) {
      if (!out.captured) {
        out.captured = true;
        out.side = settings.sides[static_cast<std::size_t>(which)];
        out.capture_time = t;
        out.capture_speed = brachio::model::GripperVelocity(plant, x).norm();
        out.swings = turning + 1;
      }
      if (settings.stop_at_capture) break;
    } else if (kind == EventKind::kLimit) {
      out.joint_limit = true;
      break;
    }
    if (pulse && t >= pulse_end) {
      pulse = false;
      note(t, x, sign, pulse);
    }
    if (kind == EventKind::kZero) {
      std::array<bool, 2> zero{{false, false}};
      zero[static_cast<std::size_t>(which)] = true;
      x[2 + which] = 0.0;
      sign = Decide(pulse, x, sign, zero, t, out);
      ++out.reversals;
      note(t, x, sign, pulse);
    }
  }
  if (!out.captured) out.swings = turning;
  out.t_end = t;
  out.final_state = x;
  return out;
}

ReferenceRun Reference(const SwingUpProblem& p, const ReferenceSettings& settings) {
  return ReferenceLoop(p).Run(settings);
}

// The reference's state at time t (no bars, through the θ2 limit, as the capture constraint
// runs), at step h/2 = 5e-5 s; `halving` receives |x(h) − x(h/2)|, a bound of its error.
ReferenceRun ReferenceTo(const SwingUpProblem& p, double t, double* halving) {
  ReferenceSettings s;
  s.t_final = t;
  s.stop_at_joint_limit = false;
  s.step = 1e-4;
  const ReferenceRun coarse = Reference(p, s);
  s.step = 0.5e-4;
  const ReferenceRun run = Reference(p, s);
  *halving = (coarse.final_state - run.final_state).norm();
  EXPECT_TRUE(run.faithful() && coarse.faithful()) << "the reference could not follow the run (stick at "
                                                   << run.stick_time << " s)";
  EXPECT_EQ(run.t_end, t);
  return run;
}

// The bars an evaluation of p counts, as ReferenceSettings::sides.
std::vector<int> CountedSides(const SwingUpProblem& p) {
  std::vector<int> sides;
  if (p.side != design::CaptureSide::kRear) sides.push_back(1);
  if (p.side != design::CaptureSide::kFront) sides.push_back(-1);
  return sides;
}

// The reference at steps h = 1e-4 s and h/2 for an evaluation of p (its counted bars, to its
// horizon). The h/2 run is the reference; RK4's error falls 16-fold per halving, across the
// friction reversals too (measured on the fast design: capture-time differences 1.5e-8, 9.8e-10,
// 6.3e-11, 4.0e-12, 2.5e-13 s between h = 8, 4, 2, 1, 0.5, 0.25 ms), so its error is below
// |h run − h/2 run|, which ExpectFaithful bounds.
struct ReferencePair {
  ReferenceRun run;     // h/2
  ReferenceRun coarse;  // h
};

ReferencePair ReferenceFor(const SwingUpProblem& p) {
  ReferenceSettings s;
  s.t_final = p.horizon;
  s.sides = CountedSides(p);
  s.step = 1e-4;
  ReferencePair r;
  r.coarse = Reference(p, s);
  s.step = 0.5e-4;
  r.run = Reference(p, s);
  return r;
}

// The reference can be trusted on this run: no joint could have stuck, every friction reversal
// had one consistent direction, both steps agree on the discrete outcome, and their difference
// (an upper bound of the reference's error; ~1e-14 measured) is 100 times below kTightRtol.
void ExpectFaithful(const ReferencePair& r) {
  for (const ReferenceRun* run : {&r.run, &r.coarse}) {
    EXPECT_LT(run->stick_time, 0.0) << "static friction could hold a joint: the reference does not model sticking";
    EXPECT_FALSE(run->ambiguous);
  }
  EXPECT_EQ(r.run.captured, r.coarse.captured);
  EXPECT_EQ(r.run.side, r.coarse.side);
  EXPECT_EQ(r.run.swings, r.coarse.swings);
  EXPECT_EQ(r.run.reversals, r.coarse.reversals);
  EXPECT_EQ(r.run.joint_limit, r.coarse.joint_limit);
  EXPECT_LT(std::abs(r.run.capture_time - r.coarse.capture_time), 1e-11);
  EXPECT_LT(std::abs(r.run.min_miss - r.coarse.min_miss), 1e-12);
}

// Tolerances of an evaluation against the reference: the evaluation's own integration error,
// the reference's being ~1e-14 (ExpectFaithful). Measured on the runs of the tests below
// (captures at 2.5 to 9.2 s, 6 to 26 friction reversals):
struct ReferenceTolerance {
  double rtol;      // the evaluation's integrator tolerances
  double time;      // capture and closest-approach times, s
  double distance;  // closest approach, m
};
// The problem's default rtol 1e-9: measured up to 4.5e-8 s (the rear capture at 9.2 s), 1.5e-9 m.
constexpr ReferenceTolerance kDefaultRtol{1e-9, 1e-7, 1e-8};
// rtol 1e-12: the evaluation converges to the reference; measured up to 4.5e-11 s and 3e-12 m.
constexpr ReferenceTolerance kTightRtol{1e-12, 1e-9, 1e-10};

// --- 1. capture detection ------------------------------------------------------------------

// At 5 Hz output the samples are 0.2 s apart; the gripper crosses the 2 cm tolerance circle in
// a few hundredths of a second, so a sample-based test would miss the capture. The event
// catches it: the dip is shown by the RK4 reference sampled at 5 Hz (every sample outside the
// tolerance up to the first sample after the capture) and at 5 kHz (the dip exists, covers the
// capture time and lasts less than one 5 Hz sample period).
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

  // The RK4 reference of the same closed loop, not stopped at the capture, sampled at 5 kHz
  // up to one 5 Hz period after the capture; every 1000th sample is a 5 Hz sample.
  const double fine_period = 2e-4;
  ReferenceSettings s;
  s.t_final = e.capture_time + period + 1e-3;
  s.sides = CountedSides(p);
  s.stop_at_capture = false;
  s.sample_period = fine_period;
  const ReferenceRun r = Reference(p, s);
  ASSERT_TRUE(r.faithful()) << "the reference could not follow the run";
  ASSERT_EQ(r.t_end, s.t_final);

  // (a) The 5 Hz samples: all outside the tolerance from the start up to the first sample
  // after the capture.
  double closest_sample = std::numeric_limits<double>::infinity();
  int checked = 0;
  for (std::size_t k = 0; k < r.samples.size(); k += 1000) {
    if (r.samples[k].first > e.capture_time + period + 1e-9) break;
    closest_sample = std::min(closest_sample, NearestBarDistance(p, r.samples[k].second));
    ++checked;
  }
  EXPECT_GE(checked, static_cast<int>(e.capture_time / period) + 2);
  // Every sample misses by more than a millimetre beyond the tolerance: clearly not captured.
  EXPECT_GT(closest_sample, p.tolerance + 1e-3) << "a 5 Hz sample is inside the tolerance";
  std::printf("[measured] capture at %.9f s; closest 5 Hz reference sample up to t_c + 0.2 s: %.6f m (tolerance "
              "%.3f m)\n",
              e.capture_time, closest_sample, p.tolerance);

  // (b) The 5 kHz samples: the dip is real and shorter than one 5 Hz period.
  double first_inside = -1.0, last_inside = -1.0, deepest = std::numeric_limits<double>::infinity();
  for (const auto& [t, x] : r.samples) {
    const double dist = NearestBarDistance(p, x);
    deepest = std::min(deepest, dist);
    if (dist <= p.tolerance) {
      if (first_inside < 0.0) first_inside = t;
      last_inside = t;
    }
  }
  ASSERT_GE(first_inside, 0.0) << "no 5 kHz sample inside the tolerance; deepest " << deepest;
  // The first fine sample inside follows the capture by less than one fine sample period
  // (give or take kDefaultRtol.time, the evaluation's capture-time error against the reference).
  EXPECT_GE(first_inside, e.capture_time - kDefaultRtol.time);
  EXPECT_LE(first_inside, e.capture_time + fine_period + kDefaultRtol.time);
  const double dip = last_inside - first_inside + fine_period;  // upper bound of the dip length
  EXPECT_LT(dip, period) << "the dip is not shorter than one output sample";
  EXPECT_LT(deepest, p.tolerance);
  std::printf("[measured] dip inside the tolerance: %.4f s (< %.1f s), deepest %.6f m\n", dip, period, deepest);

  // (c) The distance at the evaluation's capture time itself, from the reference ending there:
  // the tolerance, to 1e-7 m (the capture time's integration error at rtol 1e-9, measured
  // 2.4e-9 s here and bounded by kDefaultRtol.time = 1e-7 s, times the gripper speed, 1.0 m/s).
  double halving = 0.0;
  const ReferenceRun rt = ReferenceTo(p, e.capture_time, &halving);
  const double at_capture = BarDistance(p.plant, rt.final_state, Vector2(p.spacing, 0.0));
  EXPECT_NEAR(at_capture, p.tolerance, 1e-7);
  std::printf("[measured] reference distance at the evaluation's capture time: tolerance %+.3g m\n",
              at_capture - p.tolerance);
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
// (the reference with both bars shows it) must not report a front capture, and must report
// the rear capture when the reference finds it; with a horizon that ends before the rear
// capture, nothing is captured and the closest approach to the rear bar is the reference's.
TEST(SwingUpCapture, SideSelectionMatchesTheReference) {
  const ReferencePair both = ReferenceFor(Problem());
  ExpectFaithful(both);
  ASSERT_TRUE(both.run.captured);
  EXPECT_EQ(both.run.side, 1) << "the design no longer meets the front bar first";

  for (const double horizon : {15.0, 5.0}) {
    SwingUpProblem p = Problem();
    p.side = design::CaptureSide::kRear;
    p.horizon = horizon;
    const ReferencePair r = ReferenceFor(p);
    ExpectFaithful(r);
    EXPECT_EQ(r.run.captured, horizon > 5.0) << "the rear capture moved; pick another horizon";
    for (const ReferenceTolerance& tol : {kDefaultRtol, kTightRtol}) {
      SCOPED_TRACE("horizon " + std::to_string(horizon) + ", rtol " + std::to_string(tol.rtol));
      p.rtol = tol.rtol;
      const SwingUpEvaluation e = design::EvaluateSwingUp(p);
      ASSERT_TRUE(e.ok) << e.message;
      EXPECT_EQ(e.captured, r.run.captured);
      EXPECT_EQ(e.side, r.run.side);
      EXPECT_EQ(e.joint_limit_reached, r.run.joint_limit);
      if (r.run.captured) {
        EXPECT_NEAR(e.capture_time, r.run.capture_time, tol.time);
      } else {
        EXPECT_NEAR(e.min_miss, r.run.min_miss, tol.distance);
        EXPECT_NEAR(e.min_miss_time, r.run.min_miss_time, tol.time);
      }
      std::printf("[measured] rear bar only, horizon %.0f s, rtol %.0e: captured %d/%d, t_c - reference %.3g s, "
                  "min_miss - reference %.3g m (at %.3g s); reference halving %.3g s, %d reversals\n",
                  horizon, tol.rtol, e.captured, r.run.captured, e.capture_time - r.run.capture_time,
                  e.min_miss - r.run.min_miss, e.min_miss_time - r.run.min_miss_time,
                  r.coarse.capture_time - r.run.capture_time, r.run.reversals);
    }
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

// Swings are the turning points of theta before the capture plus the catching swing: the
// evaluation counts them on its 100 Hz samples, the reference at every step (sign changes of
// theta_dot = theta1_dot + theta2_dot / 2). The capture and the peak voltage are compared too.
TEST(SwingUpCapture, SwingCountMatchesTheReference) {
  for (const auto& [ke, ratio] : std::vector<std::pair<double, double>>{{kFastKe, kFastRatio}, {0.0947, 1.0537}}) {
    SwingUpProblem p = Problem(ke, ratio);
    const ReferencePair r = ReferenceFor(p);
    ExpectFaithful(r);
    ASSERT_TRUE(r.run.captured);
    for (const ReferenceTolerance& tol : {kDefaultRtol, kTightRtol}) {
      SCOPED_TRACE("K_e " + std::to_string(ke) + ", R " + std::to_string(ratio) + ", rtol " + std::to_string(tol.rtol));
      p.rtol = tol.rtol;
      const SwingUpEvaluation e = design::EvaluateSwingUp(p);
      ASSERT_TRUE(e.captured);
      EXPECT_EQ(e.swings, r.run.swings);
      EXPECT_EQ(e.side, r.run.side);
      EXPECT_NEAR(e.capture_time, r.run.capture_time, tol.time);
      // The evaluation's peak is the largest |v| at its integrator steps and samples, a few ms
      // apart, so it lies below the peak of the reference's 50 µs grid, by at most about
      // ½ |v''| (2.5 ms)² ≈ 1e-3 V at the peak (|v''| ≈ 400 V/s²; measured 1.4e-4 V), and
      // above it only by the integration error (1e-6 V: the reference grid misses the peak by
      // at most ½ |v''| (25 µs)² ≈ 1.3e-7 V).
      EXPECT_LE(e.peak_voltage, r.run.peak_voltage + 1e-6);
      EXPECT_GE(e.peak_voltage, r.run.peak_voltage - 1e-3);
      std::printf("[measured] K_e %.4g R %.4g rtol %.0e: %d swings (reference %d), t_c %.9f s - reference %.3g s "
                  "(halving %.3g s), capture speed - reference %.3g m/s, peak %.6f V - reference %.3g V, "
                  "%d reversals\n",
                  ke, ratio, tol.rtol, e.swings, r.run.swings, e.capture_time, e.capture_time - r.run.capture_time,
                  r.coarse.capture_time - r.run.capture_time, e.capture_speed - r.run.capture_speed, e.peak_voltage,
                  e.peak_voltage - r.run.peak_voltage, r.run.reversals);
    }
  }
}

// A voltage-pulse kick (5 V for 0.1 s from rest, then the law): the capture time counts from
// the start of the pulse, as the reference (which starts from rest with the pulse) shows.
TEST(SwingUpCapture, PulseKickMatchesTheReference) {
  SwingUpProblem p = Problem(0.0447, 1.3);
  p.kick.voltage = 5.0;
  p.kick.duration = 0.1;
  const ReferencePair r = ReferenceFor(p);
  ExpectFaithful(r);
  ASSERT_TRUE(r.run.captured) << "the chosen pulse design no longer captures; closest " << r.run.min_miss;
  // The peak is the pulse's: the law's own peak stays well below 5 V.
  ASSERT_LT(r.run.peak_law_voltage, 4.9);
  for (const ReferenceTolerance& tol : {kDefaultRtol, kTightRtol}) {
    SCOPED_TRACE("rtol " + std::to_string(tol.rtol));
    p.rtol = tol.rtol;
    const SwingUpEvaluation e = design::EvaluateSwingUp(p);
    ASSERT_TRUE(e.ok) << e.message;
    ASSERT_EQ(e.captured, r.run.captured);
    EXPECT_NEAR(e.capture_time, r.run.capture_time, tol.time);
    EXPECT_EQ(e.side, r.run.side);
    EXPECT_EQ(e.swings, r.run.swings);
    EXPECT_GE(e.peak_voltage, 5.0);  // the pulse itself counts
    // Both are the pulse's 5 V exactly (the law's peak is below it, asserted above).
    EXPECT_NEAR(e.peak_voltage, r.run.peak_voltage, 1e-12);
    std::printf("[measured] pulse kick, rtol %.0e: t_c %.9f s - reference %.3g s (halving %.3g s), %d swings "
                "(reference %d), peak %.12f V (reference %.12f V, the law's own %.6f V), %d reversals\n",
                tol.rtol, e.capture_time, e.capture_time - r.run.capture_time,
                r.coarse.capture_time - r.run.capture_time,
                e.swings, r.run.swings, e.peak_voltage, r.run.peak_voltage, r.run.peak_law_voltage, r.run.reversals);
  }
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
// offset and velocity against the RK4 reference, and the forward sensitivities, d velocity and
// the acceleration against the reference differences. Tolerance 1e-5 relative: 3x the
// reference's own uncertainty (the sensitivities measured ~1e-7 to 1e-6 here).
TEST(SwingUpCaptureConstraint, DerivativesMatchCentralDifferences) {
  for (const FdPoint& pt : FdPoints()) {
    SCOPED_TRACE(Describe(pt));
    const SwingUpProblem p = Problem(pt.ke, pt.ratio);
    design::CaptureConstraint c;
    ASSERT_TRUE(design::EvaluateCaptureConstraint(p, pt.ke, pt.ratio, pt.t_c, pt.side, c));
    // The offset and velocity against the RK4 reference at t_c (its error, from step halving,
    // ~1e-13): at the default rtol 1e-9 to 2e-7 (m, m/s), the constraint run's own integration
    // error (measured up to 6.7e-8); at rtol 1e-12 to 1e-9 (measured up to 1.5e-10).
    double halving = 0.0;
    const ReferenceRun r = ReferenceTo(p, pt.t_c, &halving);
    EXPECT_LT(halving, 1e-11);
    const Vector2 bar(pt.side >= 0 ? p.spacing : -p.spacing, 0.0);
    const Vector2 offset = brachio::model::GripperPosition(p.plant, r.final_state.head<2>()) - bar;
    const Vector2 velocity = brachio::model::GripperVelocity(p.plant, r.final_state);
    EXPECT_LT((c.offset - offset).norm(), 2e-7);
    EXPECT_LT((c.velocity - velocity).norm(), 2e-7);
    SwingUpProblem tight = p;
    tight.rtol = 1e-12;
    design::CaptureConstraint ct;
    ASSERT_TRUE(design::EvaluateCaptureConstraint(tight, pt.ke, pt.ratio, pt.t_c, pt.side, ct));
    EXPECT_LT((ct.offset - offset).norm(), 1e-9);
    EXPECT_LT((ct.velocity - velocity).norm(), 1e-9);
    std::printf("[measured] constraint at (%.4g, %.4g, %.3g) vs RK4 reference: rtol 1e-9 offset %.2e m "
                "velocity %.2e m/s, rtol 1e-12 offset %.2e m velocity %.2e m/s (reference halving %.2e)\n",
                pt.ke, pt.ratio, pt.t_c, (c.offset - offset).norm(), (c.velocity - velocity).norm(),
                (ct.offset - offset).norm(), (ct.velocity - velocity).norm(), halving);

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
// against the same reference differences. (The sensitivity right-hand side is a centred
// difference whose step is sqrt(rtol) relative, clamped to [1e-8, 1e-3]: a tighter tolerance
// means a smaller step and more round-off in it; see the report.) Central differences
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

// The root cause of the failure above, measured directly: the integrators perturb the parameter
// by about sqrt(rtol)·|p| to form the sensitivity right-hand side
// (sim::SimulationOptions::sensitivity_parameters). A voltage source that records the K_e it
// reads shows the perturbations actually used. At least half of them should be within a factor 100 of sqrt(rtol)·K_e.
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
// failure rather than a wrong derivative. The stick is shown by the RK4 reference, which stops
// at the first velocity zero where static friction can hold the joint.
TEST(SwingUpCaptureConstraint, StuckJointIsReportedNotDifferentiated) {
  const SwingUpProblem p = Problem(0.5, 1.2);
  ReferenceSettings s;
  s.t_final = 4.3;
  s.stop_at_joint_limit = false;
  const ReferenceRun r = Reference(p, s);
  EXPECT_FALSE(r.ambiguous);
  ASSERT_GE(r.stick_time, 0.0) << "the chosen point no longer sticks; pick another";
  EXPECT_LT(r.stick_time, 4.3);
  std::printf("[measured] (0.5, 1.2): the reference finds a joint that can stick at %.6f s\n", r.stick_time);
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
// gripper on the bar to 1e-6 m, and the RK4 reference to the exact capture time with the
// refined gains (no bars, so it runs through) must put the gripper there too.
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

  // The RK4 reference with the refined gains to exact_capture_time (no bars, so it runs through)
  // puts the gripper on the bar too: 1e-6 m as for the reported error (the reference's own
  // error, from step halving, is ~1e-13 m).
  SwingUpProblem p = base;
  p.ke = d.ke;
  p.energy_ratio = d.energy_ratio;
  double halving = 0.0;
  const ReferenceRun r = ReferenceTo(p, d.exact_capture_time, &halving);
  EXPECT_LT(halving, 1e-11);
  const Vector2 bar(d.evaluation.side * p.spacing, 0.0);
  const double miss = BarDistance(p.plant, r.final_state, bar);
  EXPECT_LE(miss, 1e-6);
  // The rollout with the refined gains enters the tolerance circle before the exact capture,
  // by at most the time to cross it at the capture speed (with a factor 2 for deceleration).
  EXPECT_LT(d.evaluation.capture_time, d.exact_capture_time);
  EXPECT_LT(d.exact_capture_time - d.evaluation.capture_time, 2.0 * p.tolerance / d.evaluation.capture_speed);
  // And the reference rollout with bars agrees with the returned evaluation (kDefaultRtol: the
  // evaluation ran at the default rtol 1e-9).
  const ReferencePair rb = ReferenceFor(p);
  ExpectFaithful(rb);
  ASSERT_TRUE(rb.run.captured);
  EXPECT_EQ(rb.run.side, d.evaluation.side);
  EXPECT_NEAR(rb.run.capture_time, d.evaluation.capture_time, kDefaultRtol.time);
  std::printf("[measured] margin search: K_e %.6g R %.6g margin %.3g, exact t_c %.6f s, reported error %.3e m, "
              "reference |gripper - bar| %.3e m, capture %.9f s - reference %.3g s, %d rollouts, %.2f s\n",
              d.ke, d.energy_ratio, d.margin, d.exact_capture_time, d.exact_capture_error, miss,
              d.evaluation.capture_time, d.evaluation.capture_time - rb.run.capture_time, d.rollouts,
              d.report.solve_seconds);
}

// The time objective: the result must be capture-consistent (checked by the RK4 reference
// against the model limits) and at least as fast as the best capture-consistent design of a
// 12 x 9 grid over the same box, to 0.02 s (the grid is coarse; DIRECT-L sees 400 points and
// the screen 440 more).
TEST(SwingUpSearch, TimeSearchIsCaptureConsistentAndBeatsAGrid) {
  const SwingUpProblem base = Problem(0.47, 1.1);
  design::SwingUpSearchOptions so;
  so.objective = design::SwingUpObjective::kTime;
  const design::SwingUpDesign d = design::SearchSwingUp(base, so);
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  ASSERT_TRUE(d.evaluation.capture_consistent);

  // The RK4 reference of the design: the same capture (kDefaultRtol: the evaluation ran at
  // rtol 1e-9), within the model's limits on its 50 µs grid.
  SwingUpProblem p = base;
  p.ke = d.ke;
  p.energy_ratio = d.energy_ratio;
  const ReferencePair r = ReferenceFor(p);
  ExpectFaithful(r);
  ASSERT_TRUE(r.run.captured);
  EXPECT_EQ(r.run.side, d.evaluation.side);
  EXPECT_NEAR(r.run.capture_time, d.evaluation.capture_time, kDefaultRtol.time);
  EXPECT_LE(r.run.peak_voltage, p.limits.voltage);
  EXPECT_LE(r.run.peak_elbow_speed, p.limits.elbow_speed);
  std::printf("[measured] time search design vs reference: capture %.9f s - reference %.3g s, peak %.6f V (limit %g), "
              "peak elbow speed %.6f rad/s (limit %.6f)\n",
              d.evaluation.capture_time, d.evaluation.capture_time - r.run.capture_time, r.run.peak_voltage,
              p.limits.voltage, r.run.peak_elbow_speed, p.limits.elbow_speed);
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

// With the design problems' default margin 0.9 the time search's feasible set keeps the peaks
// within 0.9 of the limits. Measured: Ipopt's exact capture rides the elbow-speed constraint
// (active, g ~1e-8, multiplier 0.44, peak 11.307 of 11.310 rad/s allowed) while the voltage's is
// inactive (2.9 V of 9 V). The returned design's rollout keeps both peaks within margin · limit
// exactly (it is the capture-consistent check), the RK4 reference to 1e-5 relative (its 50 µs
// grid and rtol differ), and EvaluateRolloutPeaks at the refined (K_e, R, t_c) gives the
// constraint value Ipopt ended on to 1e-9.
TEST(SwingUpSearch, TimeSearchKeepsItsPeaksWithinTheLimitMargin) {
  SwingUpProblem base = Problem(0.47, 1.1);
  base.limit_margin = 0.9;
  const double v_allowed = 0.9 * base.limits.voltage, w_allowed = 0.9 * base.limits.elbow_speed;
  const design::SwingUpDesign d = design::SearchSwingUp(base, design::SwingUpSearchOptions{});
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  ASSERT_TRUE(d.evaluation.capture_consistent);
  EXPECT_LE(d.evaluation.peak_voltage, v_allowed);
  EXPECT_LE(d.evaluation.peak_elbow_speed, w_allowed);
  SwingUpProblem p = base;
  p.ke = d.ke;
  p.energy_ratio = d.energy_ratio;
  const ReferencePair r = ReferenceFor(p);
  ASSERT_TRUE(r.run.captured);
  EXPECT_LE(r.run.peak_voltage, v_allowed * (1.0 + 1e-5));
  EXPECT_LE(r.run.peak_elbow_speed, w_allowed * (1.0 + 1e-5));

  ASSERT_TRUE(d.refined) << d.refinement.message;
  design::RolloutPeaks peaks;
  ASSERT_TRUE(design::EvaluateRolloutPeaks(base, d.ke, d.energy_ratio, d.exact_capture_time, peaks));
  EXPECT_NEAR(peaks.voltage / v_allowed - 1.0, d.voltage_constraint.value, 1e-9);
  EXPECT_NEAR(peaks.elbow_speed / w_allowed - 1.0, d.elbow_speed_constraint.value, 1e-9);
  EXPECT_FALSE(d.voltage_constraint.active);
  EXPECT_LT(d.voltage_constraint.value, -0.5);
  EXPECT_NEAR(d.voltage_constraint.multiplier, 0.0, 1e-6);
  EXPECT_TRUE(d.elbow_speed_constraint.active);
  EXPECT_LE(d.elbow_speed_constraint.value, 1e-7);  // Ipopt's feasibility, relative to margin · limit
  EXPECT_GT(d.elbow_speed_constraint.multiplier, 0.01);
  std::printf("[measured] time search, margin 0.9: K_e %.6g R %.6g capture %.4f s, peaks %.4f V of %.4g allowed, %.5f rad/s "
              "of %.5f allowed (reference %.5f); constraints g_v %.3g (lambda %.3g), g_w %.3g (lambda %.3g)\n",
              d.ke, d.energy_ratio, d.evaluation.capture_time, d.evaluation.peak_voltage, v_allowed,
              d.evaluation.peak_elbow_speed, w_allowed, r.run.peak_elbow_speed, d.voltage_constraint.value,
              d.voltage_constraint.multiplier, d.elbow_speed_constraint.value, d.elbow_speed_constraint.multiplier);
}

// The paper's swing-up problem (problems/paper-swingup-0.6.yaml: a 3 V x 0.1 s kick, the front
// bar, limit margin 0.9). Its capture-consistent designs fill small islands of the box; the
// fastest (3 swings, K_e about 0.11 to 0.17, R 1.11 to 1.26 on a 75 x 41 map) is a few per cent
// of the K_e range wide, and DIRECT-L's 400 evaluations miss it (alone they gave 5 swings,
// 4.234 s; the 75 x 41 map's best cell is 2.389 s). With the screen the search is no slower
// than the best capture-consistent cell of a capture map of the same box on another grid
// (30 x 21, not the screen's 40 x 11), to 0.02 s: Ipopt minimises the exact capture time while
// a cell's capture is the entry into the 2 cm tolerance, up to tolerance / speed (~0.018 s)
// earlier for a design that only grazes it. Measured: 2.383 s after 3 swings against the
// 30 x 21 map's best
// cell, 2.431 s (3 swings); the elbow-speed constraint active.
TEST(SwingUpSearch, TimeSearchIsNoSlowerThanTheBestCellOfACaptureMap) {
  SwingUpProblem base = Problem(0.47, 1.1);
  base.kick.voltage = 3.0;
  base.kick.duration = 0.1;
  base.side = design::CaptureSide::kFront;
  base.limit_margin = 0.9;
  const design::SwingUpSearchOptions so;
  const design::SwingUpDesign d = design::SearchSwingUp(base, so);
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  ASSERT_TRUE(d.evaluation.capture_consistent);
  EXPECT_TRUE(d.screen.converged()) << d.screen.message;
  EXPECT_EQ(d.screen.iterations, design::kScreenKe * design::kScreenRatio);
  EXPECT_EQ(d.starts, 1 + so.screen_starts);
  EXPECT_LE(d.evaluation.peak_voltage, 0.9 * base.limits.voltage);
  EXPECT_LE(d.evaluation.peak_elbow_speed, 0.9 * base.limits.elbow_speed);

  std::vector<double> ke, ratio;
  for (int i = 0; i < 30; ++i) ke.push_back(so.ke_min + (so.ke_max - so.ke_min) * i / 29.0);
  for (int j = 0; j < 21; ++j) ratio.push_back(so.ratio_min + (so.ratio_max - so.ratio_min) * j / 20.0);
  const design::CaptureMap map = design::EvaluateCaptureMap(base, ke, ratio, 2, nullptr);
  const design::SwingUpEvaluation* best = nullptr;
  for (const auto& c : map.cells) {
    if (c.capture_consistent && (!best || c.capture_time < best->capture_time)) best = &c;
  }
  ASSERT_NE(best, nullptr) << "no capture-consistent design on the map";
  EXPECT_LE(d.evaluation.capture_time, best->capture_time + 0.02);
  EXPECT_LE(d.evaluation.swings, best->swings);
  EXPECT_EQ(d.evaluation.side, 1);
  ASSERT_TRUE(d.refined) << d.refinement.message;
  EXPECT_LE(d.exact_capture_error, 1e-6);
  std::printf("[measured] paper swing-up search: K_e %.6g R %.6g capture %.4f s after %d swings (map best %.4f s, %d swings), "
              "from %s; %d rollouts in %.2f s; g_v %.3g, g_w %.3g (active %d)\n",
              d.ke, d.energy_ratio, d.evaluation.capture_time, d.evaluation.swings, best->capture_time, best->swings,
              d.start.c_str(), d.rollouts, d.report.solve_seconds, d.voltage_constraint.value,
              d.elbow_speed_constraint.value, d.elbow_speed_constraint.active ? 1 : 0);
}

// The smooth peak measure against the simulator's own peak (the largest |value| over steps and
// samples at 100 Hz, always at or below the true peak): the refined peak is at least it, and
// above it by less than 1e-4 relative for the elbow speed (measured 5e-5), 2e-3 for the voltage
// (measured 8.8e-4: its peak is sharper); central differences of
// it in K_e with steps 1e-5 and 2e-5 agree to 1 % (a smooth function, no grid jitter).
TEST(SwingUpSearch, RolloutPeaksAreSmoothAndMatchTheSimulator) {
  const SwingUpProblem p = Problem(0.13, 1.28);
  design::RolloutPeaks peaks;
  const double t_c = 3.0;
  ASSERT_TRUE(design::EvaluateRolloutPeaks(p, p.ke, p.energy_ratio, t_c, peaks));
  State x0;
  const auto source = design::SwingUpSource(p, p.ke, p.energy_ratio, x0);
  brachio::sim::SimulationOptions o;
  o.t_final = t_c;
  o.output_rate = 100.0;
  o.integrator.rtol = o.integrator.atol = p.rtol;
  o.stop_at_joint_limit = false;
  const auto run = brachio::sim::Simulate(p.plant, *source, x0, o);
  ASSERT_TRUE(run.ok());
  EXPECT_GE(peaks.elbow_speed, run.peak_elbow_speed * (1.0 - 1e-9));
  EXPECT_LT(peaks.elbow_speed, run.peak_elbow_speed * (1.0 + 1e-4));
  EXPECT_GE(peaks.voltage, run.peak_voltage * (1.0 - 1e-9));
  EXPECT_LT(peaks.voltage, run.peak_voltage * (1.0 + 2e-3));  // measured 8.8e-4: the voltage's peak is sharper
  const auto slope = [&](double h) {
    design::RolloutPeaks a, b;
    EXPECT_TRUE(design::EvaluateRolloutPeaks(p, p.ke + h, p.energy_ratio, t_c, a));
    EXPECT_TRUE(design::EvaluateRolloutPeaks(p, p.ke - h, p.energy_ratio, t_c, b));
    return (a.elbow_speed - b.elbow_speed) / (2.0 * h);
  };
  const double s1 = slope(1e-5), s2 = slope(2e-5);
  EXPECT_NEAR(s1, s2, 0.01 * std::abs(s2) + 1e-6);
  std::printf("[measured] rollout peaks: %.9f rad/s (simulator %.9f), %.6f V (simulator %.6f); d peak / d K_e %.6g (h 1e-5) "
              "%.6g (h 2e-5)\n",
              peaks.elbow_speed, run.peak_elbow_speed, peaks.voltage, run.peak_voltage, s1, s2);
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

// min (x0 − 2)² + (x1 − 2)² s.t. x0 + x1 − c ≤ 0: for c = 2 the constraint binds at (1, 1) with
// multiplier 2 (∇f = −λ∇g: 2·(1 − 2) = −λ); for c = 5 the unconstrained minimum (2, 2) is feasible
// and the multiplier 0.
class HalfPlaneNlp : public design::SmallNlp {
 public:
  explicit HalfPlaneNlp(double c) : c_(c) {}
  int variables() const override { return 2; }
  int constraints() const override { return 1; }
  int inequality_constraints() const override { return 1; }
  bool Evaluate(const double* x, double& f, double* grad, double* g, double* jac) override {
    f = (x[0] - 2.0) * (x[0] - 2.0) + (x[1] - 2.0) * (x[1] - 2.0);
    grad[0] = 2.0 * (x[0] - 2.0);
    grad[1] = 2.0 * (x[1] - 2.0);
    g[0] = x[0] + x[1] - c_;
    jac[0] = jac[1] = 1.0;
    return true;
  }

 private:
  double c_;
};

TEST(SolveWithIpopt, InequalityConstraintActiveAndInactive) {
  for (const double c : {2.0, 5.0}) {
    SCOPED_TRACE(c);
    HalfPlaneNlp nlp(c);
    std::vector<double> x = {0.0, 0.0};
    design::IpoptConstraints final_constraints;
    const design::SolverReport r = design::SolveWithIpopt(nlp, x, {-10, -10}, {10, 10}, design::IpoptOptions{}, &final_constraints);
    ASSERT_TRUE(r.converged()) << r.message;
    ASSERT_EQ(final_constraints.values.size(), 1u);
    ASSERT_EQ(final_constraints.multipliers.size(), 1u);
    const double expected = c == 2.0 ? 1.0 : 2.0;
    EXPECT_NEAR(x[0], expected, 1e-6);
    EXPECT_NEAR(x[1], expected, 1e-6);
    EXPECT_LE(r.residual, 1e-8);  // max(g, 0): measured 9.2e-9 for the active case (Ipopt's interior point)
    if (c == 2.0) {
      EXPECT_GT(final_constraints.values[0], -design::kActiveConstraint);
      EXPECT_NEAR(final_constraints.multipliers[0], 2.0, 1e-5);
    } else {
      EXPECT_NEAR(final_constraints.values[0], -1.0, 1e-6);
      EXPECT_NEAR(final_constraints.multipliers[0], 0.0, 1e-6);
    }
  }
}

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

// The library names the problem's field, never a command-line flag (the CLI maps fields to the
// flags that set them): the source is the swing-up problem, the field the struct's member.
TEST(SwingUpValidate, NamesTheField) {
  auto expect_field = [](SwingUpProblem p, const std::string& field) {
    try {
      design::ValidateSwingUp(p);
      ADD_FAILURE() << "accepted, expected an error naming " << field;
    } catch (const brachio::InputError& e) {
      EXPECT_EQ(e.source(), design::kSwingUpProblemSource);
      EXPECT_EQ(e.field(), field);
    }
  };
  SwingUpProblem p = Problem();
  EXPECT_NO_THROW(design::ValidateSwingUp(p));
  p.spacing = 1.0;  // = l1 + l2: unreachable
  expect_field(p, "spacing");
  p = Problem(0.0);
  expect_field(p, "ke");
  p = Problem(std::numeric_limits<double>::infinity());
  expect_field(p, "ke");
  p = Problem(0.2, 0.0);
  expect_field(p, "energy_ratio");
  p = Problem();
  p.omega = std::nan("");
  expect_field(p, "omega");
  p = Problem();
  p.tolerance = 0.0;
  expect_field(p, "tolerance");
  p = Problem();
  p.horizon = -1.0;
  expect_field(p, "horizon");
  p = Problem();
  p.kick.speed = 0.0;
  expect_field(p, "kick.speed");
  p = Problem();
  p.kick.duration = 0.1;
  p.kick.voltage = 0.0;
  expect_field(p, "kick.voltage");
  EXPECT_THROW(design::ParseCaptureSide("left", "--side"), brachio::InputError);
  EXPECT_THROW(design::ParseSwingUpObjective("foo", "--objective"), brachio::InputError);
  EXPECT_EQ(design::ParseCaptureSide("rear", "--side"), design::CaptureSide::kRear);
  EXPECT_EQ(design::ParseSwingUpObjective("margin", "--objective"), design::SwingUpObjective::kMargin);
}

}  // namespace
