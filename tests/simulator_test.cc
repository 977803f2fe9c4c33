// Tests of the hybrid simulator brachio::sim::Simulate: conservation and balance of energy,
// the closed-loop ladder orbit, agreement with an independent integrator, sampling, events
// (friction, capture, closest approach, joint limit), option validation, and numerical failures
// as a status (Simulate's and the held-voltage plant's).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <random>
#include <sstream>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_models.h"
#include "brachio/common/error.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/friction.h"
#include "brachio/sim/held_voltage_plant.h"
#include "brachio/sim/report.h"
#include "brachio/sim/simulator.h"

namespace {

using brachio::testing::Load;
using brachio::testing::Presets;

using brachio::control::LawVoltage;
using brachio::control::TargetDynamics;
using brachio::control::TargetDynamicsLaw;
using brachio::model::Parameters;
using brachio::model::State;
using brachio::model::Vector2;
using brachio::sim::EventKind;
using brachio::sim::SimulationOptions;
using brachio::sim::SimulationResult;
using brachio::sim::SimulationStatus;
using brachio::sim::Simulate;

State MakeState(double th1, double th2, double w1, double w2) {
  State x;
  x << th1, th2, w1, w2;
  return x;
}

SimulationOptions TightOptions(double t_final, double tol) {
  SimulationOptions o;
  o.t_final = t_final;
  o.integrator.rtol = tol;
  o.integrator.atol = tol;
  return o;
}

long CountEvents(const SimulationResult& r, EventKind kind) {
  return std::count_if(r.events.begin(), r.events.end(),
                       [kind](const brachio::sim::Event& e) { return e.kind == kind; });
}

double Distance(const Parameters& p, const State& x, const Vector2& bar) {
  return (brachio::model::GripperPosition(p, x.head<2>()) - bar).norm();
}


// Static-friction check at a sample where a joint is exactly at rest (stuck): the reaction that
// holds it, from eq. (7) with q̈_j = 0, must lie in the friction cone |F_j| ≤ c_j. Written from
// the equation of motion with the library's verified M and h (dynamics_test), not from
// sim::ConstrainedDynamics. Returns the largest |F_j| / c_j over the stuck joints (0 if none).
double StuckReactionRatio(const Parameters& p, const State& x, double v) {
  const bool stuck0 = x[2] == 0.0, stuck1 = x[3] == 0.0;
  if (!stuck0 && !stuck1) return 0.0;
  const brachio::model::Matrix2 m = brachio::model::MassMatrix(p, x[1]);
  const Vector2 h = brachio::model::NonCoulombForce(p, x, v);
  const double c[2] = {p.c1, p.c2};
  Vector2 f = h;  // both stuck: q̈ = 0, F = h
  if (stuck0 != stuck1) {
    const int j = stuck0 ? 0 : 1, i = 1 - j;
    const double s = x[2 + i] > 0.0 ? 1.0 : -1.0;
    const double qdd_i = (h[i] - c[i] * s) / m(i, i);  // row i with q̈_j = 0
    f[j] = h[j] - m(j, i) * qdd_i;                    // row j gives the reaction
  }
  double ratio = 0.0;
  if (stuck0) ratio = std::max(ratio, std::abs(f[0]) / c[0]);
  if (stuck1) ratio = std::max(ratio, std::abs(f[1]) / c[1]);
  return ratio;
}

// ---------------------------------------------------------------------------------------------

TEST(Simulate, LosslessPointMassConservesEnergyOverTenSeconds) {
  const Parameters p = Load("point-mass");
  const brachio::control::ZeroVoltage zero;
  const State x0 = MakeState(0.5, -0.3, 0.0, 0.0);
  // rtol = atol = 1e-12: the local errors of Adams at these tolerances accumulate over ~10⁴
  // steps to well below 1e-8 of the energy; at the default 1e-9 they would not.
  SimulationOptions o = TightOptions(10.0, 1e-12);
  o.output_rate = 200.0;
  const SimulationResult r = Simulate(p, zero, x0, o);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  EXPECT_EQ(r.t_end, 10.0);
  const double e0 = brachio::model::MechanicalEnergy(p, x0);
  // Relative to the swing's energy above the hanging rest pose (3.0 J here), which is stricter
  // than relative to |E| (26 J).
  const double e_rest = brachio::model::MechanicalEnergy(p, State::Zero());
  const double scale = e0 - e_rest;
  ASSERT_GT(scale, 1.0);
  double worst = 0.0, max_rate = 0.0;
  for (const brachio::sim::Sample& s : r.trajectory) {
    worst = std::max(worst, std::abs(brachio::model::MechanicalEnergy(p, s.x) - e0));
    max_rate = std::max(max_rate, s.x.tail<2>().cwiseAbs().maxCoeff());
  }
  RecordProperty("energy_drift_relative", std::to_string(worst / scale));
  std::printf("[ measured ] point-mass energy drift over 10 s: %.3e relative (%.3e J)\n",
              worst / scale, worst);
  EXPECT_LE(worst, 1e-8 * scale);  // the acceptance criterion: 1e-8 relative
  EXPECT_GT(max_rate, 1.0);        // non-trivial motion
  // Lossless and unforced: both energy accounts stay exactly zero.
  EXPECT_EQ(r.actuator_work, 0.0);
  EXPECT_EQ(r.friction_loss, 0.0);
  EXPECT_EQ(CountEvents(r, EventKind::kStick) + CountEvents(r, EventKind::kSlip), 0);
}

// E(t_end) − E(0) = actuator work − friction loss, with every friction mechanism active.
void ExpectEnergyBalance(const Parameters& p, const brachio::control::VoltageSource& source,
                         const State& x0, double t_final, const char* what) {
  SCOPED_TRACE(what);
  // 1e-11: the work and loss accounts are integrated with the state at the same tolerance.
  SimulationOptions o = TightOptions(t_final, 1e-11);
  o.output_rate = 100.0;
  const SimulationResult r = Simulate(p, source, x0, o);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  const double de = brachio::model::MechanicalEnergy(p, r.final_state) -
                    brachio::model::MechanicalEnergy(p, x0);
  const double balance = r.actuator_work - r.friction_loss;
  const double scale = std::abs(de) + std::abs(r.actuator_work) + r.friction_loss;
  std::printf("[ measured ] %s: dE = %.9f J, work = %.9f J, loss = %.9f J, mismatch %.3e J, %zu events\n",
              what, de, r.actuator_work, r.friction_loss, de - balance, r.events.size());
  // Tolerance 1e-9 of the energies exchanged: integration error at rtol 1e-11 (measured ~1e-11
  // relative), plus the velocity of a joint that sticks being set to exactly zero at each event
  // (of order atol).
  EXPECT_NEAR(de, balance, 1e-9 * scale);
  EXPECT_GE(r.friction_loss, 0.0);
  EXPECT_GT(r.friction_loss, 0.0);  // table1 has viscous friction on both joints
  EXPECT_NE(r.actuator_work, 0.0);
}

TEST(Simulate, Table1EnergyBalanceUnderSineVoltage) {
  const Parameters p = Load("table1");
  const brachio::control::SineVoltage sine(3.0, 1.0);
  ExpectEnergyBalance(p, sine, MakeState(0.3, 0.0, 0.0, 0.0), 4.0, "table1 sine 3 V 1 Hz");
}

TEST(Simulate, Table1EnergyBalanceUnderLadderLaw) {
  const Parameters p = Load("table1");
  const double omega = 3.36;
  const LawVoltage law(TargetDynamicsLaw(p, TargetDynamics::Ladder(omega)));
  ExpectEnergyBalance(p, law, brachio::model::LadderStartState(p, 0.6), M_PI / omega,
                      "table1 ladder law");
}

TEST(Simulate, PassiveTable1SwingDecaysWithStickAndSlipEvents) {
  const Parameters p = Load("table1");
  const brachio::control::ZeroVoltage zero;
  const State x0 = MakeState(0.8, 0.4, 0.0, 0.0);
  SimulationOptions o = TightOptions(10.0, 1e-10);
  o.output_rate = 100.0;
  const SimulationResult r = Simulate(p, zero, x0, o);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  const long sticks = CountEvents(r, EventKind::kStick);
  const long slips = CountEvents(r, EventKind::kSlip);
  std::printf("[ measured ] passive table1 10 s: %ld stick, %ld slip events, loss %.6f J\n", sticks,
              slips, r.friction_loss);
  // The elbow's Coulomb friction (0.45 N·m) holds it for most of the swing: it must stick.
  EXPECT_GT(sticks, 0);
  EXPECT_GT(slips, 0);
  // A stuck joint's recorded velocity is exactly zero.
  for (const brachio::sim::Event& e : r.events) {
    if (e.kind == EventKind::kStick) {
      EXPECT_EQ(e.state[2 + e.index], 0.0);
    }
  }
  // Wherever a joint is held (velocity exactly zero) the reaction is inside the friction cone;
  // 1e-6 relative slack for the cone's edge. The start is skipped: there both joints are at rest
  // but about to slip (gravity), so zero velocity does not mean held.
  long stuck_samples = 0;
  for (const brachio::sim::Sample& s : r.trajectory) {
    if (s.t == 0.0) continue;
    if (s.x[2] == 0.0 || s.x[3] == 0.0) ++stuck_samples;
    ASSERT_LE(StuckReactionRatio(p, s.x, s.voltage), 1.0 + 1e-6) << "t = " << s.t;
  }
  EXPECT_GT(stuck_samples, 10);
  // Passive: energy never increases (tolerance 1e-8 J for integration error at rtol 1e-10),
  // and what was lost is the friction loss.
  const double e0 = brachio::model::MechanicalEnergy(p, x0);
  double previous = e0;
  for (const brachio::sim::Sample& s : r.trajectory) {
    const double e = brachio::model::MechanicalEnergy(p, s.x);
    ASSERT_LE(e, previous + 1e-8) << "t = " << s.t;
    previous = std::min(previous, e);
  }
  EXPECT_GE(r.friction_loss, 0.0);
  const double e_end = brachio::model::MechanicalEnergy(p, r.final_state);
  EXPECT_NEAR(e0 - e_end, r.friction_loss, 1e-7 * r.friction_loss);  // as in the balance tests
  EXPECT_EQ(r.actuator_work, 0.0);
  // The swing decays: the energy above the rest pose has dropped by more than a tenth.
  const double e_rest = brachio::model::MechanicalEnergy(p, State::Zero());
  EXPECT_LT(e_end - e_rest, 0.9 * (e0 - e_rest));
}

TEST(Simulate, LadderLawTracksHarmonicOutputOverOneSwingForEveryPreset) {
  const double omega = 3.36;
  for (const std::string& name : Presets()) {
    SCOPED_TRACE(name);
    const Parameters p = Load(name);
    const LawVoltage law(TargetDynamicsLaw(p, TargetDynamics::Ladder(omega)));
    const State x0 = brachio::model::LadderStartState(p, 0.6);
    // rtol = atol = 1e-12 so that the integration error is far below the 1e-8 rad criterion.
    SimulationOptions o = TightOptions(M_PI / omega, 1e-12);
    o.output_rate = 1000.0;
    o.stop_at_capture = false;  // no bars anyway: integrate the whole swing
    const SimulationResult r = Simulate(p, law, x0, o);
    ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
    ASSERT_GT(r.trajectory.size(), 900u);
    double worst = 0.0, worst_t = 0.0;
    for (const brachio::sim::Sample& s : r.trajectory) {
      const double theta = brachio::model::PolarAngle(s.x);
      const double expected = -0.5 * M_PI * std::cos(omega * s.t);
      if (std::abs(theta - expected) > worst) {
        worst = std::abs(theta - expected);
        worst_t = s.t;
      }
    }
    std::printf("[ measured ] ladder law %s: max |theta - (-(pi/2) cos wt)| = %.3e rad at t = %.4f s"
                " (%zu events, %ld inconsistent modes)\n",
                name.c_str(), worst, worst_t, r.events.size(), r.stats.inconsistent_modes);
    // The acceptance criterion: θ(t) = −(π/2) cos ωt to 1e-8 rad at every sample.
    EXPECT_LE(worst, 1e-8) << "worst at t = " << worst_t;
    // The output reaches the bar ahead, θ = +π/2, at t = π/ω.
    EXPECT_NEAR(brachio::model::PolarAngle(r.final_state), 0.5 * M_PI, 1e-8);
  }
}

// Classical fixed-step RK4 on (θ1, θ2, θ̇1, θ̇2), written here independently of the library's
// integrators.
std::vector<State> Rk4(const Parameters& p, const State& x0, double h, long steps_per_sample,
                       long samples) {
  auto f = [&](const State& x) {
    State d;
    d.head<2>() = x.tail<2>();
    d.tail<2>() = brachio::model::ForwardDynamics(p, x, 0.0, Vector2::Zero());
    return d;
  };
  std::vector<State> out;
  out.reserve(static_cast<std::size_t>(samples + 1));
  State x = x0;
  out.push_back(x);
  for (long k = 0; k < samples; ++k) {
    for (long i = 0; i < steps_per_sample; ++i) {
      const State k1 = f(x);
      const State k2 = f(x + 0.5 * h * k1);
      const State k3 = f(x + 0.5 * h * k2);
      const State k4 = f(x + h * k3);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    out.push_back(x);
  }
  return out;
}

TEST(Simulate, AgreesWithIndependentRk4OnPassiveSwingWithoutCoulombFriction) {
  // Coulomb friction is switched off: fixed-step RK4 cannot locate the stick/slip events, so the
  // comparison would measure event handling, not integration. Viscous friction stays.
  Parameters p = Load("table1");
  p.c1 = 0.0;
  p.c2 = 0.0;
  const brachio::control::ZeroVoltage zero;
  const State x0 = MakeState(0.9, -0.6, 0.5, 2.0);
  const double t_final = 2.0, rate = 100.0;
  SimulationOptions o = TightOptions(t_final, 1e-12);  // integrator error ≪ 1e-7 rad
  o.output_rate = rate;
  const SimulationResult r = Simulate(p, zero, x0, o);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  ASSERT_TRUE(r.events.empty());  // no friction modes without Coulomb friction
  const long samples = static_cast<long>(t_final * rate);
  ASSERT_EQ(r.trajectory.size(), static_cast<std::size_t>(samples + 1));

  // RK4 with h = 1e-4 s, and h/2 as a Richardson check that the reference has converged.
  const std::vector<State> fine = Rk4(p, x0, 1e-4, 100, samples);
  const std::vector<State> finer = Rk4(p, x0, 5e-5, 200, samples);
  double rk4_self = 0.0, worst = 0.0;
  for (long k = 0; k <= samples; ++k) {
    const auto i = static_cast<std::size_t>(k);
    rk4_self = std::max(rk4_self, (fine[i].head<2>() - finer[i].head<2>()).cwiseAbs().maxCoeff());
    ASSERT_NEAR(r.trajectory[i].t, static_cast<double>(k) / rate, 1e-12);
    worst = std::max(worst, (r.trajectory[i].x.head<2>() - finer[i].head<2>()).cwiseAbs().maxCoeff());
  }
  std::printf("[ measured ] RK4 h vs h/2: %.3e rad; simulator vs RK4(h/2): %.3e rad\n", rk4_self, worst);
  // RK4's error at h/2 is about (h vs h/2 difference)/15: the reference is good to far below 1e-7.
  EXPECT_LE(rk4_self, 1e-8);
  EXPECT_LE(worst, 1e-7);  // the acceptance criterion, rad
}

TEST(Simulate, TrajectoryStartsAtZeroEndsAtEndTimeAndSamplesAtOutputRate) {
  const Parameters p = Load("table1");
  const brachio::control::SineVoltage sine(2.0, 0.7);
  const State x0 = MakeState(0.2, 0.1, 0.0, 0.0);
  for (double t_final : {1.0, 1.2345}) {
    SCOPED_TRACE(t_final);
    SimulationOptions o;
    o.t_final = t_final;
    o.output_rate = 50.0;
    const SimulationResult r = Simulate(p, sine, x0, o);
    ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
    ASSERT_GE(r.trajectory.size(), 2u);
    EXPECT_EQ(r.trajectory.front().t, 0.0);
    EXPECT_EQ(r.trajectory.front().x, x0);
    EXPECT_EQ(r.trajectory.back().t, t_final);
    EXPECT_EQ(r.t_end, t_final);
    EXPECT_EQ(r.trajectory.back().x, r.final_state);
    // Interior rows are the sample times k/rate strictly before t_final; t_final itself is the last.
    const std::size_t interior = static_cast<std::size_t>(std::ceil(t_final * o.output_rate - 1e-9));
    ASSERT_EQ(r.trajectory.size(), interior + 1);
    for (std::size_t k = 0; k + 1 < r.trajectory.size(); ++k) {
      // Sample times are k·(1/rate): exact up to the rounding of the product, 1e-12 s.
      EXPECT_NEAR(r.trajectory[k].t, static_cast<double>(k) / o.output_rate, 1e-12);
      EXPECT_LT(r.trajectory[k].t, r.trajectory[k + 1].t);
    }
    // The recorded voltage is the source's voltage at the sample (same formula, rounding), and
    // the reported peaks bound every sample.
    for (const brachio::sim::Sample& s : r.trajectory) {
      EXPECT_NEAR(s.voltage, 2.0 * std::sin(2.0 * M_PI * 0.7 * s.t), 1e-12);
      EXPECT_LE(std::abs(s.voltage), r.peak_voltage);
      EXPECT_LE(std::abs(s.x[3]), r.peak_elbow_speed);
    }
    EXPECT_LE(r.peak_voltage, 2.0);  // never above the sine's amplitude
  }
  // output_rate = 0: start and end only.
  SimulationOptions o;
  o.t_final = 0.5;
  o.output_rate = 0.0;
  const SimulationResult r = Simulate(p, sine, x0, o);
  ASSERT_EQ(r.trajectory.size(), 2u);
  EXPECT_EQ(r.trajectory[0].t, 0.0);
  EXPECT_EQ(r.trajectory[1].t, 0.5);
}

// A sink that keeps what it is given, batch by batch.
class RecordingSink final : public brachio::sim::SampleSink {
 public:
  void Consume(const brachio::sim::Sample* samples, std::size_t count) override {
    batches.push_back(count);
    received.insert(received.end(), samples, samples + count);
  }
  std::vector<std::size_t> batches;
  std::vector<brachio::sim::Sample> received;
};

// A run given a sink produces exactly the samples the in-memory run keeps, in batches of at most
// kSampleBatch, and keeps none itself; everything else about the run is the same.
TEST(Simulate, SinkReceivesTheSamplesTheInMemoryRunKeeps) {
  const Parameters p = Load("table1");
  const LawVoltage law(TargetDynamicsLaw(p, TargetDynamics::Ladder(3.36)));
  const State x0 = brachio::model::LadderStartState(p, 0.6);
  SimulationOptions o;
  o.t_final = 3.0;
  o.output_rate = 1000.0;  // 3001 samples: several batches and a partial last one
  o.stop_at_capture = false;
  o.bars = {{0.6, 0.0}};
  const SimulationResult kept = Simulate(p, law, x0, o);
  RecordingSink sink;
  const SimulationResult streamed = Simulate(p, law, x0, o, sink);
  ASSERT_EQ(kept.status, SimulationStatus::kCompleted) << kept.message;
  ASSERT_EQ(streamed.status, SimulationStatus::kCompleted) << streamed.message;
  EXPECT_TRUE(streamed.trajectory.empty());
  EXPECT_EQ(kept.stats.samples, static_cast<long>(kept.trajectory.size()));
  EXPECT_EQ(streamed.stats.samples, static_cast<long>(sink.received.size()));
  ASSERT_EQ(sink.received.size(), kept.trajectory.size());
  ASSERT_EQ(kept.trajectory.size(), 3001u);
  for (std::size_t k = 0; k < kept.trajectory.size(); ++k) {
    ASSERT_EQ(sink.received[k].t, kept.trajectory[k].t) << k;
    ASSERT_EQ(sink.received[k].x, kept.trajectory[k].x) << k;
    ASSERT_EQ(sink.received[k].voltage, kept.trajectory[k].voltage) << k;
  }
  for (std::size_t b = 0; b < sink.batches.size(); ++b) {
    EXPECT_GE(sink.batches[b], 1u);
    EXPECT_LE(sink.batches[b], brachio::sim::kSampleBatch);
  }
  EXPECT_EQ(sink.batches.size(), (3001 + brachio::sim::kSampleBatch - 1) / brachio::sim::kSampleBatch);
  EXPECT_EQ(streamed.final_state, kept.final_state);
  EXPECT_EQ(streamed.events.size(), kept.events.size());
  EXPECT_EQ(streamed.peak_voltage, kept.peak_voltage);
  EXPECT_EQ(streamed.start_state, x0);
  EXPECT_GE(streamed.stats.output_seconds, 0.0);
  EXPECT_LE(streamed.stats.output_seconds, streamed.stats.wall_seconds);
}

// A run that stops early holds memory for the samples it made, not for its whole duration: a
// 2000 s run at 1 kHz (2e6 samples, 96 MB) that captures its bar within 1.5 s.
TEST(Simulate, RunThatStopsEarlyHoldsNoReservationForItsDuration) {
  const Parameters p = Load("table1");
  const LawVoltage law(TargetDynamicsLaw(p, TargetDynamics::Ladder(3.36)));
  SimulationOptions o;
  o.t_final = 2000.0;
  o.output_rate = 1000.0;
  o.bars = {{0.6, 0.0}};
  const SimulationResult r = Simulate(p, law, brachio::model::LadderStartState(p, 0.6), o);
  ASSERT_EQ(r.status, SimulationStatus::kCaptured) << r.message;
  ASSERT_LT(r.t_end, 1.5);
  EXPECT_EQ(r.trajectory.size(), static_cast<std::size_t>(r.stats.samples));
  // Geometric growth: at most twice what is kept (and the first batch).
  EXPECT_LE(r.trajectory.capacity(), std::max<std::size_t>(2 * r.trajectory.size(), brachio::sim::kSampleBatch));
}

// An exception from the sink (a full disk) ends the run and reaches the caller.
TEST(Simulate, ExceptionFromTheSinkPropagates) {
  struct Failing final : brachio::sim::SampleSink {
    void Consume(const brachio::sim::Sample*, std::size_t) override { throw std::runtime_error("disk full"); }
  } failing;
  const Parameters p = Load("table1");
  const brachio::control::ZeroVoltage zero;
  SimulationOptions o;
  o.t_final = 2.0;
  EXPECT_THROW(Simulate(p, zero, MakeState(0.3, 0.0, 0.0, 0.0), o, failing), std::runtime_error);
}

// The streamed CSV is the text of the whole table written at once, batch after batch.
TEST(TrajectoryCsvWriter, StreamsTheTextOfTheWholeTable) {
  const Parameters p = Load("table1");
  const brachio::control::SineVoltage sine(2.0, 0.7);
  SimulationOptions o;
  o.t_final = 2.0;
  o.output_rate = 600.0;  // 1201 rows, three batches
  const SimulationResult kept = Simulate(p, sine, MakeState(0.2, 0.1, 0.0, 0.0), o);
  std::ostringstream text;
  brachio::sim::TrajectoryCsvWriter writer(p, text, "run.csv");
  const SimulationResult streamed = Simulate(p, sine, MakeState(0.2, 0.1, 0.0, 0.0), o, writer);
  ASSERT_EQ(streamed.stats.samples, 1201);
  EXPECT_EQ(text.str(), brachio::io::ToCsv(brachio::sim::TrajectoryTable(p, kept.trajectory)));
}

// A stream that fails (a full disk) is an error naming the output.
TEST(TrajectoryCsvWriter, FailedStreamNamesTheOutput) {
  const Parameters p = Load("table1");
  std::ostringstream text;
  brachio::sim::TrajectoryCsvWriter writer(p, text, "out/run.csv");
  text.setstate(std::ios::badbit);
  const brachio::sim::Sample sample;
  try {
    writer.Consume(&sample, 1);
    ADD_FAILURE() << "a failed stream went unnoticed";
  } catch (const brachio::InputError& e) {
    EXPECT_EQ(e.source(), "out/run.csv");
  }
}

// Decimation for a figure: every sample below the bound; beyond it evenly spaced samples, fewer
// than the bound, the first and the last always among them.
TEST(DecimatedTrajectory, KeepsEvenlySpacedSamplesUnderItsBoundAndTheLast) {
  using brachio::sim::DecimatedTrajectory;
  for (const std::size_t n : {std::size_t{10}, DecimatedTrajectory::kMaxPlotSamples - 1, std::size_t{20001},
                              std::size_t{123457}, std::size_t{1000000}}) {
    SCOPED_TRACE(n);
    DecimatedTrajectory plot;
    std::vector<brachio::sim::Sample> batch(brachio::sim::kSampleBatch);
    for (std::size_t i = 0; i < n;) {
      std::size_t count = 0;
      for (; count < batch.size() && i < n; ++count, ++i) batch[count].t = static_cast<double>(i);
      plot.Consume(batch.data(), count);
    }
    const std::vector<brachio::sim::Sample> kept = plot.Samples();
    ASSERT_GE(kept.size(), 2u);
    EXPECT_LE(kept.size(), DecimatedTrajectory::kMaxPlotSamples + 1);  // the last one besides
    if (n >= DecimatedTrajectory::kMaxPlotSamples) {
      EXPECT_GE(kept.size(), DecimatedTrajectory::kMaxPlotSamples / 2);
    } else {
      EXPECT_EQ(kept.size(), n);
    }
    EXPECT_EQ(kept.front().t, 0.0);
    EXPECT_EQ(kept.back().t, static_cast<double>(n - 1));
    const double stride = kept[1].t - kept[0].t;
    for (std::size_t k = 1; k + 1 < kept.size(); ++k) ASSERT_EQ(kept[k].t - kept[k - 1].t, stride) << k;
  }
}

TEST(ApplyElbowImpulse, KeepsPoseAndSetsPolarRate) {
  for (const std::string& name : Presets()) {
    SCOPED_TRACE(name);
    const Parameters p = Load(name);
    for (const State& x : {MakeState(0.0, 0.0, 0.0, 0.0), MakeState(0.3, -1.2, 0.5, -2.0),
                           MakeState(-1.0, 2.5, -3.0, 4.0)}) {
      for (double s : {-2.0, 0.0, 1.5}) {
        const State y = brachio::sim::ApplyElbowImpulse(p, x, s);
        EXPECT_EQ(y[0], x[0]);  // the pose is unchanged, bit for bit
        EXPECT_EQ(y[1], x[1]);
        // θ̇ = S: rounding of one 2×2 solve, 1e-12 rad/s.
        EXPECT_NEAR(brachio::model::PolarRate(y), s, 1e-12);
        // An elbow impulse gives joint 1 no generalised impulse: (M Δq̇)_1 = 0 (N·m·s, rounding).
        const Vector2 impulse = brachio::model::MassMatrix(p, x[1]) * (y - x).tail<2>();
        EXPECT_NEAR(impulse[0], 0.0, 1e-12 * (1.0 + std::abs(impulse[1])));
      }
    }
  }
}

TEST(Simulate, CaptureCatchesDipShorterThanOneOutputSample) {
  const Parameters p = Load("point-mass");
  const brachio::control::ZeroVoltage zero;
  const State x0 = MakeState(1.2, 0.3, 0.0, 0.0);
  const double t_star = 0.55;  // inside the sample interval (0.5, 0.6) at 10 Hz
  const double tol = 0.02;

  // Reference run without bars, ending at t*: the gripper's position and velocity there.
  SimulationOptions ref_options = TightOptions(t_star, 1e-12);
  ref_options.output_rate = 10.0;
  const SimulationResult ref = Simulate(p, zero, x0, ref_options);
  ASSERT_EQ(ref.status, SimulationStatus::kCompleted) << ref.message;
  const Vector2 g = brachio::model::GripperPosition(p, ref.final_state.head<2>());
  const Vector2 v = brachio::model::GripperVelocity(p, ref.final_state);
  // The dip into the tolerance lasts about 2·sqrt(tol² − (tol/2)²)/|v|; it must be shorter than
  // the 0.1 s sample period, and lie within (0.5, 0.6): |v| > 1 m/s gives under 35 ms.
  ASSERT_GT(v.norm(), 1.0);
  // The bar sits 0.5·tol from the path at t*, perpendicular to the motion, so t* is the closest
  // approach (distance 0.5·tol).
  const Vector2 normal(-v[1] / v.norm(), v[0] / v.norm());
  const Vector2 bar = g + 0.5 * tol * normal;

  SimulationOptions o = TightOptions(2.0, 1e-12);
  o.output_rate = 10.0;
  o.bars = {bar};
  o.capture_tolerance = tol;
  const SimulationResult r = Simulate(p, zero, x0, o);
  ASSERT_EQ(r.status, SimulationStatus::kCaptured) << r.message;
  const brachio::sim::Event* capture = r.FirstCapture();
  ASSERT_NE(capture, nullptr);
  EXPECT_EQ(capture->index, 0);
  // Root finding to rounding: the event is on the tolerance circle to 1e-9 m.
  EXPECT_NEAR(capture->distance, tol, 1e-9);
  EXPECT_NEAR(Distance(p, capture->state, bar), tol, 1e-9);
  EXPECT_GT(capture->t, 0.5);
  EXPECT_LT(capture->t, t_star);
  EXPECT_EQ(r.t_end, capture->t);
  EXPECT_EQ(r.trajectory.back().t, capture->t);
  // No output sample lies inside the tolerance: only the event found the dip.
  for (std::size_t k = 0; k + 1 < r.trajectory.size(); ++k) {
    EXPECT_GT(Distance(p, r.trajectory[k].x, bar), tol) << "sample at t = " << r.trajectory[k].t;
  }

  // Without stopping, the run records the closest approach 0.5·tol at t* and leaves the circle.
  o.stop_at_capture = false;
  const SimulationResult through = Simulate(p, zero, x0, o);
  ASSERT_EQ(through.status, SimulationStatus::kCompleted) << through.message;
  ASSERT_EQ(through.closest_approach.size(), 1u);
  // The two runs differ only by integration error at 1e-12 tolerances: 1e-8 m and 1e-6 s.
  EXPECT_NEAR(through.closest_approach[0], 0.5 * tol, 1e-8);
  EXPECT_NEAR(through.closest_approach_time[0], t_star, 1e-6);
  EXPECT_GE(CountEvents(through, EventKind::kCapture), 1);
  EXPECT_GE(CountEvents(through, EventKind::kClosestApproach), 1);
}

TEST(Simulate, CaptureCatchesDipShorterThanOneInternalStepAtLooseTolerance) {
  // At rtol = atol = 1e-3 dopri5, the default, takes ~0.1 s steps (15 over the first 1.9 s);
  // a bar 0.9·tol or 0.99·tol from the path
  // gives a dip of 2·sqrt(1 − f²)·tol/|v| ≈ 3–9 ms, inside one step, so both guard values at
  // the step's ends are outside the tolerance. Whenever the run's closest approach is inside
  // the tolerance, a capture must have been reported, on the tolerance circle.
  const Parameters p = Load("point-mass");
  const brachio::control::ZeroVoltage zero;
  const State x0 = MakeState(1.2, 0.3, 0.0, 0.0);
  const double tol = 0.02;
  int inside = 0;
  for (double t_star : {0.31, 0.55}) {
    for (double frac : {0.9, 0.99}) {
      SCOPED_TRACE(testing::Message() << "t* = " << t_star << ", bar at " << frac << " tol");
      SimulationOptions ref_options = TightOptions(t_star, 1e-12);
      const SimulationResult ref = Simulate(p, zero, x0, ref_options);
      const Vector2 g = brachio::model::GripperPosition(p, ref.final_state.head<2>());
      const Vector2 v = brachio::model::GripperVelocity(p, ref.final_state);
      const Vector2 normal(-v[1] / v.norm(), v[0] / v.norm());
      SimulationOptions o = TightOptions(1.0, 1e-3);
      o.output_rate = 10.0;
      o.bars = {g + frac * tol * normal};
      o.capture_tolerance = tol;
      o.stop_at_capture = false;
      const SimulationResult r = Simulate(p, zero, x0, o);
      ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
      const double dip = 2.0 * std::sqrt(1.0 - frac * frac) * tol / v.norm();
      const double mean_step = o.t_final / static_cast<double>(r.stats.steps);
      ASSERT_GT(mean_step, 2.0 * dip);  // the case really is sub-step
      if (r.closest_approach[0] < tol) {
        ++inside;
        const brachio::sim::Event* capture = r.FirstCapture();
        ASSERT_NE(capture, nullptr) << "closest approach " << r.closest_approach[0]
                                    << " m inside the tolerance, but no capture event";
        // Root finding on the dense output: on the tolerance circle to 1e-9 m.
        EXPECT_NEAR(capture->distance, tol, 1e-9);
      }
    }
  }
  // The 0.9·tol cases pass inside the circle despite the coarse integration (2 mm margin
  // against ~0.1 mm integration error at these tolerances).
  EXPECT_GE(inside, 2);
}

TEST(Simulate, ClosestApproachIsTheMinimumOverADenselySampledRun) {
  const Parameters p = Load("table1");
  const brachio::control::SineVoltage sine(4.0, 0.8);
  const State x0 = MakeState(0.6, -0.4, 0.0, 0.0);
  SimulationOptions o = TightOptions(3.0, 1e-11);
  o.output_rate = 10000.0;  // dense samples, 0.1 ms apart
  o.bars = {Vector2(0.6, 0.0), Vector2(-0.6, 0.0), Vector2(0.3, -0.8), Vector2(0.0, -1.0)};
  o.stop_at_capture = false;
  const SimulationResult r = Simulate(p, sine, x0, o);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  ASSERT_EQ(r.closest_approach.size(), o.bars.size());
  double max_speed = 0.0;
  for (const brachio::sim::Sample& s : r.trajectory) {
    max_speed = std::max(max_speed, brachio::model::GripperVelocity(p, s.x).norm());
  }
  for (std::size_t b = 0; b < o.bars.size(); ++b) {
    SCOPED_TRACE(b);
    double sampled = 1e300;
    for (const brachio::sim::Sample& s : r.trajectory) {
      sampled = std::min(sampled, Distance(p, s.x, o.bars[b]));
    }
    std::printf("[ measured ] bar %zu: closest approach %.12f m at %.6f s, dense sample min %.12f m\n",
                b, r.closest_approach[b], r.closest_approach_time[b], sampled);
    // The event-located minimum can never be above a sample (1e-12 m for rounding) ...
    EXPECT_LE(r.closest_approach[b], sampled + 1e-12);
    // ... and a sample 0.05 ms from the true minimum is above it by at most
    // |v|²(Δt/2)²/(2 d_min) (a smooth minimum), plus 1e-9 m of integration error.
    const double dt = 1.0 / o.output_rate;
    const double bound = max_speed * max_speed * 0.25 * dt * dt / (2.0 * r.closest_approach[b]);
    EXPECT_GE(r.closest_approach[b], sampled - bound - 1e-9);
    EXPECT_GE(r.closest_approach_time[b], 0.0);
    EXPECT_LE(r.closest_approach_time[b], r.t_end);
  }
  // Each recorded approach event's distance is the gripper-to-bar distance of its state, and it
  // is a minimum: the gripper moves perpendicular to the bar direction there.
  long approaches = 0;
  for (const brachio::sim::Event& e : r.events) {
    if (e.kind != EventKind::kClosestApproach) continue;
    ++approaches;
    const Vector2 bar = o.bars[static_cast<std::size_t>(e.index)];
    EXPECT_NEAR(e.distance, Distance(p, e.state, bar), 1e-12);
    const Vector2 offset = brachio::model::GripperPosition(p, e.state.head<2>()) - bar;
    // Root of −offset·ṗ located to rounding: 1e-8 m²/s relative to |offset||ṗ|.
    EXPECT_NEAR(offset.dot(e.gripper_velocity), 0.0, 1e-8 * (offset.norm() * e.gripper_velocity.norm() + 1e-3));
  }
  EXPECT_GT(approaches, 0);
}

TEST(Simulate, JointLimitEventStopsTheRun) {
  const Parameters p = Load("table1");
  const brachio::control::StepVoltage step(3.0);  // drives the elbow positive
  SimulationOptions o = TightOptions(2.0, 1e-10);
  o.theta2_limit = 0.2;
  const SimulationResult r = Simulate(p, step, State::Zero(), o);
  ASSERT_EQ(r.status, SimulationStatus::kJointLimit) << r.message;
  ASSERT_FALSE(r.events.empty());
  const brachio::sim::Event& e = r.events.back();
  EXPECT_EQ(e.kind, EventKind::kJointLimit);
  EXPECT_EQ(e.index, 1);
  EXPECT_EQ(e.direction, 1.0);  // the positive side
  // Located by root finding: |θ2| = limit to 1e-9 rad.
  EXPECT_NEAR(r.final_state[1], 0.2, 1e-9);
  EXPECT_NEAR(e.state[1], 0.2, 1e-9);
  EXPECT_LT(r.t_end, o.t_final);
  EXPECT_EQ(r.trajectory.back().t, r.t_end);
  for (const brachio::sim::Sample& s : r.trajectory) EXPECT_LE(std::abs(s.x[1]), 0.2 + 1e-9);

  // The negative side, and not stopping.
  const brachio::control::StepVoltage back(-3.0);
  o.stop_at_joint_limit = false;
  o.t_final = 0.5;
  const SimulationResult through = Simulate(p, back, State::Zero(), o);
  EXPECT_EQ(through.status, SimulationStatus::kCompleted) << through.message;
  ASSERT_GE(CountEvents(through, EventKind::kJointLimit), 1);
  for (const brachio::sim::Event& ev : through.events) {
    if (ev.kind == EventKind::kJointLimit) {
      EXPECT_EQ(ev.direction, -1.0);
      EXPECT_NEAR(ev.state[1], -0.2, 1e-9);
      break;
    }
  }
}

TEST(Simulate, EventCapEndsTheRunWithEventLimitStatus) {
  // The passive table1 swing has dozens of stick/slip events in 10 s; a cap of 5 must stop it.
  const Parameters p = Load("table1");
  const brachio::control::ZeroVoltage zero;
  SimulationOptions o = TightOptions(10.0, 1e-9);
  o.max_events = 5;
  const SimulationResult r = Simulate(p, zero, MakeState(0.8, 0.4, 0.0, 0.0), o);
  EXPECT_EQ(r.status, SimulationStatus::kEventLimit);
  EXPECT_FALSE(r.ok());
  // Stops at the first event instant beyond the cap; one instant adds at most two friction
  // events here (no bars, no limit).
  EXPECT_GT(r.events.size(), 5u);
  EXPECT_LE(r.events.size(), 7u);
  EXPECT_LT(r.t_end, o.t_final);
  EXPECT_EQ(r.trajectory.back().t, r.t_end);
}

TEST(Simulate, BadOptionsThrowInputError) {
  const Parameters p = Load("table1");
  const brachio::control::ZeroVoltage zero;
  const State x0 = MakeState(0.1, 0.0, 0.0, 0.0);
  auto expect_throw = [&](const SimulationOptions& o, const char* what) {
    SCOPED_TRACE(what);
    EXPECT_THROW(Simulate(p, zero, x0, o), brachio::InputError);
  };
  SimulationOptions o;
  o.t_final = 0.0;
  expect_throw(o, "t_final = 0");
  o.t_final = -1.0;
  expect_throw(o, "t_final < 0");
  o.t_final = std::nan("");
  expect_throw(o, "t_final NaN");
  o = SimulationOptions();
  o.capture_tolerance = 0.0;
  expect_throw(o, "capture tolerance 0");
  o.capture_tolerance = -0.01;
  expect_throw(o, "capture tolerance < 0");
  o = SimulationOptions();
  o.integrator.rtol = 0.0;
  expect_throw(o, "rtol 0");
  o = SimulationOptions();
  o.integrator.atol = -1e-9;
  expect_throw(o, "atol < 0");
  o = SimulationOptions();
  o.output_rate = -1.0;
  expect_throw(o, "output rate < 0");
  o = SimulationOptions();
  o.theta2_limit = -0.1;
  expect_throw(o, "theta2 limit < 0");
  // More than kMaxSamples samples: refused with the count and the memory it would take.
  o = SimulationOptions();
  o.t_final = 3600.0;
  o.output_rate = 1e4;
  try {
    Simulate(p, zero, x0, o);
    ADD_FAILURE() << "3.6e7 samples accepted";
  } catch (const brachio::InputError& e) {
    EXPECT_EQ(e.field(), "output_rate");
    EXPECT_NE(std::string(e.what()).find("3.6e+07 samples (2.3 GB in memory)"), std::string::npos) << e.what();
  }
  // A valid run does not throw.
  o = SimulationOptions();
  o.t_final = 0.1;
  EXPECT_NO_THROW(Simulate(p, zero, x0, o));
}

// Numerical trouble is a status, not an exception (Simulate's contract; the design layer runs it
// inside optimiser callbacks and worker threads): CVODES cannot meet tolerances below
// round-off, and its refusal at the first step ends the run as an integrator failure at t = 0.
TEST(Simulate, ToleranceTheIntegratorCannotMeetIsAnIntegratorFailureStatus) {
  const Parameters p = Load("table1");
  const LawVoltage law(TargetDynamicsLaw(p, TargetDynamics::SwingUp(3.36, 0.47, 1.1)));
  for (const bool sensitivities : {false, true}) {
    SCOPED_TRACE(sensitivities ? "with sensitivities" : "without sensitivities");
    SimulationOptions o = TightOptions(1.0, 1e-30);
    o.integrator.method = brachio::sim::OdeMethod::kAdams;
    if (sensitivities) o.sensitivity_parameters = {TargetDynamicsLaw::kKe};
    SimulationResult r;
    EXPECT_NO_THROW(r = Simulate(p, law, MakeState(0.3, 0.1, 0.2, 0.0), o));
    EXPECT_EQ(r.status, SimulationStatus::kIntegratorFailure) << r.message;
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.message.rfind("integrator failed at t = 0 s: ", 0), 0u) << r.message;
    EXPECT_EQ(r.t_end, 0.0);
  }
}

// A start state with a NaN in it: every method ends the run with an integrator failure.
TEST(Simulate, NonFiniteStartStateIsAnIntegratorFailureStatus) {
  const Parameters p = Load("table1");
  const brachio::control::ZeroVoltage zero;
  for (const auto method : {brachio::sim::OdeMethod::kDopri5, brachio::sim::OdeMethod::kAdams,
                            brachio::sim::OdeMethod::kArkodeDopri5}) {
    SCOPED_TRACE(brachio::sim::OdeMethodName(method));
    SimulationOptions o = TightOptions(1.0, 1e-9);
    o.integrator.method = method;
    SimulationResult r;
    EXPECT_NO_THROW(r = Simulate(p, zero, MakeState(0.3, std::nan(""), 0.0, 0.0), o));
    EXPECT_EQ(r.status, SimulationStatus::kIntegratorFailure) << r.message;
  }
}

// The held-voltage plant's Advance is noexcept: an integrator failure there is `false`, with x
// the last state reached, for tolerances CVODES refuses and for a non-finite state.
TEST(HeldVoltagePlant, IntegratorFailureIsFalseNotAnException) {
  const Parameters p = Load("table1");
  brachio::sim::IntegratorOptions too_tight;
  too_tight.method = brachio::sim::OdeMethod::kAdams;
  too_tight.rtol = too_tight.atol = 1e-30;
  brachio::sim::HeldVoltagePlant refusing(p, too_tight);
  State x = MakeState(0.3, 0.1, 0.0, 0.0);
  EXPECT_FALSE(refusing.Advance(x, 1.0, 1e-3));
  EXPECT_EQ(x, MakeState(0.3, 0.1, 0.0, 0.0));  // no step was taken
  EXPECT_FALSE(refusing.Advance(x, 1.0, 1e-3));  // and the next interval restarts and fails alike

  for (const auto method : {brachio::sim::OdeMethod::kDopri5, brachio::sim::OdeMethod::kAdams}) {
    SCOPED_TRACE(brachio::sim::OdeMethodName(method));
    brachio::sim::IntegratorOptions o;
    o.method = method;
    brachio::sim::HeldVoltagePlant plant(p, o);
    State good = MakeState(0.3, 0.1, 0.0, 0.0);
    EXPECT_TRUE(plant.Advance(good, 1.0, 1e-3));
    State bad = MakeState(0.3, std::nan(""), 0.5, 0.0);
    EXPECT_FALSE(plant.Advance(bad, 1.0, 1e-3));
    // The plant goes on from a good state after the failure.
    EXPECT_TRUE(plant.Advance(good, 1.0, 1e-3));
  }
}

// --- Coulomb friction as a hybrid mode -------------------------------------------------------

TEST(ConstrainedDynamics, SatisfiesEquationOfMotionWithStuckJointsHeld) {
  const Parameters p = Load("table1");
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-5.0, 5.0), volts(-8.0, 8.0);
  for (int n = 0; n < 1000; ++n) {
    State x;
    x << angle(rng), angle(rng), rate(rng), rate(rng);
    const double v = volts(rng);
    brachio::sim::FrictionMode mode;
    mode.stuck = {{n % 4 == 1 || n % 4 == 3, n % 4 == 2 || n % 4 == 3}};
    for (int i = 0; i < 2; ++i) {
      if (mode.stuck[i]) {
        x[2 + i] = 0.0;
        mode.sign[i] = 0.0;
      } else {
        mode.sign[i] = x[2 + i] > 0.0 ? 1.0 : -1.0;
      }
    }
    const brachio::sim::ModeDynamics d = brachio::sim::ConstrainedDynamics(p, x, v, mode);
    const Vector2 h = brachio::model::NonCoulombForce(p, x, v);
    const Vector2 residual = brachio::model::MassMatrix(p, x[1]) * d.qddot - (h - d.coulomb);
    // Both rows of M q̈ = h − F hold: rounding relative to the forces (N·m), 1e-12.
    const double scale = 1.0 + h.cwiseAbs().maxCoeff();
    ASSERT_LT(residual.cwiseAbs().maxCoeff(), 1e-12 * scale) << "mode " << n % 4;
    const double c[2] = {p.c1, p.c2};
    for (int i = 0; i < 2; ++i) {
      if (mode.stuck[i]) {
        ASSERT_EQ(d.qddot[i], 0.0);  // a held joint does not accelerate
      } else {
        ASSERT_EQ(d.coulomb[i], c[i] * mode.sign[i]);  // a slipping joint feels c_i s_i
      }
    }
    if (!mode.stuck[0] && !mode.stuck[1]) {
      const Vector2 free = brachio::model::ForwardDynamics(p, x, v, mode.sign);
      ASSERT_NEAR((d.qddot - free).cwiseAbs().maxCoeff(), 0.0, 1e-12 * (1.0 + free.norm()));
    }
  }
}

