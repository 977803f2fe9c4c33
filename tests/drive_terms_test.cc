// The drive's own dynamics and the sensor offsets in the simulated plant and the runtime:
// the torque lag Td as a state sim::HeldVoltagePlant carries from tick to tick, the torque–speed
// line (model::Limits::Available) in the simulated robot's actuator and the supervisor's clamp,
// the elbow encoder's offset o2 read by the robot and subtracted by the estimator, and what the
// ladder laws do on a plant with armature and centre-of-mass offsets, or a lagging drive.
// Every number asserted is measured from the motion; the tolerances are stated where they are.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/robot_interface.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/supervisor.h"
#include "brachio/sim/held_voltage_plant.h"
#include "malloc_guard.h"
#include "test_designs.h"

namespace {

namespace cfg = brachio::config;
namespace rt = brachio::runtime;
namespace model = brachio::model;
using model::State;

constexpr double kSpacing = 0.6;  // m, the paper's ladder
constexpr double kTick = 0.002;   // s, the runtime's 500 Hz

// table1 without friction: a step in v then moves the elbow from rest at once (no stiction).
model::Parameters Frictionless(double lag) {
  model::Parameters p = model::LoadModel("table1").parameters;
  p.d1 = p.d2 = p.c1 = p.c2 = 0.0;
  p.Td = lag;
  return p;
}

brachio::sim::IntegratorOptions Tight() {
  brachio::sim::IntegratorOptions o;
  o.rtol = o.atol = 1e-11;
  return o;
}

// θ2(t) − θ2(0) from rest under a step v, in ticks of kTick.
std::vector<double> ElbowAfterStep(const model::Parameters& p, double volts, int ticks) {
  brachio::sim::HeldVoltagePlant plant(p, Tight());
  State x = State::Zero();
  std::vector<double> out;
  for (int k = 0; k < ticks; ++k) {
    EXPECT_TRUE(plant.Advance(x, volts, kTick));
    out.push_back(x[1]);
  }
  return out;
}

// ∫0^t ∫0^s (1 − e^{−r/Td}) dr ds over ∫0^t ∫0^s dr ds: the elbow's displacement from rest under
// a lagged step, relative to the lag-free one, while the motion is small (the torque is the only
// thing that moves the elbow at first: gravity and the velocity terms are O(t²) smaller).
double LagDisplacementRatio(double t, double lag) {
  return (0.5 * t * t - lag * t + lag * lag * (1.0 - std::exp(-t / lag))) / (0.5 * t * t);
}

// --- 1. the lag as a state of the drive -------------------------------------------------------

// A 5 V step from rest: the elbow moves as the integral of a torque 1 − e^{−t/Td}. Over the
// first 10 ticks (20 ms, Td = 20 ms) the lagged displacement over the lag-free one follows the
// ratio of the double integrals to 2 % (the neglected gravity and velocity terms), far from 1 (no
// lag) and from a lag restarted at each tick (which would stay near its first tick's ratio).
TEST(DriveLag, AStepInVoltageMovesTheElbowAsTheLaggedTorque) {
  const double lag = 0.02;
  const std::vector<double> free = ElbowAfterStep(Frictionless(0.0), 5.0, 10);
  const std::vector<double> lagged = ElbowAfterStep(Frictionless(lag), 5.0, 10);
  for (int k = 0; k < 10; ++k) {
    const double t = kTick * (k + 1);
    const double measured = lagged[k] / free[k];
    const double expected = LagDisplacementRatio(t, lag);
    EXPECT_NEAR(measured, expected, 0.02 * expected) << "t = " << t;
    if (k == 9) std::printf("[measured] Td 20 ms, t 20 ms: displacement ratio %.5f (double integral %.5f)\n", measured, expected);
  }
  EXPECT_LT(lagged[9] / free[9], 0.5);  // after one Td the lagged elbow has moved less than half
}

// The carried torque is continuous across ticks: 20 ticks of 2 ms reach the state one 40 ms
// interval reaches, to 1e-8 rad (the integrator's tolerance is 1e-11), and the drive's carried
// voltage is v (1 − e^{−t/Td}) at each tick's end (1e-12 V).
TEST(DriveLag, TheCarriedTorqueIsContinuousAcrossTicks) {
  const model::Parameters p = Frictionless(0.02);
  brachio::sim::HeldVoltagePlant ticked(p, Tight()), once(p, Tight());
  State a = State::Zero(), b = State::Zero();
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(ticked.Advance(a, 5.0, kTick));
    EXPECT_NEAR(ticked.drive_voltage(), 5.0 * (1.0 - std::exp(-kTick * (k + 1) / p.Td)), 1e-12);
  }
  ASSERT_TRUE(once.Advance(b, 5.0, 20 * kTick));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], b[i], 1e-8) << i;
  EXPECT_GT(std::abs(a[1]), 1e-3);  // the elbow really moved
}

