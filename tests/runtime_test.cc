// The runtime controller in simulation: Supervisor + StateEstimator + SimulatedRobot + RunTask.
//
// Whole brachiation tasks as in sec. 4.3 of the paper (continuous locomotion: 3 rungs from the
// ceiling, and swing-up from hanging followed by 3 rungs), the "flipped over" coordinate map of
// the arm swap, capture decided from the sensed (estimated) state, missed bars, and the safety
// layer (voltage limit, NaN, robot faults, stale data / watchdog, operator interrupt), and the
// effect of the friction-sign deadband.
//
// The controller configs are designed once per process by the library (design::DesignLadder,
// design::SearchSwingUp), exactly as `brachio design ladder|swingup -o` would; the expected
// values in the assertions come from the paper, from geometry, or from the task definition,
// never from the code under test. The run log's rows are checked cell by cell against rows
// written out by hand from the column list (README "The runtime controller").

#include <gtest/gtest.h>

#include "test_designs.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/config/controller_config.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/design/ladder.h"
#include "brachio/design/problem.h"
#include "brachio/design/swingup.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/estimator.h"
#include "brachio/runtime/robot_interface.h"
#include "brachio/runtime/run.h"
#include "brachio/runtime/run_log.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/supervisor.h"

namespace {

namespace cfg = brachio::config;
namespace rt = brachio::runtime;
namespace design = brachio::design;
using brachio::model::State;
using brachio::model::Vector2;

constexpr double kSpacing = 0.6;  // m, the paper's ladder (sec. 4.1.1)
constexpr int kRungs = 3;         // sec. 4.3: continuous locomotion over 3 rungs

// --- configs, designed once --------------------------------------------------------------------

// ctest runs every test in a process of its own, so each design is made lazily, once per
// process, and only by the tests that need it (the swing-up search takes ~1 s).
struct LadderDesign {
  cfg::ControllerConfig config;
  double omega = 0.0;
};

const LadderDesign& GetLadder() {
  static const LadderDesign d = [] {
    LadderDesign out;
    out.config = brachio::testing::PaperLadderConfig("table1", "runtime_test");
    out.omega = out.config.rungs.front().omega;
    return out;
  }();
  return d;
}

struct SwingUpDesign {
  cfg::ControllerConfig config;
  double ladder_omega = 0.0, ke = 0.0, ratio = 0.0;
};

const SwingUpDesign& GetSwingUp() {
  static const SwingUpDesign d = [] {
    SwingUpDesign out;
    // The runtime's 3 V x 0.1 s pulse, the bar ahead, the CLI's search defaults (time
    // objective, K_e 0.01:1.5, R 0.9:1.3).
    design::SwingUpSolution sd;
    out.config = brachio::testing::PaperSwingUpConfig("swingup-tuned", "runtime_test", &sd);
    out.ladder_omega = sd.ladder_omega;
    out.ke = sd.design.ke;
    out.ratio = sd.design.energy_ratio;
    return out;
  }();
  return d;
}

// Bars for a task: ceiling starts on bars 0 and 1 and swings to 3 more; hanging starts on bar 0,
// swings up to bar 1, then swings to 3 more (as `brachio run` lays them out).
std::vector<brachio::world::Point> Bars(int rungs, rt::TaskStart start) {
  std::vector<brachio::world::Point> bars = {{0.0, 0.0}};
  const int swings = rungs + 1;
  (void)start;  // both starts need rungs + 1 bars beyond the first
  for (int k = 0; k < swings; ++k) bars.push_back({bars.back().x + kSpacing, 0.0});
  return bars;
}

rt::SimulatedRobotOptions RobotOptions(const cfg::ControllerConfig& c, std::uint64_t seed) {
  rt::SimulatedRobotOptions o;  // default sensor noise, gyro bias and drift, gripper delays
  o.control_period = 1.0 / c.control_rate;
  o.voltage_limit = c.model.limits.voltage;
  o.elbow_speed_limit = c.model.limits.elbow_speed;
  o.seed = seed;
  return o;
}

rt::StartPose PoseFor(rt::TaskStart s) {
  return s == rt::TaskStart::kCeiling ? rt::StartPose::kCeiling : rt::StartPose::kHanging;
}

// --- robot wrappers ------------------------------------------------------------------------------

// Records every command the controller sends (RunTask sends each one through Exchange, the
// final safe/disabled one included).
class RecordingRobot : public rt::RobotInterface {
 public:
  explicit RecordingRobot(rt::RobotInterface& inner) : inner_(inner) { commands.reserve(1 << 16); }
  bool Exchange(const rt::Command& c, rt::SensorReading& r) noexcept override {
    commands.push_back(c);
    return inner_.Exchange(c, r);
  }
  bool Truth(rt::RobotTruth& t) const noexcept override { return inner_.Truth(t); }
  std::vector<rt::Command> commands;

 private:
  rt::RobotInterface& inner_;
};

// The robot reports a fault (status != 0) in every reading from exchange `from` on (exchange 0
// is RunTask's first, whose reading the tick-0 Step sees).
class FaultingRobot : public rt::RobotInterface {
 public:
  FaultingRobot(rt::RobotInterface& inner, long from) : inner_(inner), from_(from) {}
  bool Exchange(const rt::Command& c, rt::SensorReading& r) noexcept override {
    const bool ok = inner_.Exchange(c, r);
    if (n_++ >= from_) r.status = 4u;
    return ok;
  }
  bool Truth(rt::RobotTruth& t) const noexcept override { return inner_.Truth(t); }

 private:
  rt::RobotInterface& inner_;
  long from_;
  long n_ = 0;
};

// The link goes dead from exchange `from` on: Exchange returns false and leaves the reading as it
// was (stale). The simulated robot behind it keeps running on the commands (a one-way loss).
class StaleLinkRobot : public rt::RobotInterface {
 public:
  StaleLinkRobot(rt::RobotInterface& inner, long from) : inner_(inner), from_(from) {}
  bool Exchange(const rt::Command& c, rt::SensorReading& r) noexcept override {
    rt::SensorReading fresh;
    inner_.Exchange(c, fresh);
    if (n_++ >= from_) return false;
    r = fresh;
    return true;
  }
  bool Truth(rt::RobotTruth& t) const noexcept override { return inner_.Truth(t); }