TEST(ResolveMode, StaticFrictionHoldsTheElbowBelowTheConeAndReleasesItAbove) {
  // Hanging at rest (no gravity torque, no velocity): the elbow torque is K v alone, so the
  // elbow is held exactly when K |v| ≤ c2.
  const Parameters p = Load("table1");
  const State rest = State::Zero();
  const std::array<bool, 2> both{{true, true}};
  const std::array<bool, 2> none{{false, false}};
  const brachio::sim::FrictionMode start;  // all stuck-undecided at rest
  for (double ratio : {0.0, 0.5, 0.99}) {
    SCOPED_TRACE(ratio);
    const brachio::control::StepVoltage step(ratio * p.c2 / p.K);
    const auto relevant = brachio::sim::FrictionRelevantJoints(p, step);
    ASSERT_TRUE(relevant[0] && relevant[1]);
    const brachio::sim::ModeResolution r =
        brachio::sim::ResolveMode(p, step, 0.0, rest, relevant, start, both, none);
    EXPECT_TRUE(r.consistent);
    EXPECT_TRUE(r.mode.stuck[0]);
    EXPECT_TRUE(r.mode.stuck[1]);
    EXPECT_EQ(r.mode.sign, Vector2::Zero());
  }
  for (double ratio : {1.01, 1.5, 3.0, -1.01, -1.5, -3.0}) {
    SCOPED_TRACE(ratio);
    const brachio::control::StepVoltage step(ratio * p.c2 / p.K);
    const auto relevant = brachio::sim::FrictionRelevantJoints(p, step);
    const brachio::sim::ModeResolution r =
        brachio::sim::ResolveMode(p, step, 0.0, rest, relevant, start, both, none);
    EXPECT_TRUE(r.consistent);
    EXPECT_FALSE(r.mode.stuck[1]);
    EXPECT_EQ(r.mode.sign[1], ratio > 0 ? 1.0 : -1.0);  // the elbow slips the way it is pushed
    // Whatever joint 1 does, the chosen mode is consistent by the definition: a held joint's
    // reaction inside its cone, a slipping joint accelerating in its slip direction.
    const brachio::sim::ModeDynamics d =
        brachio::sim::ConstrainedDynamics(p, rest, step.Voltage(0.0, rest, r.mode.sign), r.mode);
    const double c[2] = {p.c1, p.c2};
    for (int i = 0; i < 2; ++i) {
      if (r.mode.stuck[i]) {
        EXPECT_LE(std::abs(d.coulomb[i]), c[i]);
      } else {
        EXPECT_GT(d.qddot[i] * r.mode.sign[i], 0.0);
      }
    }
  }
}