// Reset and swap: SetDrive(0) is a drive at rest (the next step starts from no torque, as a new
// plant does, bit for bit); AdvanceDrive (the arm held) moves the torque alone.
TEST(DriveLag, SetDriveRestartsAndAdvanceDriveFollowsTheCommandAlone) {
  const model::Parameters p = Frictionless(0.01);
  brachio::sim::HeldVoltagePlant used(p, Tight()), fresh(p, Tight());
  State x = State::Zero();
  ASSERT_TRUE(used.Advance(x, 7.0, 0.05));
  EXPECT_GT(used.drive_voltage(), 6.0);
  used.SetDrive(0.0);
  State a = State::Zero(), b = State::Zero();
  ASSERT_TRUE(used.Advance(a, 3.0, 0.01));
  ASSERT_TRUE(fresh.Advance(b, 3.0, 0.01));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], b[i], 1e-12) << i;
  used.SetDrive(2.0);
  used.AdvanceDrive(-4.0, 0.01);  // one Td: −4 + 6 e^{−1}
  EXPECT_NEAR(used.drive_voltage(), -4.0 + 6.0 * std::exp(-1.0), 1e-12);
}

// Without a lag nothing carries: the drive's torque is the held voltage's.
TEST(DriveLag, WithoutALagTheDriveIsTheHeldVoltage) {
  brachio::sim::HeldVoltagePlant plant(Frictionless(0.0), Tight());
  State x = State::Zero();
  ASSERT_TRUE(plant.Advance(x, 4.0, kTick));
  EXPECT_EQ(plant.drive_voltage(), 4.0);
  ASSERT_TRUE(plant.Advance(x, -1.5, kTick));
  EXPECT_EQ(plant.drive_voltage(), -1.5);
}

TEST(DriveLag, AdvanceWithALagAllocatesNothing) {
  model::Parameters p = model::LoadModel("table1").parameters;  // with friction: stick-slip events too
  p.Td = 0.02;
  brachio::sim::HeldVoltagePlant plant(p, {});
  State x = State::Zero();
  long allocations = 0;
  for (int k = 0; k < 500; ++k) {
    const double v = 6.0 * std::sin(0.02 * k);
    brachio::testing::AllocationCounter counter;
    const bool ok = plant.Advance(x, v, kTick);
    plant.AdvanceDrive(v, 0.0);
    allocations += counter.Stop();
    ASSERT_TRUE(ok) << k;
  }
  EXPECT_TRUE(brachio::testing::GuardInstalled());
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(std::abs(x[1]), 0.05);  // it swung
}

// --- the runtime on a plant: one task, stepped with full observation ---------------------------

struct Observed {
  rt::Outcome outcome = rt::Outcome::kRunning;
  std::string reason;
  int rungs = 0;
  double worst_miss = 0.0;        // m: the largest of `misses`
  std::vector<double> misses;     // m, per swing: the truth's closest approach to the bar aimed at, up to the grasp
  double theta2_bias = 0.0;       // rad: mean of estimate − truth of the encoder's angle φ_B − φ_A during swings
  long swing_ticks = 0;
  long line_bound = 0;            // commands the torque–speed line cut
  long over_line = 0;             // commands beyond the line (must be 0)
  double peak_elbow_speed = 0.0;  // rad/s, the truth's
};