 private:
  rt::RobotInterface& inner_;
  long from_;
  long n_ = 0;
};

// --- a stepping loop with full observation (the same order as RunTask) ---------------------------

struct TickRecord {
  double t = 0.0;
  rt::Phase phase = rt::Phase::kCalibrate;
  rt::TaskEvent event = rt::TaskEvent::kNone;
  rt::Command command;
  State estimate = State::Zero();
  State truth = State::Zero();  // the plant state the reading was taken from
  int robot_pivot = -1;         // SimulatedRobot's pivot arm at that reading
  int supervisor_pivot = -1;
};

struct Trace {
  std::vector<TickRecord> ticks;
  rt::Outcome outcome = rt::Outcome::kRunning;
  std::string reason;
  int rungs_completed = 0;
  double peak_voltage = 0.0;
};

// `before_step(tick, t)` runs before each Step (to interrupt, say). `sim` is the simulated robot
// behind `robot` (for the truth and its pivot).
Trace Drive(rt::Supervisor& s, rt::RobotInterface& robot, const rt::SimulatedRobot& sim, double period,
            double max_time, const std::function<void(long, double)>& before_step = {}) {
  Trace trace;
  trace.ticks.reserve(static_cast<std::size_t>(max_time / period) + 2);
  rt::Command command;
  rt::SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  for (long tick = 0;; ++tick) {
    const double t = static_cast<double>(tick) * period;
    if (before_step) before_step(tick, t);
    if (t > max_time && s.outcome() == rt::Outcome::kRunning) s.Interrupt(t);
    TickRecord rec;
    rec.truth = sim.state();
    rec.robot_pivot = sim.pivot_arm();
    rt::StepReport report;
    command = s.Step(t, reading, fresh, report);
    rec.t = t;
    rec.phase = report.phase;
    rec.event = report.event;
    rec.command = command;
    rec.estimate = report.estimate;
    rec.supervisor_pivot = s.pivot_arm();
    trace.ticks.push_back(rec);
    if (s.outcome() != rt::Outcome::kRunning) {
      robot.Exchange(command, reading);
      break;
    }
    fresh = robot.Exchange(command, reading);
  }
  trace.outcome = s.outcome();
  trace.reason = s.reason();
  trace.rungs_completed = s.rungs_completed();
  trace.peak_voltage = s.peak_voltage();
  return trace;
}

// Every command of a run is finite and within the limit; returns the largest |v| seen.
double CheckCommands(const std::vector<rt::Command>& commands, double limit, const std::string& what) {
  double peak = 0.0;
  long bad = 0;
  for (const rt::Command& c : commands) {
    if (!std::isfinite(c.voltage) || std::abs(c.voltage) > limit) ++bad;
    if (std::isfinite(c.voltage)) peak = std::max(peak, std::abs(c.voltage));
  }
  EXPECT_EQ(bad, 0) << what << ": commands NaN or over the " << limit << " V limit";
  return peak;
}

// A safe command: zero voltage, drive disabled, both grippers commanded closed (hold on).
void ExpectSafe(const rt::Command& c, const std::string& what) {
  EXPECT_EQ(c.voltage, 0.0) << what;
  EXPECT_FALSE(c.enable) << what;
  EXPECT_FALSE(c.gripper_open[0]) << what;
  EXPECT_FALSE(c.gripper_open[1]) << what;
}

struct TaskRun {
  rt::RunResult result;
  std::vector<rt::Command> commands;
  bool fallen = false;
};

TaskRun RunWithRunTask(const cfg::ControllerConfig& c, rt::TaskStart start, std::uint64_t seed,
                       rt::SimulatedRobotOptions ro, rt::SupervisorOptions so = {}) {
  so.start = start;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  ro.seed = seed;
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, start), PoseFor(start), ro);
  RecordingRobot rec(sim);
  rt::RunOptions run;
  run.max_time = 60.0;
  run.seed = seed;
  TaskRun out;
  out.result = rt::RunTask(sup, c, rec, run);
  out.commands = std::move(rec.commands);
  out.fallen = sim.fallen();
  return out;
}

// --- 0. the designs are the paper's -----------------------------------------------------------

// The fixture's configs: ω for table1 at 0.6 m is the paper's 3.36 rad/s (3 s.f., sec. 4.1.1)
// and the project's reference value 3.35877024 rad/s (to 1e-6, far above the design's 1e-9).
TEST(RuntimeDesigns, LadderOmegaIsThePapers) {
  const double omega = GetLadder().omega;
  EXPECT_NEAR(omega, 3.36, 0.005);
  EXPECT_NEAR(omega, 3.35877024, 1e-6);
  const SwingUpDesign& s = GetSwingUp();
  EXPECT_NEAR(s.ladder_omega, 3.33535772, 1e-6);  // swingup-tuned at 0.6 m (reference)
  // The swing-up search's gains lie inside its search box (K_e 0.01..1.5, R 0.9..1.3); the exact
  // optimum is the swing-up search's business (tests/swingup_test.cc), not the runtime's.
  EXPECT_GE(s.ke, 0.01);
  EXPECT_LE(s.ke, 1.5);
  EXPECT_GE(s.ratio, 0.9);
  EXPECT_LE(s.ratio, 1.3);
  std::printf("[measured] ladder omega %.8f (table1), %.8f (swingup-tuned); swing-up K_e %.6g, R %.6g\n", omega,
              s.ladder_omega, s.ke, s.ratio);
}

// --- 1. whole tasks in simulation, 20 seeds each ---------------------------------------------

// Runs the task for seeds 1..20 and checks each: completed, every rung, not fallen, no command
// NaN or over the voltage limit; `more` adds checks of its own to each run.
struct SeedSweep {
  int completed = 0;
  double peak = 0.0, longest = 0.0, shortest = 1e9;
};
SeedSweep RunTwentySeeds(const cfg::ControllerConfig& c, rt::TaskStart start,
                         const std::function<void(const TaskRun&, const std::string&)>& more = nullptr) {
  SeedSweep sweep;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const TaskRun r = RunWithRunTask(c, start, seed, RobotOptions(c, seed));
    const std::string what = "seed " + std::to_string(seed) + ": " + r.result.reason;
    EXPECT_EQ(r.result.outcome, rt::Outcome::kCompleted) << what;
    EXPECT_EQ(r.result.rungs_completed, kRungs) << what;
    EXPECT_FALSE(r.fallen) << what;
    if (r.result.outcome == rt::Outcome::kCompleted && r.result.rungs_completed == kRungs) ++sweep.completed;
    sweep.peak = std::max(sweep.peak, CheckCommands(r.commands, c.model.limits.voltage, what));
    sweep.longest = std::max(sweep.longest, r.result.duration);
    sweep.shortest = std::min(sweep.shortest, r.result.duration);
    if (more) more(r, what);
  }
  return sweep;
}

// Sec. 4.3: three rungs from the ceiling, with default sensor noise, gyro bias/drift and the
// random 0.08-0.1 s gripper release, for 20 seeds. Also (item 5): no command of any of these
// runs is NaN or above the config's 10 V limit.
TEST(RuntimeTask, ThreeRungsFromTheCeilingFor20Seeds) {
  const cfg::ControllerConfig& c = GetLadder().config;
  const SeedSweep sweep = RunTwentySeeds(c, rt::TaskStart::kCeiling, [](const TaskRun& r, const std::string& what) {
    // RunTask's own peak is the largest |command| it sent (the same numbers, so exact).
    double sent = 0.0;
    for (const auto& cmd : r.commands) sent = std::max(sent, std::abs(cmd.voltage));
    EXPECT_EQ(r.result.peak_voltage, sent) << what;
    // The final command stops the drive: done, not running.
    ASSERT_FALSE(r.commands.empty());
    EXPECT_FALSE(r.commands.back().enable) << what;
    EXPECT_EQ(r.commands.back().voltage, 0.0) << what;
  });
  EXPECT_EQ(sweep.completed, 20);
  // Sanity of the task time: 3 swings of ~pi/omega = 0.935 s plus calibration, release leads,
  // closing and settling (~0.4 s per rung) lie within 3..6 s.
  EXPECT_GT(sweep.shortest, 3.0);
  EXPECT_LT(sweep.longest, 6.0);
  RecordProperty("ceiling_completed", sweep.completed);
  std::printf("[measured] ceiling: %d/20 completed, task %.3f..%.3f s, peak |v| %.3f V\n", sweep.completed,
              sweep.shortest, sweep.longest, sweep.peak);
}