TEST(ResolveMode, GravityMakesThePivotSlipDownhill) {
  // At rest with link 1 raised to θ1 = 0.5 the gravity torque (≈ 12 N·m) far exceeds c1 = 0.02.
  const Parameters p = Load("table1");
  const brachio::control::ZeroVoltage zero;
  const State x = MakeState(0.5, 0.0, 0.0, 0.0);
  const auto relevant = brachio::sim::FrictionRelevantJoints(p, zero);
  const brachio::sim::ModeResolution r = brachio::sim::ResolveMode(
      p, zero, 0.0, x, relevant, brachio::sim::FrictionMode(), {{true, true}}, {{false, false}});
  EXPECT_TRUE(r.consistent);
  EXPECT_FALSE(r.mode.stuck[0]);
  EXPECT_EQ(r.mode.sign[0], -1.0);
}

TEST(ResolveMode, NoStickForbidsHoldingAJointThatJustBrokeAway) {
  // With K v = 0.5 c2 the elbow could be held, but no_stick forbids it; neither slip direction
  // is consistent (the drive is too weak to overcome kinetic friction), so the documented
  // fallback applies: inconsistent, and the undecided joints stuck.
  const Parameters p = Load("table1");
  const brachio::control::StepVoltage step(0.5 * p.c2 / p.K);
  const auto relevant = brachio::sim::FrictionRelevantJoints(p, step);
  brachio::sim::FrictionMode current;
  current.stuck = {{true, true}};
  const brachio::sim::ModeResolution r = brachio::sim::ResolveMode(
      p, step, 0.0, State::Zero(), relevant, current, {{false, true}}, {{false, true}});
  EXPECT_FALSE(r.consistent);
  EXPECT_TRUE(r.mode.stuck[1]);
  EXPECT_TRUE(r.mode.stuck[0]);  // not undecided: kept from `current`
}