Observed RunTaskObserved(const cfg::ControllerConfig& c, const model::RobotModel& plant, int rungs, std::uint64_t seed = 3) {
  rt::SupervisorOptions so;
  so.start = rt::TaskStart::kCeiling;
  so.rungs = rungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  std::vector<brachio::world::Point> bars = {{0.0, 0.0}};
  for (int k = 0; k <= rungs; ++k) bars.push_back({bars.back().x + kSpacing, 0.0});
  rt::SimulatedRobot robot(plant.parameters, bars, rt::StartPose::kCeiling,
                           rt::SimulatedRobotOptionsFor(c, plant, seed));
  Observed o;
  rt::Command command;
  rt::SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  double bias_sum = 0.0, miss = std::numeric_limits<double>::infinity(), aimed_x = std::nan("");
  const model::Limits& limits = c.model.limits;
  for (long tick = 0; tick < 30000 && sup.outcome() == rt::Outcome::kRunning; ++tick) {
    rt::StepReport report;
    command = sup.Step(static_cast<double>(tick) * kTick, reading, fresh, report);
    const double w = report.estimate[3];
    if (command.voltage != 0.0) {
      const double available = limits.Available(command.voltage > 0.0 ? 1.0 : -1.0, w);
      if (std::abs(command.voltage) > available + 1e-12) ++o.over_line;
      if (available < limits.voltage && std::abs(command.voltage) >= available - 1e-12) ++o.line_bound;
    }
    if (report.phase == rt::Phase::kSwing || report.phase == rt::Phase::kClosing) {
      if (report.target_x != aimed_x) {
        if (std::isfinite(miss)) o.misses.push_back(miss);
        aimed_x = report.target_x;
        miss = std::numeric_limits<double>::infinity();
      }
      rt::RobotTruth truth;
      robot.Truth(truth);
      if (truth.pivot_arm == report.pivot_arm) {  // e = φ_B − φ_A is θ2 with arm A on the pivot, −θ2 with B
        bias_sum += (report.pivot_arm == 0 ? 1.0 : -1.0) * (report.estimate[1] - truth.q[1]);
        ++o.swing_ticks;
      }
      const model::Vector2 g = robot.FreeGripperPosition();
      miss = std::min(miss, std::hypot(g[0] - report.target_x, g[1] - report.target_y));
      o.peak_elbow_speed = std::max(o.peak_elbow_speed, std::abs(truth.q[3]));
    }
    fresh = robot.Exchange(command, reading);
  }
  if (std::isfinite(miss)) o.misses.push_back(miss);
  for (double m : o.misses) o.worst_miss = std::max(o.worst_miss, m);
  o.outcome = sup.outcome();
  o.reason = sup.reason();
  o.rungs = sup.rungs_completed();
  o.theta2_bias = o.swing_ticks > 0 ? bias_sum / static_cast<double>(o.swing_ticks) : 0.0;
  return o;
}

const cfg::ControllerConfig& Table1Config() {
  static const cfg::ControllerConfig c = brachio::testing::PaperLadderConfig("table1", "drive_terms_test");
  return c;
}

model::RobotModel Table1With(void (*change)(model::RobotModel&)) {
  model::RobotModel m = model::LoadModel("table1");
  change(m);
  return m;
}

std::string Misses(const Observed& o) {
  std::string s;
  for (double m : o.misses) s += (s.empty() ? "" : " ") + std::to_string(m * 1000.0).substr(0, 5);
  return s + " mm";
}

// --- 2. the torque–speed line -------------------------------------------------------------------

// A hanging robot under a held +10 V: without the line the elbow passes 8 rad/s; with a no-load
// speed of 4 rad/s the drive gives nothing at 4 rad/s, so the elbow stays below it but for what
// gravity and the arm's swing add within a tick (measured: the peak, asserted below 4.4 rad/s).
TEST(DriveLine, TheSimulatedActuatorFollowsTheTorqueSpeedLine) {
  model::RobotModel m = model::LoadModel("table1");
  const auto peak = [&](double no_load) {
    m.limits.no_load_speed = no_load;
    rt::SimulatedRobotOptions o = rt::SimulatedRobotOptionsFor(Table1Config(), m, 1);
    EXPECT_EQ(o.no_load_speed, no_load);
    rt::SimulatedRobot robot(m.parameters, {{0.0, 0.0}}, rt::StartPose::kHanging, o);
    rt::Command c;
    c.enable = true;
    c.voltage = 10.0;
    c.gripper_open[1] = true;
    rt::SensorReading r;
    double fastest = 0.0;
    for (int k = 0; k < 150; ++k) {
      robot.Exchange(c, r);
      fastest = std::max(fastest, robot.state()[3]);
    }
    return fastest;
  };
  const double without = peak(0.0), with = peak(4.0);
  std::printf("[measured] held 10 V from hanging, 0.3 s: peak elbow speed %.3f rad/s without the line, %.3f with no-load 4 rad/s\n",
              without, with);
  EXPECT_GT(without, 8.0);
  EXPECT_LT(with, 4.4);
  EXPECT_GT(with, 3.0);  // it does get near the line
}