// From hanging: calibrate, kick, swing-up law to the bar 0.6 m ahead, then 3 ladder rungs; 20 seeds.
TEST(RuntimeTask, SwingUpThenThreeRungsFromHangingFor20Seeds) {
  const SeedSweep sweep = RunTwentySeeds(GetSwingUp().config, rt::TaskStart::kHanging);
  EXPECT_EQ(sweep.completed, 20);
  std::printf("[measured] hanging: %d/20 completed, task %.3f..%.3f s, peak |v| %.3f V\n", sweep.completed,
              sweep.shortest, sweep.longest, sweep.peak);
}

// RunTask's record of each swing, against the supervisor's timing: the law starts the config's
// lead after the open command (the kick's length after the kick from hanging), the capture call
// comes after the law starts, the gripper's switch reports closed its closing time later (to a
// tick), and the next swing's open command follows the settle time after the grasp.
TEST(RuntimeTask, SwingRecordsFollowTheSupervisorsTiming) {
  for (const rt::TaskStart start : {rt::TaskStart::kCeiling, rt::TaskStart::kHanging}) {
    const bool hanging = start == rt::TaskStart::kHanging;
    const cfg::ControllerConfig& c = hanging ? GetSwingUp().config : GetLadder().config;
    const TaskRun r = RunWithRunTask(c, start, 5, RobotOptions(c, 5));
    ASSERT_EQ(r.result.outcome, rt::Outcome::kCompleted) << r.result.reason;
    const std::vector<rt::SwingRecord>& swings = r.result.swings;
    ASSERT_EQ(swings.size(), static_cast<std::size_t>(kRungs + (hanging ? 1 : 0)));
    const rt::SupervisorOptions defaults;
    const double tick = 1.0 / c.control_rate;
    for (std::size_t k = 0; k < swings.size(); ++k) {
      const rt::SwingRecord& w = swings[k];
      const bool swingup = hanging && k == 0;
      EXPECT_EQ(w.swingup, swingup) << k;
      EXPECT_NEAR(w.law_on - w.start, swingup ? cfg::KickOf(*c.swingup)->duration : c.gripper_open_lead, 1e-9) << k;
      EXPECT_GT(w.close, w.law_on) << k;
      EXPECT_GE(w.grasped - w.close, defaults.gripper_close_time - 1e-9) << k;
      EXPECT_LE(w.grasped - w.close, defaults.gripper_close_time + 2.0 * tick + 1e-9) << k;
      if (k + 1 < swings.size()) {
        EXPECT_NEAR(swings[k + 1].start - w.grasped, defaults.settle_time, tick + 1e-9) << k;
      }
    }
    std::printf("[measured] %s: first swing open->grasp %.3f s, law->close %.3f s\n", hanging ? "hanging" : "ceiling",
                swings.front().grasped - swings.front().start, swings.front().close - swings.front().law_on);
  }
}

// --- 2. the flipped-over coordinate map --------------------------------------------------------

struct WorldPoints {
  Vector2 pivot_gripper, elbow, free_gripper;
};

WorldPoints PointsOf(const rt::SimulatedRobot& sim, const std::vector<brachio::world::Point>& bars,
                     const brachio::model::Parameters& p) {
  const brachio::world::Point& bar = bars[static_cast<std::size_t>(sim.pivot_bar())];
  const Vector2 pivot(bar.x, bar.y);
  const Vector2 q = sim.state().head<2>();
  return {pivot, pivot + brachio::model::ElbowPosition(p, q), pivot + brachio::model::GripperPosition(p, q)};
}

// Releasing the pivot gripper while the other holds swaps the arms' roles. Every point of the arm
// stays where it is: the elbow, and each physical gripper (arm A's and arm B's), by the model's
// own kinematics before and after (1e-12 m: a few ulps of trig on 0.5 m links); θ2' = −θ2
// (the relative elbow angle seen from the other arm) and θ1' = θ1 + θ2 + π (mod 2π).
TEST(RuntimeFlip, PivotReleaseKeepsEveryPointOfTheArm) {
  const cfg::ControllerConfig& c = GetLadder().config;
  const brachio::model::Parameters& p = c.model.parameters;
  const std::vector<brachio::world::Point> bars = {{0.0, 0.0}, {0.6, 0.0}, {1.2, 0.0}};
  rt::SimulatedRobot sim(p, bars, rt::StartPose::kCeiling, RobotOptions(c, 7));
  ASSERT_EQ(sim.pivot_arm(), 0);
  ASSERT_EQ(sim.held_bar(0), 1);
  ASSERT_EQ(sim.held_bar(1), 0);
  const WorldPoints before = PointsOf(sim, bars, p);
  const State x_before = sim.state();
  // Independent check of the start pose: arm B's gripper is on bar 0 (geometry, 1e-12 m).
  EXPECT_NEAR(before.free_gripper.x(), bars[0].x, 1e-12);
  EXPECT_NEAR(before.free_gripper.y(), 0.0, 1e-12);

  rt::Command open_pivot;
  open_pivot.enable = true;
  open_pivot.gripper_open[0] = true;  // arm A is the pivot
  rt::SensorReading r;
  int ticks = 0;
  while (sim.pivot_arm() == 0 && ticks < 100) {
    sim.Exchange(open_pivot, r);
    ++ticks;
  }
  ASSERT_EQ(sim.pivot_arm(), 1) << "the pivot never released";
  // Released within the gripper's 0.08-0.1 s (40-50 ticks at 500 Hz), not before.
  EXPECT_GE(ticks, 40);
  EXPECT_LE(ticks, 51);
  EXPECT_FALSE(sim.fallen());
  EXPECT_EQ(sim.pivot_bar(), 0);
  EXPECT_EQ(sim.held_bar(0), -1);
  const WorldPoints after = PointsOf(sim, bars, p);
  const State x_after = sim.state();
  EXPECT_LT((after.elbow - before.elbow).norm(), 1e-12);
  EXPECT_LT((after.pivot_gripper - before.free_gripper).norm(), 1e-12);  // arm B's gripper
  EXPECT_LT((after.free_gripper - before.pivot_gripper).norm(), 1e-12);  // arm A's gripper
  EXPECT_EQ(x_after[1], -x_before[1]);
  EXPECT_NEAR(std::remainder(x_after[0] - (x_before[0] + x_before[1] + M_PI), 2.0 * M_PI), 0.0, 1e-12);
  // Both hands were on bars, so the arm was at rest and stays at rest.
  EXPECT_EQ(x_after[2], 0.0);
  EXPECT_EQ(x_after[3], 0.0);
}

