// A control tick in simulation is allocation-free: Supervisor::Step (its contract in
// supervisor.h: "Step() is noexcept, bounded and allocation-free") and the simulated robot's
// Exchange (the plant integrated over the tick by sim::HeldVoltagePlant, the sensors, the
// grippers). Whole simulated tasks are stepped with the malloc guard (malloc_guard.h) armed
// around each Step and each Exchange, counted apart; construction and Configure (which may
// allocate) run unguarded. The first test proves that the guard counts in this process, so a
// zero is meaningful.

#include <gtest/gtest.h>

#include "test_designs.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/swingup.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/robot_interface.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/supervisor.h"
#include "malloc_guard.h"

namespace {

namespace cfg = brachio::config;
namespace rt = brachio::runtime;
using brachio::testing::AllocationCounter;

void* volatile g_escape = nullptr;

constexpr double kSpacing = 0.6;

double LadderOmega(const brachio::model::RobotModel& m) {
  const auto d = brachio::design::DesignLadder(brachio::design::LadderProblemFor(m, kSpacing), {});
  EXPECT_TRUE(d.report.converged()) << d.report.message;
  return d.omega;
}

cfg::ControllerConfig Config(const brachio::model::RobotModel& m, double omega) {
  cfg::ControllerConfig c;
  c.model = m;
  c.ladder = brachio::world::Ladder::Regular(kSpacing);
  c.rungs.push_back({omega, cfg::RungArm::kEither});
  c.provenance = cfg::MakeProvenance("runtime_no_allocation_test");
  return c;
}

// Drives a task; the guard is armed around Step only. Returns the allocations counted and the
// outcome; `interrupt_at` (tick) and `stale_from` (tick) exercise the safe-stop paths.
struct Guarded {
  long allocations = 0;        // in Supervisor::Step
  long robot_allocations = 0;  // in SimulatedRobot::Exchange
  long steps = 0;
  rt::Outcome outcome = rt::Outcome::kRunning;
  int rungs = 0;
};

Guarded GuardedRun(const cfg::ControllerConfig& c, rt::TaskStart start, long interrupt_at = -1, long stale_from = -1) {
  rt::SupervisorOptions so;
  so.start = start;
  so.rungs = 3;
  rt::Supervisor sup;
  sup.Configure(c, so);
  std::vector<brachio::world::Point> bars = {{0.0, 0.0}};
  for (int k = 0; k < 4; ++k) bars.push_back({bars.back().x + kSpacing, 0.0});
  rt::SimulatedRobotOptions ro;
  ro.control_period = 1.0 / c.control_rate;
  ro.seed = 11;
  rt::SimulatedRobot robot(c.model, bars,
                           start == rt::TaskStart::kCeiling ? rt::StartPose::kCeiling : rt::StartPose::kHanging, ro);
  Guarded g;
  rt::Command command;
  rt::SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  for (long tick = 0; tick < 30000; ++tick) {
    const double t = static_cast<double>(tick) / c.control_rate;
    rt::StepReport report;
    {
      AllocationCounter counter;
      if (tick == interrupt_at) sup.Interrupt(t);
      command = sup.Step(t, reading, fresh, report);
      g.allocations += counter.Stop();
    }
    ++g.steps;
    if (sup.outcome() != rt::Outcome::kRunning) break;
    rt::SensorReading next;
    {
      AllocationCounter counter;
      fresh = robot.Exchange(command, next);
      g.robot_allocations += counter.Stop();
    }
    if (stale_from >= 0 && tick + 1 >= stale_from) fresh = false;  // keep the old reading
    else reading = next;
  }
  g.outcome = sup.outcome();
  g.rungs = sup.rungs_completed();
  return g;
}

TEST(RuntimeMallocGuard, GuardCountsInThisProcess) {
  AllocationCounter counter;
  std::vector<double> v(64, 1.0);
  g_escape = v.data();
  const long n = counter.Stop();
  EXPECT_TRUE(brachio::testing::GuardInstalled());
  EXPECT_GE(n, 1);  // the vector's buffer
}

// Three rungs from the ceiling: ~2000 Steps through calibrate, release, swing, closing, settle,
// the arm swap and done, with zero allocations.
TEST(RuntimeNoAllocation, StepOverAWholeCeilingTask) {
  const auto table1 = brachio::model::LoadModel("table1");
  const cfg::ControllerConfig c = Config(table1, LadderOmega(table1));
  const Guarded g = GuardedRun(c, rt::TaskStart::kCeiling);
  EXPECT_EQ(g.outcome, rt::Outcome::kCompleted);
  EXPECT_EQ(g.rungs, 3);
  EXPECT_GT(g.steps, 1500);  // the task really ran (> 3 s at 500 Hz)
  EXPECT_EQ(g.allocations, 0);
  EXPECT_EQ(g.robot_allocations, 0);
}

// From hanging: kick and the swing-up law (several seconds of Steps), then three rungs.
TEST(RuntimeNoAllocation, StepOverAWholeSwingUpTask) {
  const cfg::ControllerConfig c = brachio::testing::PaperSwingUpConfig("swingup-tuned", "runtime_no_allocation_test");
  const Guarded g = GuardedRun(c, rt::TaskStart::kHanging);
  EXPECT_EQ(g.outcome, rt::Outcome::kCompleted);
  EXPECT_EQ(g.rungs, 3);
  EXPECT_GT(g.steps, 2000);
  EXPECT_EQ(g.allocations, 0);
  EXPECT_EQ(g.robot_allocations, 0);
}

// The safe-stop paths: an operator interrupt mid-swing, and the watchdog on stale readings.
TEST(RuntimeNoAllocation, StepOnTheSafeStopPaths) {
  const auto table1 = brachio::model::LoadModel("table1");
  const cfg::ControllerConfig c = Config(table1, LadderOmega(table1));
  const Guarded a = GuardedRun(c, rt::TaskStart::kCeiling, /*interrupt_at=*/320);
  EXPECT_EQ(a.outcome, rt::Outcome::kSafeStop);
  EXPECT_EQ(a.allocations, 0);
  const Guarded b = GuardedRun(c, rt::TaskStart::kCeiling, -1, /*stale_from=*/300);
  EXPECT_EQ(b.outcome, rt::Outcome::kSafeStop);
  EXPECT_EQ(b.allocations, 0);
  cfg::ControllerConfig off = c;
  off.rungs[0].omega = 4.0;  // a missed bar (designed 3.359 rad/s)
  const Guarded m = GuardedRun(off, rt::TaskStart::kCeiling);
  EXPECT_EQ(m.outcome, rt::Outcome::kMissedBar);
  EXPECT_EQ(m.allocations, 0);
}

// Two arms: a model whose pivots differ (Table 1 and its flip), one rung per arm; each arm swap
// changes the plant the simulated robot integrates and the law and model the supervisor uses,
// all built before the first tick.
TEST(RuntimeNoAllocation, StepOverATaskWithTwoDifferentArms) {
  const auto arms = brachio::model::LoadModel(std::string(BRACHIO_SOURCE_DIR) + "/problems/models/table1-arms.yaml");
  ASSERT_FALSE(arms.SharesOnePivotModel());
  brachio::model::RobotModel b = arms;
  b.parameters = *arms.pivot_b;
  b.pivot_b.reset();
  cfg::ControllerConfig c = Config(arms, LadderOmega(arms));
  c.rungs = {{c.rungs[0].omega, cfg::RungArm::kA}, {LadderOmega(b), cfg::RungArm::kB}};
  const Guarded g = GuardedRun(c, rt::TaskStart::kCeiling);
  EXPECT_EQ(g.outcome, rt::Outcome::kCompleted);
  EXPECT_EQ(g.rungs, 3);
  EXPECT_GT(g.steps, 1500);
  EXPECT_EQ(g.allocations, 0);
  EXPECT_EQ(g.robot_allocations, 0);
}

}  // namespace