// The supervisor clamps its command to the same line at its estimated elbow speed: on a ladder run
// with a no-load speed of 10 rad/s (the swing's elbow peaks near 9.4 rad/s) no command exceeds
// Available, the line binds on some ticks (measured: about 100), and the run completes its rungs
// (with 9 rad/s it no longer does: the swing then times out short of the bar).
TEST(DriveLine, TheSupervisorClampsToTheLine) {
  cfg::ControllerConfig c = Table1Config();
  c.model.limits.no_load_speed = 10.0;
  model::RobotModel plant = c.model;
  const Observed o = RunTaskObserved(c, plant, 3);
  std::printf("[measured] no-load 10 rad/s: %ld commands cut by the line, outcome %s, misses %s\n", o.line_bound,
              o.reason.c_str(), Misses(o).c_str());
  EXPECT_EQ(o.over_line, 0);
  EXPECT_GT(o.line_bound, 0);
  EXPECT_EQ(o.outcome, rt::Outcome::kCompleted) << o.reason;
  EXPECT_EQ(o.rungs, 3);
}

// --- 3. the elbow encoder's offset ---------------------------------------------------------------

// A plant whose encoder reads θ2 + 0.05 rad: a controller that knows o2 estimates θ2 without bias
// (|mean error| < 5 mrad over the swings: quantisation and the α-β tracker) and completes three
// rungs; one that does not know it carries the whole 0.05 rad (to 5 mrad) into its estimate.
TEST(DriveOffsets, TheEstimatorSubtractsTheEncoderOffsetItKnows) {
  const model::RobotModel plant = Table1With([](model::RobotModel& m) { m.parameters.o2 = 0.05; });
  cfg::ControllerConfig knows = Table1Config();
  knows.model.parameters.o2 = 0.05;
  const Observed k = RunTaskObserved(knows, plant, 3);
  const Observed u = RunTaskObserved(Table1Config(), plant, 3);
  std::printf("[measured] encoder offset 0.05 rad: known: bias %.5f rad, %s (%d rungs), misses %s; unknown: bias %.5f rad, %s (%d rungs), misses %s\n",
              k.theta2_bias, k.reason.c_str(), k.rungs, Misses(k).c_str(), u.theta2_bias, u.reason.c_str(), u.rungs,
              Misses(u).c_str());
  EXPECT_GT(k.swing_ticks, 300);
  EXPECT_LT(std::abs(k.theta2_bias), 0.005);
  EXPECT_EQ(k.outcome, rt::Outcome::kCompleted) << k.reason;
  EXPECT_EQ(k.rungs, 3);
  EXPECT_GT(u.swing_ticks, 50);
  EXPECT_NEAR(u.theta2_bias, 0.05, 0.005);
}

}  // namespace