// The same through whole supervised runs: at every swap of the robot's pivot (the release after
// each capture; a 3-rung run from the ceiling has 2) the elbow and both grippers stay put
// (1e-12 m), θ2' = −θ2, and the swinging afterwards (in the flipped model) still completes.
TEST(RuntimeFlip, EverySwapInASupervisedRunKeepsThePoints) {
  const cfg::ControllerConfig& c = GetLadder().config;
  const brachio::model::Parameters& p = c.model.parameters;
  const std::vector<brachio::world::Point> bars = Bars(kRungs, rt::TaskStart::kCeiling);
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(p, bars, rt::StartPose::kCeiling, RobotOptions(c, 3));
  int swaps = 0;
  double worst = 0.0;
  rt::Command command;
  rt::SensorReading reading;
  bool fresh = sim.Exchange(command, reading);
  for (long tick = 0; tick < 10000; ++tick) {
    rt::StepReport report;
    command = sup.Step(static_cast<double>(tick) / c.control_rate, reading, fresh, report);
    if (sup.outcome() != rt::Outcome::kRunning) break;
    const int pivot = sim.pivot_arm();
    const WorldPoints before = PointsOf(sim, bars, p);
    const State x_before = sim.state();
    fresh = sim.Exchange(command, reading);
    if (sim.pivot_arm() != pivot) {
      ++swaps;
      const WorldPoints after = PointsOf(sim, bars, p);
      worst = std::max({worst, (after.elbow - before.elbow).norm(),
                        (after.pivot_gripper - before.free_gripper).norm(),
                        (after.free_gripper - before.pivot_gripper).norm()});
      EXPECT_EQ(sim.state()[1], -x_before[1]) << "swap " << swaps;
      // The new pivot is the arm the supervisor made the pivot when it opened the other.
      EXPECT_EQ(sim.pivot_arm(), sup.pivot_arm()) << "swap " << swaps;
    }
  }
  EXPECT_EQ(sup.outcome(), rt::Outcome::kCompleted) << sup.reason();
  EXPECT_EQ(swaps, kRungs - 1);
  EXPECT_LT(worst, 1e-12);
  std::printf("[measured] %d swaps, worst point displacement %.3g m\n", swaps, worst);
}

// --- 3. capture from the sensed state ----------------------------------------------------------

struct EstimatorErrors {
  double theta1 = 0.0, theta2 = 0.0, theta1_dot = 0.0, theta2_dot = 0.0;
  long samples = 0;
  long pivot_mismatches = 0;  // swing ticks before the robot's pivot actually released
};

// The flipped-over map (simulated_robot.h), to compare in the supervisor's frame.
State Flipped(const State& x) {
  State y;
  y << x[0] + x[1] + M_PI, -x[1], x[2] + x[3], -x[3];
  return y;
}

// Estimate vs. truth over the ticks where the arm swings on one hand under a law (swing,
// swing-up), skipping the first 0.03 s of each swing phase only for the rates (the
// α-β tracker's start-up from rest at a release that happens 0-0.02 s after the law starts).
EstimatorErrors SwingErrors(const Trace& trace) {
  EstimatorErrors e;
  double phase_start = 0.0;
  rt::Phase last = rt::Phase::kCalibrate;
  for (const TickRecord& r : trace.ticks) {
    if (r.phase != last) {
      phase_start = r.t;
      last = r.phase;
    }
    const bool swinging = r.phase == rt::Phase::kSwing || r.phase == rt::Phase::kSwingUp;
    if (!swinging) continue;
    // The law starts 0.08 s after the open command and the gripper releases 0.08-0.1 s after
    // it: for up to 0.02 s of a swing the old pivot still holds (the arm cannot move yet) and
    // the robot has not swapped; the truth is then compared in the swapped frame.
    State truth = r.truth;
    if (r.robot_pivot != r.supervisor_pivot) {
      ++e.pivot_mismatches;
      truth = Flipped(r.truth);
    }
    ++e.samples;
    e.theta1 = std::max(e.theta1, std::abs(std::remainder(r.estimate[0] - truth[0], 2.0 * M_PI)));
    e.theta2 = std::max(e.theta2, std::abs(r.estimate[1] - truth[1]));
    if (r.t - phase_start > 0.03) {
      e.theta1_dot = std::max(e.theta1_dot, std::abs(r.estimate[2] - truth[2]));
      e.theta2_dot = std::max(e.theta2_dot, std::abs(r.estimate[3] - truth[3]));
    }
  }
  return e;
}

Trace DriveTask(const cfg::ControllerConfig& c, rt::TaskStart start, const rt::SimulatedRobotOptions& ro,
                rt::SupervisorOptions so = {}) {
  so.start = start;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, start), PoseFor(start), ro);
  return Drive(sup, sim, sim, 1.0 / c.control_rate, 60.0);
}

// The estimator's joint angles follow the true plant during the swings (default noise, bias
// 0.005 rad/s, drift): θ1 (integrated gyro) within 5 mrad — 0.02 m capture tolerance / 1 m arm
// reach is 20 mrad, so 5 mrad leaves the capture decision to the geometry — and θ2 (encoder,
// 0.31 mrad counts) within 2 mrad. 5 seeds from the ceiling, 3 from hanging (a longer swing-up
// integrates the gyro for ~4 s).
TEST(RuntimeEstimator, JointAnglesTrackTheTruthDuringSwings) {
  EstimatorErrors worst;
  for (int k = 0; k < 2; ++k) {
    const bool ceiling = k == 0;
    const cfg::ControllerConfig& c = ceiling ? GetLadder().config : GetSwingUp().config;
    for (std::uint64_t seed = 1; seed <= (ceiling ? 5u : 3u); ++seed) {
      const Trace t = DriveTask(c, ceiling ? rt::TaskStart::kCeiling : rt::TaskStart::kHanging, RobotOptions(c, seed));
      ASSERT_EQ(t.outcome, rt::Outcome::kCompleted) << t.reason;
      const EstimatorErrors e = SwingErrors(t);
      EXPECT_GT(e.samples, 3 * 400);  // ~0.9 s of swing per rung at 500 Hz
      // The supervisor and the robot disagree on the pivot only in the gripper's release window:
      // at most 0.02 s = 10 ticks (+1) at each of the swings that start with a swap.
      EXPECT_LE(e.pivot_mismatches, 11 * kRungs);
      EXPECT_LT(e.theta1, 5e-3) << (ceiling ? "ceiling" : "hanging") << " seed " << seed;
      EXPECT_LT(e.theta2, 2e-3) << (ceiling ? "ceiling" : "hanging") << " seed " << seed;
      worst.theta1 = std::max(worst.theta1, e.theta1);
      worst.theta2 = std::max(worst.theta2, e.theta2);
      worst.theta1_dot = std::max(worst.theta1_dot, e.theta1_dot);
      worst.theta2_dot = std::max(worst.theta2_dot, e.theta2_dot);
    }
  }
  // Rates: the gyro's white noise is 0.002 rad/s; the tracked elbow rate enters θ̇1 too when
  // arm B pivots. 0.3 rad/s is ~2 % of the swing's ~12 rad/s peak elbow rate.
  EXPECT_LT(worst.theta1_dot, 0.3);
  EXPECT_LT(worst.theta2_dot, 0.3);
  std::printf("[measured] max |estimate - truth| during swings: theta1 %.3g rad, theta2 %.3g rad, "
              "theta1_dot %.3g rad/s, theta2_dot %.3g rad/s\n",
              worst.theta1, worst.theta2, worst.theta1_dot, worst.theta2_dot);
}