// The first event at which the elbow (joint 1) starts slipping, or nullptr.
const brachio::sim::Event* FirstElbowSlip(const SimulationResult& r) {
  for (const brachio::sim::Event& e : r.events) {
    if (e.kind == EventKind::kSlip && e.index == 1) return &e;
  }
  return nullptr;
}

TEST(Simulate, ElbowStaysHeldBelowBreakawayVoltage) {
  const Parameters p = Load("table1");
  const brachio::control::StepVoltage weak(0.9 * p.c2 / p.K);
  SimulationOptions o = TightOptions(1.0, 1e-10);
  o.output_rate = 100.0;
  const SimulationResult r = Simulate(p, weak, State::Zero(), o);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  // Held by static friction: nothing moves at all, exactly.
  EXPECT_EQ(r.final_state, State::Zero());
  EXPECT_EQ(CountEvents(r, EventKind::kSlip), 0);
  EXPECT_EQ(r.actuator_work, 0.0);
  EXPECT_EQ(r.friction_loss, 0.0);
}

TEST(Simulate, ElbowBreaksAwayWhenRampedTorqueReachesTheCone) {
  // v = t (1 V/s) from hanging at rest: both joints are held until K v(t) = c2, i.e.
  // t_b = c2/K = 0.2568 s, when the elbow breaks away forward.
  const Parameters p = Load("table1");
  const brachio::control::TableVoltage ramp({0.0, 1.0}, {0.0, 1.0}, "ramp");
  SimulationOptions o = TightOptions(0.6, 1e-11);
  o.output_rate = 1000.0;
  const SimulationResult r = Simulate(p, ramp, State::Zero(), o);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  const double t_b = p.c2 / p.K;
  const brachio::sim::Event* first_slip = FirstElbowSlip(r);
  ASSERT_NE(first_slip, nullptr) << "the elbow never broke away";
  std::printf("[ measured ] elbow breakaway at %.12f s (c2/K = %.12f s)\n", first_slip->t, t_b);
  // The breakaway guard c2 − K v(t) is linear in t: located to root-finding accuracy, 1e-9 s.
  EXPECT_NEAR(first_slip->t, t_b, 1e-9);
  EXPECT_EQ(first_slip->direction, 1.0);
  for (const brachio::sim::Sample& s : r.trajectory) {
    if (s.t < t_b) {
      ASSERT_EQ(s.x, State::Zero()) << "moved before breakaway, t = " << s.t;
    }
    // Any held joint stays inside its cone (1e-6 slack for a sample at the breakaway instant).
    ASSERT_LE(StuckReactionRatio(p, s.x, s.voltage), 1.0 + 1e-6) << "t = " << s.t;
  }
  EXPECT_GT(r.final_state[1], 0.01);  // the elbow has swung forward
  EXPECT_GT(r.final_state[3], 0.0);
}