namespace {

// --- 4. what the laws can and cannot do ----------------------------------------------------------

model::RobotModel WithArmatureAndOffsets() {
  model::RobotModel m = model::LoadModel("table1");
  model::Parameters& p = m.parameters;
  p.Ia = 0.3 * (p.m2 * p.lc2 * p.lc2 + p.I2);  // 30 % of m22
  p.e1 = 0.0058;                               // AcroMonk's centres of mass off the axes (model import)
  p.e2 = 0.0088;
  return m;
}

// The ladder's ω for `m` at 0.6 m, as a config for a controller whose model is `m`.
cfg::ControllerConfig RedesignedFor(const model::RobotModel& m) {
  cfg::ControllerConfig c = Table1Config();
  const brachio::design::LadderDesign d =
      brachio::design::DesignLadder(brachio::design::LadderProblemFor(m, kSpacing), {});
  EXPECT_TRUE(d.report.converged()) << d.report.message;
  c.model = m;
  for (cfg::Rung& r : c.rungs) r.omega = d.omega;
  return c;
}

// The laws take M and N from model::Terms: a controller model with the plant's armature (30 % of
// m22) and centre-of-mass offsets (5.8, 8.8 mm) cancels them, and the ladder redesigned on it
// (ω 3.3233 rad/s against table1's 3.3588) completes three rungs for seeds 1–3; the nominal design
// on the same plant does not reach its first bar (closest approach measured ~101 mm; asserted
// > 50 mm).
TEST(DriveLaws, ALawThatKnowsTheArmatureAndOffsetsCancelsThem) {
  const model::RobotModel plant = WithArmatureAndOffsets();
  const cfg::ControllerConfig knows = RedesignedFor(plant);
  for (std::uint64_t seed : {1, 2, 3}) {
    const Observed k = RunTaskObserved(knows, plant, 3, seed);
    const Observed u = RunTaskObserved(Table1Config(), plant, 3, seed);
    std::printf("[measured] Ia 30 %% of m22, e 5.8/8.8 mm, seed %d: redesigned (omega %.6f) %s, %d rungs, closest %s; "
                "nominal (omega %.6f) %s, %d rungs, closest %s\n",
                static_cast<int>(seed), knows.rungs[0].omega, k.reason.c_str(), k.rungs, Misses(k).c_str(),
                Table1Config().rungs[0].omega, u.reason.c_str(), u.rungs, Misses(u).c_str());
    EXPECT_EQ(k.outcome, rt::Outcome::kCompleted) << k.reason;
    EXPECT_EQ(k.rungs, 3);
    EXPECT_NE(u.outcome, rt::Outcome::kCompleted);
    EXPECT_EQ(u.rungs, 0);
    EXPECT_GT(u.worst_miss, 0.05);
  }
}

// The laws command v, not τ: a lag they do not know is not compensated. On table1 (a swing of
// π/ω ≈ 0.94 s) the ladder still completes three rungs with Td = 5 and 20 ms; the 30 and 40 ms
// results are printed (measured: 30 ms times out on its second swing).
TEST(DriveLaws, TheLadderCapturesThroughAnUncompensatedLagOf5And20ms) {
  for (double lag : {0.005, 0.02, 0.03, 0.04}) {
    model::RobotModel plant = model::LoadModel("table1");
    plant.parameters.Td = lag;
    const Observed o = RunTaskObserved(Table1Config(), plant, 3);
    std::printf("[measured] Td %g ms, no compensation: %s, %d rungs, closest %s\n", lag * 1e3, o.reason.c_str(), o.rungs,
                Misses(o).c_str());
    if (lag <= 0.02) {
      EXPECT_EQ(o.outcome, rt::Outcome::kCompleted) << lag << ": " << o.reason;
      EXPECT_EQ(o.rungs, 3);
    }
  }
}

// A whole ceiling task on a plant with every drive term on (a 10 ms lag, a 12 rad/s no-load speed,
// a 0.02 rad encoder offset the controller knows): Supervisor::Step and SimulatedRobot::Exchange
// allocate nothing, as without them (runtime_no_allocation_test), and the task completes.
TEST(DriveTerms, AWholeTaskWithEveryDriveTermAllocatesNothing) {
  cfg::ControllerConfig c = Table1Config();
  c.model.parameters.o2 = 0.02;
  c.model.limits.no_load_speed = 12.0;
  model::RobotModel plant = c.model;
  plant.parameters.Td = 0.01;
  rt::SupervisorOptions so;
  so.start = rt::TaskStart::kCeiling;
  so.rungs = 3;
  rt::Supervisor sup;
  sup.Configure(c, so);
  std::vector<brachio::world::Point> bars = {{0.0, 0.0}};
  for (int k = 0; k <= 3; ++k) bars.push_back({bars.back().x + kSpacing, 0.0});
  rt::SimulatedRobot robot(plant.parameters, bars, rt::StartPose::kCeiling, rt::SimulatedRobotOptionsFor(c, plant, 5));
  rt::Command command;
  rt::SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  long allocations = 0, ticks = 0;
  for (; ticks < 30000 && sup.outcome() == rt::Outcome::kRunning; ++ticks) {
    rt::StepReport report;
    brachio::testing::AllocationCounter counter;
    command = sup.Step(static_cast<double>(ticks) * kTick, reading, fresh, report);
    fresh = robot.Exchange(command, reading);
    allocations += counter.Stop();
  }
  EXPECT_EQ(sup.outcome(), rt::Outcome::kCompleted) << sup.reason();
  EXPECT_GT(ticks, 1500);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