// A gyro bias of 0.5 rad/s (100x the default) would put θ1 off by ~0.5 rad after one swing —
// metres at the gripper. The calibration (the arm still for 0.2 s) estimates it, the two-bar
// re-zero tracks its drift, so the task completes and the estimate stays as close as with the
// default bias (same tolerances as above). Negative control: with no calibration time the bias
// is not removed and the first swing cannot capture (the capture decision uses the sensed state).
TEST(RuntimeEstimator, LargeGyroBiasIsCalibratedAway) {
  for (int k = 0; k < 2; ++k) {
    const bool ceiling = k == 0;
    const cfg::ControllerConfig& c = ceiling ? GetLadder().config : GetSwingUp().config;
    const rt::TaskStart start = ceiling ? rt::TaskStart::kCeiling : rt::TaskStart::kHanging;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      rt::SimulatedRobotOptions ro = RobotOptions(c, seed);
      ro.gyro_bias = 0.5;
      const Trace t = DriveTask(c, start, ro);
      EXPECT_EQ(t.outcome, rt::Outcome::kCompleted) << t.reason;
      EXPECT_EQ(t.rungs_completed, kRungs);
      const EstimatorErrors e = SwingErrors(t);
      EXPECT_LT(e.theta1, 5e-3) << (ceiling ? "ceiling" : "hanging") << " seed " << seed;
      EXPECT_LT(e.theta2, 2e-3);
      if (seed == 1) {
        std::printf("[measured] gyro bias 0.5 rad/s, %s: theta1 error %.3g rad, theta2 %.3g rad\n",
                    ceiling ? "ceiling" : "hanging", e.theta1, e.theta2);
      }
    }
    // Negative control.
    rt::SimulatedRobotOptions ro = RobotOptions(c, 1);
    ro.gyro_bias = 0.5;
    rt::SupervisorOptions so;
    so.calibration_time = 0.0;
    const Trace t = DriveTask(c, start, ro, so);
    EXPECT_NE(t.outcome, rt::Outcome::kCompleted) << "an uncalibrated 0.5 rad/s bias should not capture";
    EXPECT_EQ(t.rungs_completed, 0);
    std::printf("[measured] uncalibrated bias, %s: %s (%s)\n", ceiling ? "ceiling" : "hanging",
                rt::OutcomeName(t.outcome), t.reason.c_str());
  }
}

// --- 4. a missed bar ---------------------------------------------------------------------------

// A run that misses the bar: outcome kMissedBar with a reason naming the bar, in a safe state
// (the last command 0 V, disabled, grippers closed), the robot still hanging on its pivot, every
// command sent finite and within the limit, and the stop within the swing's timeout: calibration
// 0.2 s + lead 0.08 s + 1.5 pi/omega + 0.5 s (+ the 0.15 s close timeout if it tried to grasp).
void ExpectMissedBar(double omega, int seeds) {
  cfg::ControllerConfig c = GetLadder().config;
  c.rungs[0].omega = omega;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(seeds); ++seed) {
    const TaskRun r = RunWithRunTask(c, rt::TaskStart::kCeiling, seed, RobotOptions(c, seed));
    const std::string what = "omega " + std::to_string(omega) + " seed " + std::to_string(seed) + ": " +
                             rt::OutcomeName(r.result.outcome) + " (" + r.result.reason + ")";
    EXPECT_EQ(r.result.outcome, rt::Outcome::kMissedBar) << what;
    EXPECT_EQ(r.result.rungs_completed, 0) << what;
    EXPECT_NE(r.result.reason.find("bar"), std::string::npos) << what;
    ASSERT_FALSE(r.commands.empty());
    ExpectSafe(r.commands.back(), what);
    CheckCommands(r.commands, c.model.limits.voltage, what);
    EXPECT_FALSE(r.fallen) << "the pivot hand must still hold: " << what;
    EXPECT_LT(r.result.duration, 0.2 + 0.08 + 1.5 * M_PI / omega + 0.5 + 0.15 + 0.01) << what;
    if (seed == 1) {
      std::printf("[measured] omega %.2f: %s after %.3f s: %s\n", omega, rt::OutcomeName(r.result.outcome),
                  r.result.duration, r.result.reason.c_str());
    }
  }
}

// ω = 4.0 rad/s for 0.6 m (designed: 3.359): the swing is fast, the gripper passes wide of the
// bar and the swing times out.
TEST(RuntimeMissedBar, FastOmegaEndsAsMissedBarSafely) { ExpectMissedBar(4.0, 3); }

// ω = 3.0 rad/s for 0.6 m (the acceptance criterion's example): the swing is slow, the gripper
// is far from the bar at the arrival time π/ω, and the elbow then folds on. The task must be
// reported as a missed bar, not only as the θ2-limit stop that follows it (see the report).
TEST(RuntimeMissedBar, SlowOmegaEndsAsMissedBarSafely) {
  // Evidence for the report: at the arrival time π/ω the true gripper is far from the bar.
  cfg::ControllerConfig c = GetLadder().config;
  c.rungs[0].omega = 3.0;
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  const std::vector<brachio::world::Point> bars = Bars(kRungs, rt::TaskStart::kCeiling);
  rt::SimulatedRobot sim(c.model.parameters, bars, rt::StartPose::kCeiling, RobotOptions(c, 1));
  const Trace t = Drive(sup, sim, sim, 1.0 / c.control_rate, 60.0);
  double swing_start = -1.0, miss_at_arrival = -1.0, stop_after_arrival = -1.0;
  for (const TickRecord& r : t.ticks) {
    if (swing_start < 0.0 && r.phase == rt::Phase::kSwing) swing_start = r.t;
    if (swing_start >= 0.0 && miss_at_arrival < 0.0 && r.t >= swing_start + M_PI / 3.0) {
      const Vector2 g = Vector2(bars[1].x, 0.0) + brachio::model::GripperPosition(c.model.parameters, r.truth.head<2>());
      miss_at_arrival = (g - Vector2(bars[2].x, 0.0)).norm();
    }
  }
  if (swing_start >= 0.0) stop_after_arrival = t.ticks.back().t - (swing_start + M_PI / 3.0);
  std::printf("[measured] omega 3.00: gripper %.3f m from the bar at pi/omega; stop %.3f s later: %s (%s); "
              "true |theta2| at the stop %.4f rad (limit %.4f)\n",
              miss_at_arrival, stop_after_arrival, rt::OutcomeName(t.outcome), t.reason.c_str(),
              std::abs(t.ticks.back().truth[1]), c.model.limits.theta2);
  EXPECT_GT(miss_at_arrival, 0.02);  // outside the capture tolerance: the bar is missed
  ExpectMissedBar(3.0, 3);
}

// --- 5. safety -----------------------------------------------------------------------------------

// The robot reports a fault from tick N (mid-swing): the command answering that very reading is
// the safe one (within one tick), and the reason names the fault.
TEST(RuntimeSafety, RobotFaultStopsWithinOneTick) {
  const cfg::ControllerConfig& c = GetLadder().config;
  const long kFaultAt = 300;  // t = 0.6 s: calibration 0.2 s + lead 0.08 s, so ~0.32 s into the swing
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, rt::TaskStart::kCeiling), rt::StartPose::kCeiling,
                         RobotOptions(c, 5));
  FaultingRobot faulty(sim, kFaultAt);
  const Trace t = Drive(sup, faulty, sim, 1.0 / c.control_rate, 60.0);
  ASSERT_GT(t.ticks.size(), static_cast<std::size_t>(kFaultAt));
  EXPECT_EQ(t.ticks[kFaultAt - 1].phase, rt::Phase::kSwing);  // the fault comes mid-swing
  EXPECT_TRUE(t.ticks[kFaultAt - 1].command.enable);
  long first_safe = -1;
  for (std::size_t i = 0; i < t.ticks.size(); ++i) {
    if (!t.ticks[i].command.enable) {
      first_safe = static_cast<long>(i);
      break;
    }
  }
  EXPECT_GE(first_safe, kFaultAt);
  EXPECT_LE(first_safe, kFaultAt + 1);
  EXPECT_EQ(t.outcome, rt::Outcome::kSafeStop);
  EXPECT_NE(t.reason.find("fault"), std::string::npos) << t.reason;
  ExpectSafe(t.ticks.back().command, "after a robot fault");
  for (std::size_t i = static_cast<std::size_t>(std::max(first_safe, 0L)); i < t.ticks.size(); ++i) {
    ExpectSafe(t.ticks[i].command, "after a robot fault");
  }
  std::printf("[measured] fault at tick %ld: safe from tick %ld (%s)\n", kFaultAt, first_safe, t.reason.c_str());
}