TEST(Simulate, SlowSineBreaksTheHeldElbowAwayWhereKvReachesTheCone) {
  // v = sin(πt) from hanging at rest (the slow input of Fig. 4). While both joints are held the
  // state is constant and the integrator's steps grow long; a step across whole periods would
  // see the breakaway guard c2 − |K v| positive at both ends and never break the elbow loose.
  // The sine's quarter-period breakpoints keep v monotonic over each step, so breakaway comes
  // exactly where K sin(π t_b) = c2.
  const Parameters p = Load("table1");
  const brachio::control::SineVoltage slow(1.0, 0.5);
  SimulationOptions o = TightOptions(3.0, 1e-10);
  o.output_rate = 100.0;
  const SimulationResult r = Simulate(p, slow, State::Zero(), o);
  ASSERT_EQ(r.status, SimulationStatus::kCompleted) << r.message;
  const double t_b = std::asin(p.c2 / p.K) / M_PI;
  const brachio::sim::Event* first_slip = FirstElbowSlip(r);
  ASSERT_NE(first_slip, nullptr) << "the elbow never broke away";
  std::printf("[ measured ] slow sine: elbow breakaway at %.12f s (asin(c2/K)/pi = %.12f s)\n", first_slip->t, t_b);
  EXPECT_NEAR(first_slip->t, t_b, 1e-8);
  // And it swings: the elbow moves tens of degrees, as under the 1 Hz input.
  double peak = 0.0;
  for (const brachio::sim::Sample& s : r.trajectory) peak = std::max(peak, std::abs(s.x[1]));
  EXPECT_GT(peak, 0.3);
}

TEST(SineVoltage, BreakpointsAreTheQuarterPeriodsStrictlyAfterT) {
  const brachio::control::SineVoltage s(2.0, 0.5);  // period 2 s, quarter 0.5 s
  EXPECT_DOUBLE_EQ(s.NextBreakpoint(0.0), 0.5);
  EXPECT_DOUBLE_EQ(s.NextBreakpoint(0.5), 1.0);
  EXPECT_DOUBLE_EQ(s.NextBreakpoint(0.74), 1.0);
  EXPECT_DOUBLE_EQ(s.NextBreakpoint(3.2), 3.5);
  EXPECT_TRUE(std::isinf(brachio::control::SineVoltage(1.0, 0.0).NextBreakpoint(1.0)));
}

}  // namespace