// The link goes stale from tick N (mid-swing): the controller keeps going on the last estimate
// for the watchdog time (0.05 s = 25 ticks at 500 Hz) and then stops safely, at most one tick
// later, with a reason that names the watchdog. It does not stop before (a single lost packet
// must not stop a swing).
TEST(RuntimeSafety, StaleDataStopsWithinTheWatchdogTime) {
  const cfg::ControllerConfig& c = GetLadder().config;
  const long kStaleFrom = 300;
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, rt::TaskStart::kCeiling), rt::StartPose::kCeiling,
                         RobotOptions(c, 5));
  StaleLinkRobot stale(sim, kStaleFrom);
  const Trace t = Drive(sup, stale, sim, 1.0 / c.control_rate, 60.0);
  ASSERT_GT(t.ticks.size(), static_cast<std::size_t>(kStaleFrom));
  EXPECT_EQ(t.ticks[kStaleFrom - 1].phase, rt::Phase::kSwing);
  long first_safe = -1;
  for (std::size_t i = 0; i < t.ticks.size(); ++i) {
    if (!t.ticks[i].command.enable) {
      first_safe = static_cast<long>(i);
      break;
    }
  }
  const long watchdog_ticks = std::lround(c.watchdog * c.control_rate);  // 25: the config's watchdog runs
  ASSERT_GE(first_safe, 0);
  const long stale_ticks = first_safe - kStaleFrom;  // stale ticks the controller ran through
  EXPECT_GE(stale_ticks, watchdog_ticks - 1) << "stopped before the watchdog time";
  EXPECT_LE(stale_ticks, watchdog_ticks + 1) << "stopped later than the watchdog time + 1 tick";
  EXPECT_EQ(t.outcome, rt::Outcome::kSafeStop);
  EXPECT_NE(t.reason.find("watchdog"), std::string::npos) << t.reason;
  ExpectSafe(t.ticks.back().command, "after stale data");
  std::printf("[measured] stale from tick %ld: safe after %ld stale ticks (%s)\n", kStaleFrom, stale_ticks,
              t.reason.c_str());
}

// The same watchdog through RunTask: packets_lost counts the stale exchanges.
TEST(RuntimeSafety, StaleDataThroughRunTaskCountsTheTicksWithoutAReading) {
  const cfg::ControllerConfig& c = GetLadder().config;
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, rt::TaskStart::kCeiling), rt::StartPose::kCeiling,
                         RobotOptions(c, 2));
  StaleLinkRobot stale(sim, 300);
  RecordingRobot rec(stale);
  const rt::RunResult r = rt::RunTask(sup, c, rec, {});
  EXPECT_EQ(r.outcome, rt::Outcome::kSafeStop);
  EXPECT_NE(r.reason.find("watchdog"), std::string::npos) << r.reason;
  // Ticks 300.. see stale readings until the stop 25-26 ticks later; each counted once, as a
  // tick that ran on the prediction.
  EXPECT_GE(r.ticks_without_reading, 24);
  EXPECT_LE(r.ticks_without_reading, 27);
  ExpectSafe(rec.commands.back(), "RunTask after stale data");
}

// Readings whose stamps jump by more than the watchdog (the robot was silent, then its readings
// came back in time to beat the controller's own watchdog) are a lost link too, on the first
// reading back: the gap is the robot's, not the arrivals'.
class ClockJumpRobot : public rt::RobotInterface {
 public:
  ClockJumpRobot(rt::RobotInterface& inner, long at, double jump) : inner_(inner), at_(at), jump_(jump) {}
  bool Exchange(const rt::Command& c, rt::SensorReading& r) noexcept override {
    const bool fresh = inner_.Exchange(c, r);
    if (n_++ >= at_) r.robot_time += jump_;
    return fresh;
  }
  bool Truth(rt::RobotTruth& t) const noexcept override { return inner_.Truth(t); }

 private:
  rt::RobotInterface& inner_;
  long at_;
  double jump_;
  long n_ = 0;
};

TEST(RuntimeSafety, AGapInTheReadingsStampsLongerThanTheWatchdogIsALostLink) {
  const cfg::ControllerConfig& c = GetLadder().config;
  for (const double jump : {0.06, 0.5}) {
    SCOPED_TRACE(jump);
    rt::SupervisorOptions so;
    so.rungs = kRungs;
    rt::Supervisor sup;
    sup.Configure(c, so);
    rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, rt::TaskStart::kCeiling), rt::StartPose::kCeiling,
                           RobotOptions(c, 2));
    constexpr long kAt = 300;
    ClockJumpRobot robot(sim, kAt, jump);
    const rt::RunResult r = rt::RunTask(sup, c, robot, {});
    ASSERT_GT(jump, c.watchdog);
    EXPECT_EQ(r.outcome, rt::Outcome::kSafeStop);
    EXPECT_NE(r.reason.find("lost link"), std::string::npos) << r.reason;
    EXPECT_EQ(r.ticks, kAt + 1) << "the stop comes on the tick of the first reading after the gap";
  }
}

// Supervisor::Interrupt mid-swing: the next command is safe and the reason is the operator's.
TEST(RuntimeSafety, InterruptStopsSafelyWithItsReason) {
  const cfg::ControllerConfig& c = GetLadder().config;
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, rt::TaskStart::kCeiling), rt::StartPose::kCeiling,
                         RobotOptions(c, 4));
  const long kAt = 320;
  const Trace t = Drive(sup, sim, sim, 1.0 / c.control_rate, 60.0, [&](long tick, double now) {
    if (tick == kAt) sup.Interrupt(now);
  });
  ASSERT_EQ(t.ticks.size(), static_cast<std::size_t>(kAt + 1));  // the interrupted tick is the last
  EXPECT_TRUE(t.ticks[kAt - 1].command.enable);
  EXPECT_EQ(t.ticks[kAt - 1].phase, rt::Phase::kSwing);
  ExpectSafe(t.ticks[kAt].command, "the tick of the interrupt");
  EXPECT_EQ(t.outcome, rt::Outcome::kSafeStop);
  EXPECT_EQ(t.reason, "interrupted by the operator");
}

// RunTask's interrupt flag (Ctrl-C) set mid-run by the robot side: the same safe stop.
TEST(RuntimeSafety, RunTaskInterruptFlagStopsSafely) {
  const cfg::ControllerConfig& c = GetLadder().config;
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, rt::TaskStart::kCeiling), rt::StartPose::kCeiling,
                         RobotOptions(c, 4));
  std::atomic<int> flag{0};
  struct Setter : rt::RobotInterface {
    rt::RobotInterface& inner;
    std::atomic<int>& flag;
    long n = 0;
    std::vector<rt::Command> commands;
    Setter(rt::RobotInterface& i, std::atomic<int>& f) : inner(i), flag(f) { commands.reserve(4096); }
    bool Exchange(const rt::Command& c, rt::SensorReading& r) noexcept override {
      commands.push_back(c);
      if (++n == 400) flag.store(-1);  // not a signal's number: an operator's stop
      return inner.Exchange(c, r);
    }
  } setter(sim, flag);
  rt::RunOptions run;
  run.interrupt = &flag;
  const rt::RunResult r = rt::RunTask(sup, c, setter, run);
  EXPECT_EQ(r.outcome, rt::Outcome::kSafeStop);
  EXPECT_EQ(r.reason, "interrupted by the operator");
  EXPECT_EQ(r.ticks, 400);  // the tick after the flag was raised is the last
  ExpectSafe(setter.commands.back(), "after the interrupt flag");
}

// The voltage limit is the config's: with a 1 V limit (the 0.6 m swing needs ~1.6 V peak) every
// command is clamped to |v| <= 1 V exactly — the clamp is active (some command is at the limit) —
// and whatever the outcome, the run ends with a safe command and never sent a NaN.
TEST(RuntimeSafety, CommandsAreClampedToTheConfigsVoltageLimit) {
  cfg::ControllerConfig c = GetLadder().config;
  c.model.limits.voltage = 1.0;
  rt::SimulatedRobotOptions ro = RobotOptions(c, 6);
  ro.voltage_limit = 10.0;  // the drive itself would accept more: the clamp must be the controller's
  const TaskRun r = RunWithRunTask(c, rt::TaskStart::kCeiling, 6, ro);
  const double peak = CheckCommands(r.commands, 1.0, "1 V limit");
  EXPECT_EQ(peak, 1.0);  // clamped, so exactly at the limit
  EXPECT_LE(r.result.peak_voltage, 1.0);
  ExpectSafe(r.commands.back(), "end of a clamped run");
  std::printf("[measured] 1 V limit: %s (%s), peak %.3f V\n", rt::OutcomeName(r.result.outcome),
              r.result.reason.c_str(), peak);
}

// A corrupt reading (the gyro reports NaN from tick N, mid-swing): the estimate is no longer
// finite, and the controller stops safely at once — no NaN command ever goes out.
TEST(RuntimeSafety, NonFiniteSensorDataStopsSafelyWithoutSendingNaN) {
  const cfg::ControllerConfig& c = GetLadder().config;
  struct NanGyro : rt::RobotInterface {
    rt::RobotInterface& inner;
    long n = 0;
    explicit NanGyro(rt::RobotInterface& i) : inner(i) {}
    bool Exchange(const rt::Command& cmd, rt::SensorReading& r) noexcept override {
      const bool ok = inner.Exchange(cmd, r);
      if (n++ >= 300) r.gyro_rate = std::nan("");
      return ok;
    }
  };
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, rt::TaskStart::kCeiling), rt::StartPose::kCeiling,
                         RobotOptions(c, 8));
  NanGyro nan_gyro(sim);
  const Trace t = Drive(sup, nan_gyro, sim, 1.0 / c.control_rate, 60.0);
  ASSERT_GT(t.ticks.size(), 300u);
  EXPECT_EQ(t.ticks[299].phase, rt::Phase::kSwing);
  EXPECT_EQ(t.ticks.size(), 301u);  // the first corrupt reading's tick is the last
  for (const TickRecord& r : t.ticks) EXPECT_TRUE(std::isfinite(r.command.voltage));
  ExpectSafe(t.ticks.back().command, "after a NaN reading");
  EXPECT_EQ(t.outcome, rt::Outcome::kSafeStop);
  EXPECT_NE(t.reason.find("not finite"), std::string::npos) << t.reason;
}

// RunOptions::max_time is a hard end: a task that cannot finish in 1 s stops safely at 1 s.
TEST(RuntimeSafety, MaxTimeIsAHardEnd) {
  const cfg::ControllerConfig& c = GetLadder().config;
  rt::SupervisorOptions so;
  so.rungs = kRungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot sim(c.model.parameters, Bars(kRungs, rt::TaskStart::kCeiling), rt::StartPose::kCeiling,
                         RobotOptions(c, 4));
  RecordingRobot rec(sim);
  rt::RunOptions run;
  run.max_time = 1.0;
  const rt::RunResult r = rt::RunTask(sup, c, rec, run);
  EXPECT_EQ(r.outcome, rt::Outcome::kSafeStop);
  EXPECT_NEAR(r.duration, 1.0, 0.0021);  // the first tick past 1 s (one 2 ms period)
  ExpectSafe(rec.commands.back(), "after max_time");
}

// Configure rejects what the task cannot run (before anything moves).
TEST(RuntimeSupervisor, ConfigureRejectsImpossibleTasks) {
  rt::Supervisor sup;
  rt::SupervisorOptions so;
  so.start = rt::TaskStart::kHanging;
  EXPECT_THROW(sup.Configure(GetLadder().config, so), brachio::InputError);  // hanging needs swing-up
  so.start = rt::TaskStart::kCeiling;
  so.rungs = -1;
  EXPECT_THROW(sup.Configure(GetLadder().config, so), brachio::InputError);
  cfg::ControllerConfig bad = GetLadder().config;
  bad.model.limits.voltage = -1.0;
  so.rungs = 3;
  EXPECT_THROW(sup.Configure(bad, so), brachio::InputError);
}

// --- 6. friction-sign deadband -------------------------------------------------------------------

struct Chatter {
  long reversals = 0;         // friction-sign changes between +1 and -1 (zeros skipped), both joints
  double variation = 0.0;     // total variation of the friction-compensation voltage, V
  long samples = 0;           // law-on ticks
  long unidentified = 0;      // ticks whose sign vector could not be identified (clamped, ...)
};

// Runs a task with the given deadband and measures the friction compensation the commands
// carried. The law is deterministic: on each law-on tick (swing, swing-up, closing) the sign
// vector s in {-1, 0, 1}^2 the supervisor used is the one for which the law's Voltage(estimate,
// s) reproduces the command (to 1e-9 V); the friction part is command - Voltage(estimate, 0).
Chatter MeasureChatter(const cfg::ControllerConfig& c, rt::TaskStart start, double deadband, std::uint64_t seed) {
  rt::SupervisorOptions so;
  so.sign_deadband = deadband;
  const Trace t = DriveTask(c, start, RobotOptions(c, seed), so);
  EXPECT_EQ(t.outcome, rt::Outcome::kCompleted) << "deadband " << deadband << ": " << t.reason;
  using brachio::control::TargetDynamics;
  using brachio::control::TargetDynamicsLaw;
  const TargetDynamicsLaw ladder(c.model.parameters, TargetDynamics::Ladder(c.rungs[0].omega));
  std::vector<TargetDynamicsLaw> swingup;
  if (c.swingup) {
    const auto& gains = std::get<cfg::SwingUpLawConfig>(*c.swingup);
    swingup.emplace_back(c.model.parameters,
                         TargetDynamics::SwingUp(gains.omega, gains.ke, gains.energy_ratio, gains.pumping));
  }
  Chatter ch;
  bool swingup_done = start == rt::TaskStart::kCeiling;
  double last_nonzero[2] = {0.0, 0.0};
  double last_friction = 0.0;
  for (const TickRecord& r : t.ticks) {
    if (r.event == rt::TaskEvent::kSwapArms) swingup_done = true;  // the swing-up's capture settled
    const bool law_on = r.phase == rt::Phase::kSwing || r.phase == rt::Phase::kSwingUp || r.phase == rt::Phase::kClosing;
    if (!law_on) continue;
    const TargetDynamicsLaw& law = swingup_done ? ladder : swingup.front();
    int matches = 0;
    Vector2 used = Vector2::Zero();
    for (int a = -1; a <= 1; ++a) {
      for (int b = -1; b <= 1; ++b) {
        if (std::abs(law.Voltage(r.estimate, Vector2(a, b)) - r.command.voltage) < 1e-9) {
          ++matches;
          used = Vector2(a, b);
        }
      }
    }
    if (matches != 1) {
      ++ch.unidentified;
      continue;
    }
    ++ch.samples;
    const double friction = r.command.voltage - law.Voltage(r.estimate, Vector2::Zero());
    ch.variation += std::abs(friction - last_friction);
    last_friction = friction;
    for (int j = 0; j < 2; ++j) {
      if (used[j] == 0.0) continue;
      if (last_nonzero[j] != 0.0 && used[j] != last_nonzero[j]) ++ch.reversals;
      last_nonzero[j] = used[j];
    }
  }
  return ch;
}

// Without a deadband, estimation noise around zero velocity — the arm still held when the law
// starts, the slow arrival at the bar, the turning points of the swing-up — flips the Coulomb
// compensation (c2/K = 0.26 V on the elbow) back and forth; with the default 0.05 rad/s deadband
// each real reversal of a joint gives one sign change. Measured over the same seeds (same noise):
// from the ceiling the deadband must cut the sign reversals at least 4-fold and the friction
// voltage's total variation by at least a third; from hanging (many genuine turning points) the
// reversals at least 1.5-fold.
TEST(RuntimeDeadband, DeadbandReducesFrictionChatter) {
  for (int k = 0; k < 2; ++k) {
    const bool ceiling = k == 0;
    const cfg::ControllerConfig& c = ceiling ? GetLadder().config : GetSwingUp().config;
    const rt::TaskStart start = ceiling ? rt::TaskStart::kCeiling : rt::TaskStart::kHanging;
    Chatter with{}, without{};
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const Chatter a = MeasureChatter(c, start, 0.0, seed);
      const Chatter b = MeasureChatter(c, start, 0.05, seed);
      without.reversals += a.reversals;
      without.variation += a.variation;
      without.samples += a.samples;
      without.unidentified += a.unidentified;
      with.reversals += b.reversals;
      with.variation += b.variation;
      with.samples += b.samples;
      with.unidentified += b.unidentified;
    }
    std::printf("[measured] %s, 3 seeds: deadband 0 -> %ld friction-sign reversals, total variation %.3f V; "
                "deadband 0.05 -> %ld, %.3f V (%ld / %ld law-on ticks, %ld / %ld unidentified)\n",
                ceiling ? "ceiling" : "hanging", without.reversals, without.variation, with.reversals, with.variation,
                without.samples, with.samples, without.unidentified, with.unidentified);
    // The measurement identifies (almost) every tick: at most one per run is ambiguous.
    EXPECT_LE(without.unidentified, 3);
    EXPECT_LE(with.unidentified, 3);
    EXPECT_GT(without.samples, 3 * 1000);
    if (ceiling) {
      EXPECT_LE(4 * with.reversals, without.reversals);
      EXPECT_LT(with.variation, (2.0 / 3.0) * without.variation);
    } else {
      EXPECT_LE(3 * with.reversals, 2 * without.reversals);
      EXPECT_LT(with.variation, without.variation);
    }
  }
}

// --- the run log's rows ------------------------------------------------------------------------

// A tick with values chosen to be exact in binary, so that their shortest decimal text is known.
struct KnownTick {
  rt::StepReport report;
  rt::Command command;
  rt::SensorReading reading;
  rt::RobotTruth truth;
  KnownTick() {
    report.phase = rt::Phase::kSwing;
    report.event = rt::TaskEvent::kLadderLawOn;
    report.estimate << 0.5, -0.25, std::numeric_limits<double>::quiet_NaN(), 2.0;
    report.gripper_distance = 0.0625;
    report.pivot_arm = 1;
    report.pivot_x = 0.6;
    report.pivot_y = 0.125;
    report.target_x = 1.2;
    report.target_y = -0.0625;
    command.voltage = -1.5;
    command.gripper_open[0] = true;
    reading.gyro_rate = 0.125;
    reading.elbow_counts = -42;
    reading.gripper_closed[1] = true;
    truth.q[0] = 1.0;
    truth.q[1] = -2.0;
    truth.q[2] = 0.75;
    truth.q[3] = 4.0;
    truth.pivot_arm = 0;
    truth.pivot_x = 0.6;
    truth.pivot_y = 0.125;
  }
};

// The header is the README's column list, in its order.
TEST(RuntimeLog, HeaderIsTheDocumentedColumnList) {
  EXPECT_EQ(rt::LogHeader(),
            "t,phase,event,voltage,open_a,open_b,gyro_rate,elbow_counts,closed_a,closed_b,fresh,"
            "theta1_est,theta2_est,theta1_dot_est,theta2_dot_est,gripper_distance,pivot_arm,pivot_x,pivot_y,target_x,"
            "target_y,theta1_true,theta2_true,theta1_dot_true,theta2_dot_true,pivot_arm_true,pivot_x_true,pivot_y_true");
  EXPECT_STREQ(rt::LogColumnName(rt::LogColumn::kFresh), "fresh");
  EXPECT_STREQ(rt::LogColumnName(rt::LogColumn::kPivotXTrue), "pivot_x_true");
  EXPECT_STREQ(rt::LogColumnName(rt::LogColumn::kTargetY), "target_y");
  EXPECT_STREQ(rt::LogColumnName(rt::LogColumn::kPivotYTrue), "pivot_y_true");
}

// A simulated robot's tick: every cell in the header's order; flags 0/1, the NaN estimate an
// empty cell, numbers in their shortest text.
TEST(RuntimeLog, RowOfASimulatedTickHasEveryCellInTheHeadersOrder) {
  const KnownTick k;
  std::string row;
  rt::AppendLogRow({0.25, k.report, k.command, k.reading, false, &k.truth}, row);
  EXPECT_EQ(row, "0.25,swing,ladder_law_on,-1.5,1,0,0.125,-42,0,1,0,0.5,-0.25,,2,0.0625,1,0.6,0.125,1.2,-0.0625,1,-2,0.75,4,0,0.6,"
                 "0.125\n");
}

// A real robot's tick: the seven truth cells are empty; the row is appended to what is there.
TEST(RuntimeLog, RowOfARealRobotsTickHasEmptyTruthCells) {
  const KnownTick k;
  std::string row = "earlier row\n";
  rt::AppendLogRow({0.002, k.report, k.command, k.reading, true, nullptr}, row);
  EXPECT_EQ(row,
            "earlier row\n0.002,swing,ladder_law_on,-1.5,1,0,0.125,-42,0,1,1,0.5,-0.25,,2,0.0625,1,0.6,0.125,1.2,-0.0625,,,,,,,\n");
}

// A row appended to a buffer with room stays in that buffer (no reallocation), as the loop needs.
TEST(RuntimeLog, RowIsAppendedInPlaceWhenTheBufferHasRoom) {
  const KnownTick k;
  std::string row;
  row.reserve(4096);
  const char* const data = row.data();
  const std::size_t capacity = row.capacity();
  for (int i = 0; i < 5; ++i) rt::AppendLogRow({0.25, k.report, k.command, k.reading, false, &k.truth}, row);
  EXPECT_EQ(row.data(), data);
  EXPECT_EQ(row.capacity(), capacity);
  EXPECT_EQ(std::count(row.begin(), row.end(), '\n'), 5);
}

}  // namespace
