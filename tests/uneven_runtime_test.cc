// The runtime on the config's bars as points (world/ladder.h): an irregular ladder flown rung by
// rung through the supervisor and the simulated robot, its end refused, the simulated robot on
// bars at different heights, and plants that cannot stand on or reach the bars refused by `run`,
// `verify` and the emulator before anything moves.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/problem.h"
#include "brachio/model/dynamics.h"
#include "brachio/runtime/run.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/supervisor.h"
#include "cli_harness.h"
#include "test_designs.h"

namespace {

namespace cfg = brachio::config;
namespace rt = brachio::runtime;
namespace world = brachio::world;
using brachio::InputError;
using brachio::model::Vector2;

const std::vector<double> kIrregular = {0.55, 0.7, 0.6};

// The paper's config on the ladder of spacings 0.55, 0.7, 0.6 m (bars (0, 0), (0.55, 0),
// (1.1, 0), (1.8, 0), (2.4, 0)), each rung designed from the bar behind it for the reach
// condition by design::DesignLadderRungs (the 0.7 m rung arrives at 0.77 m/s, within the
// gripper's capture.max_speed).
const cfg::ControllerConfig& IrregularConfig() {
  static const cfg::ControllerConfig c = [] {
    cfg::ControllerConfig out = brachio::testing::PaperLadderConfig("table1", "uneven_runtime_test");
    brachio::design::LadderProblem base =
        brachio::design::LadderProblemFor(out.model, kIrregular.front(), brachio::design::LadderCondition::kReach);
    const brachio::design::LadderRungs rungs =
        brachio::design::DesignLadderRungs(base, world::Ladder::FromSpacings(kIrregular), brachio::design::LadderOptions{});
    EXPECT_TRUE(rungs.converged());
    out.ladder = world::Ladder::FromSpacings(kIrregular);
    out.rungs.clear();
    for (const auto& d : rungs.designs) out.rungs.push_back({d.omega, cfg::RungArm::kEither});
    cfg::Validate(out, "uneven_runtime_test");
    return out;
  }();
  return c;
}

rt::RunResult RunSim(const cfg::ControllerConfig& c, int rungs, std::uint64_t seed) {
  rt::SupervisorOptions so;
  so.rungs = rungs;
  rt::RunOptions run;
  run.max_time = 30.0;
  run.seed = seed;
  return rt::RunSimulatedTask(c, so, c.model, rt::SimulatedRobotOptionsFor(c, c.model, seed), run);
}

// Every rung of the irregular ladder completes through the runtime on seeds 1 to 20, each grasp
// with its measured speed, below the config's capture.max_speed (2 m/s).
TEST(UnevenRuntime, IrregularLadderCompletesAllThreeRungsOnTwentySeeds) {
  const cfg::ControllerConfig& c = IrregularConfig();
  ASSERT_EQ(c.rungs.size(), 3u);
  std::printf("[measured] rung omegas %.6f, %.6f, %.6f rad/s\n", c.rungs[0].omega, c.rungs[1].omega, c.rungs[2].omega);
  double fastest = 0.0, slowest = 1e9;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const rt::RunResult r = RunSim(c, 3, seed);
    ASSERT_EQ(r.outcome, rt::Outcome::kCompleted) << "seed " << seed << ": " << r.reason;
    EXPECT_EQ(r.rungs_completed, 3) << "seed " << seed;
    EXPECT_FALSE(r.fallen) << "seed " << seed;
    ASSERT_EQ(r.swings.size(), 3u) << "seed " << seed;
    for (const rt::SwingRecord& w : r.swings) {
      ASSERT_TRUE(std::isfinite(w.capture_speed)) << "seed " << seed;
      EXPECT_GT(w.capture_speed, 0.0) << "seed " << seed;
      EXPECT_LT(w.capture_speed, c.capture_max_speed) << "seed " << seed;
      EXPECT_TRUE(std::isfinite(w.close_speed)) << "seed " << seed;
      fastest = std::max(fastest, w.capture_speed);
      slowest = std::min(slowest, w.capture_speed);
    }
  }
  std::printf("[measured] 20 seeds x 3 rungs: capture speeds %.3f to %.3f m/s\n", slowest, fastest);
}

// The supervisor reports the pivot and the target of each swing as the ladder's bars: rung k
// pivots on bar k + 1 and aims at bar k + 2.
TEST(UnevenRuntime, ReportedPivotAndTargetAreTheLaddersBars) {
  const cfg::ControllerConfig& c = IrregularConfig();
  rt::SupervisorOptions so;
  so.rungs = 3;
  rt::Supervisor sup;
  sup.Configure(c, so);
  rt::SimulatedRobot robot(c.model.parameters, rt::TaskBars(c, so.rungs), so.start, rt::SimulatedRobotOptionsFor(c, c.model, 4));
  rt::Command command;
  rt::SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  int checked = 0;
  for (long tick = 0; tick < 20000 && sup.outcome() == rt::Outcome::kRunning; ++tick) {
    rt::StepReport report;
    command = sup.Step(static_cast<double>(tick) / c.control_rate, reading, fresh, report);
    if (report.event == rt::TaskEvent::kLadderLawOn) {
      const world::Point pivot = c.ladder.Bar(static_cast<std::size_t>(checked) + 1);
      const world::Point target = c.ladder.Bar(static_cast<std::size_t>(checked) + 2);
      EXPECT_EQ(report.pivot_x, pivot.x);
      EXPECT_EQ(report.pivot_y, pivot.y);
      EXPECT_EQ(report.target_x, target.x);
      EXPECT_EQ(report.target_y, target.y);
      ++checked;
    }
    fresh = robot.Exchange(command, reading);
  }
  EXPECT_EQ(sup.outcome(), rt::Outcome::kCompleted) << sup.reason();
  EXPECT_EQ(checked, 3);
}

// A listed ladder has as many swings as bars less two: a fourth rung is refused, naming the bars
// and the swings, and so is a rung for the arm that does not pivot in its swing.
TEST(UnevenRuntime, RungsBeyondAListedLadderAndWrongArmsAreRefused) {
  const cfg::ControllerConfig& c = IrregularConfig();
  rt::SupervisorOptions so;
  so.rungs = 4;
  rt::Supervisor sup;
  try {
    sup.Configure(c, so);
    FAIL() << "4 rungs on a 5-bar ladder were accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "rungs");
    EXPECT_NE(e.message().find("5 bars"), std::string::npos) << e.text();
    EXPECT_NE(e.message().find("3 ladder swings"), std::string::npos) << e.text();
  }
  so.rungs = 3;
  EXPECT_NO_THROW(sup.Configure(c, so));

  // From the ceiling arm A pivots in swing 1 and arm B in swing 2.
  cfg::ControllerConfig arms = c;
  arms.rungs[0].arm = cfg::RungArm::kA;
  arms.rungs[1].arm = cfg::RungArm::kB;
  EXPECT_NO_THROW(sup.Configure(arms, so));
  arms.rungs[1].arm = cfg::RungArm::kA;
  try {
    sup.Configure(arms, so);
    FAIL() << "a rung for arm A in a swing arm B pivots in was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "start");
    EXPECT_NE(e.message().find("rungs[1] is for arm A"), std::string::npos) << e.text();
  }
}

// Hanging on a listed ladder: the swing-up takes bar 1, then rung k pivots on bar k + 1; the
// ladder's swings are still its bars less two, so a fourth rung on 5 bars is refused.
TEST(UnevenRuntime, HangingStartOnAListedLadderSwingsUpToBarOneThenFliesItsRungs) {
  cfg::ControllerConfig c = brachio::testing::PaperSwingUpConfig("table1", "uneven_runtime_test");
  const double omega = c.rungs.front().omega;
  c.ladder = world::Ladder::FromBars({{0.0, 0.0}, {0.6, 0.0}, {1.2, 0.0}, {1.8, 0.0}, {2.4, 0.0}});
  c.rungs.assign(3, {omega, cfg::RungArm::kEither});
  rt::SupervisorOptions so;
  so.start = rt::TaskStart::kHanging;
  so.rungs = 4;
  rt::Supervisor sup;
  EXPECT_THROW(sup.Configure(c, so), InputError);
  so.rungs = 3;
  sup.Configure(c, so);
  rt::SimulatedRobot robot(c.model.parameters, rt::TaskBars(c, so.rungs), so.start, rt::SimulatedRobotOptionsFor(c, c.model, 2));
  rt::Command command;
  rt::SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  std::vector<double> law_pivots;
  for (long tick = 0; tick < 40000 && sup.outcome() == rt::Outcome::kRunning; ++tick) {
    rt::StepReport report;
    command = sup.Step(static_cast<double>(tick) / c.control_rate, reading, fresh, report);
    if (report.event == rt::TaskEvent::kSwingUpLawOn || report.event == rt::TaskEvent::kLadderLawOn) {
      law_pivots.push_back(report.pivot_x);
      EXPECT_NEAR(report.target_x, report.pivot_x + 0.6, 1e-12);
    }
    fresh = robot.Exchange(command, reading);
  }
  ASSERT_EQ(sup.outcome(), rt::Outcome::kCompleted) << sup.reason();
  EXPECT_EQ(sup.rungs_completed(), 3);
  ASSERT_EQ(law_pivots.size(), 4u);  // the swing-up and 3 rungs
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(law_pivots[i], c.ladder.Bar(i).x) << "swing " << i;
  // It ends on the last two bars: the pivot still on bar 3, the gripper that caught on bar 4.
  EXPECT_EQ(robot.pivot_bar(), 3);
  EXPECT_EQ(robot.held_bar(1 - robot.pivot_arm()), 4);
}

// Bars at different heights: the simulated robot in its two-bar pose holds both, its free
// gripper released and closed again takes the bar where it really is (behind a pivot 0.1 m up),
// and the grasp records the gripper's speed.
TEST(UnevenRuntime, SimulatedRobotHoldsAndRegraspsBarsAtDifferentHeights) {
  const cfg::ControllerConfig& c = brachio::testing::PaperLadderConfig("table1", "uneven_runtime_test");
  const brachio::model::Parameters& p = c.model.parameters;
  const std::vector<world::Point> bars = {{0.0, 0.0}, {0.6, 0.1}, {1.15, -0.04}};
  rt::SimulatedRobotOptions o = rt::SimulatedRobotOptionsFor(c, c.model, 7);
  rt::SimulatedRobot robot(p, bars, rt::StartPose::kCeiling, o);
  const auto expect_on_bars = [&](const char* when) {
    rt::RobotTruth truth;
    ASSERT_TRUE(robot.Truth(truth));
    EXPECT_EQ(truth.pivot_x, 0.6) << when;
    EXPECT_EQ(truth.pivot_y, 0.1) << when;
    const Vector2 free = robot.FreeGripperPosition();
    EXPECT_NEAR(free.x(), 0.0, 1e-9) << when;
    EXPECT_NEAR(free.y(), 0.0, 1e-9) << when;
    EXPECT_EQ(robot.held_bar(0), 1) << when;
    EXPECT_EQ(robot.held_bar(1), 0) << when;
  };
  expect_on_bars("at the start");
  // The pivot bar is 0.1 m up: the elbow angle is not the level ladder's.
  EXPECT_GT(std::abs(robot.state()[1] - brachio::model::LadderStartState(p, 0.6)[1]), 1e-3);

  // Open arm B's gripper until it lets go, then close it at once: it closes 30 ms later on bar 0.
  rt::Command command;
  command.enable = true;
  command.gripper_open[1] = true;
  rt::SensorReading reading;
  int ticks = 0;
  while (robot.held_bar(1) >= 0 && ticks < 200) {
    robot.Exchange(command, reading);
    ++ticks;
  }
  ASSERT_EQ(robot.held_bar(1), -1) << "the gripper never let go";
  EXPECT_GT(std::hypot(robot.FreeGripperPosition().x(), robot.FreeGripperPosition().y()), 0.0);
  command.gripper_open[1] = false;
  for (int i = 0; i < 40 && robot.held_bar(1) < 0; ++i) robot.Exchange(command, reading);
  ASSERT_FALSE(robot.fallen());
  expect_on_bars("after the grasp");
  EXPECT_EQ(robot.grasps(), 1);
  EXPECT_GT(robot.last_grasp_speed(), 0.0);
  EXPECT_LT(robot.last_grasp_speed(), 0.5);  // it fell from rest for ~30 ms
  std::printf("[measured] regrasp on the bar behind a pivot 0.1 m up: gripper speed %.4f m/s\n", robot.last_grasp_speed());
}

// The plant check: every gap of the task within the plant's reach, every two-bar pose within
// its theta2 limit; the message names the bars and the geometry.
TEST(UnevenRuntime, PlantThatCannotReachOrStandOnTheBarsIsRefused) {
  const cfg::ControllerConfig& c = IrregularConfig();
  brachio::model::RobotModel plant = c.model;
  EXPECT_NO_THROW(rt::RequirePlantFits(c, 3, plant, "--model"));
  plant.name = "short";
  plant.parameters.l1 = plant.parameters.l2 = 0.34;  // reach 0.68 m: the 0.7 m gap is too far
  try {
    rt::RequirePlantFits(c, 3, plant, "--model");
    FAIL() << "a 0.68 m reach on a 0.7 m gap was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.text(), "--model: short: bars 2 and 3, 0.7 m apart, are out of its reach (l1 + l2 = 0.68 m)");
  }
  // Two rungs stop at bar 3: the first bars that gap spans are bars 2 and 3, still in the task.
  EXPECT_THROW(rt::RequirePlantFits(c, 2, plant, "--model"), InputError);
  EXPECT_NO_THROW(rt::RequirePlantFits(c, 1, plant, "--model"));

  // On 0.55 m bars table1's two-bar pose has |theta2| = 2 acos(0.55 m / (l1 + l2)) = 1.97686 rad.
  plant = c.model;
  plant.limits.theta2 = 1.9;
  try {
    rt::RequirePlantFits(c, 3, plant, "plant");
    FAIL() << "a two-bar pose beyond the theta2 limit was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("on bars 0 and 1 (0.55 m apart) its two-bar pose has theta2 = -1.97686 rad"), std::string::npos)
        << e.text();
    EXPECT_NE(e.message().find("limit of 1.9 rad"), std::string::npos) << e.text();
  }
}

class UnevenRuntimeCli : public brachio::testing::CliTest {
 protected:
  // The paper's config with its ladder made regular at `spacing` (omega as designed for 0.6 m:
  // these runs are refused before anything moves).
  std::string RegularConfig(double spacing) {
    cfg::ControllerConfig c = brachio::testing::PaperLadderConfig("table1", "uneven_runtime_test");
    c.ladder = world::Ladder::Regular(spacing);
    const std::string path = (work_ / "ladder.yaml").string();
    cfg::SaveConfig(path, c);
    return path;
  }
};

// `run --robot sim`, `verify` and the emulator refuse AcroMonk (l1 + l2 = 0.629 m) on bars 0.72 m
// apart with the geometry, before anything moves (no log written; the emulator before it binds
// its port).
TEST_F(UnevenRuntimeCli, RunVerifyAndEmulatorRefuseAPlantOutOfReach) {
  const std::string config = RegularConfig(0.72);
  const std::string expected = "--model: acromonk: the bars 0.72 m apart are out of its reach (l1 + l2 = 0.629293 m)";
  const brachio::testing::CliResult run = Run({"run", config, "--robot", "sim", "--model", "acromonk", "--log", "run.csv"});
  brachio::testing::ExpectBadInputResult(run, {expected});
  EXPECT_EQ(WorkFiles(), std::vector<std::string>{"ladder.yaml"});
  const brachio::testing::CliResult verify =
      Run({"verify", config, "--uncertainty", std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml",
           "--model", "acromonk", "--samples", "2"});
  brachio::testing::ExpectBadInputResult(verify, {expected});
  const brachio::testing::CliResult emulator = brachio::testing::RunProgram(
      BRACHIO_EMULATOR, work_, capture_,
      {"--listen", "udp://127.0.0.1:47931", "--config", config, "--model", "acromonk", "--lockstep", "--idle-exit", "1"});
  EXPECT_EQ(emulator.exit_code, 2) << emulator;
  EXPECT_NE(emulator.err.find("error: " + expected), std::string::npos) << emulator;
}

// On the irregular ladder, `run` defaults to its three swings, completes them and reports every
// grasp's speed; `--rungs 4` is refused naming the flag.
TEST_F(UnevenRuntimeCli, RunFliesAListedLadderAndRefusesRungsBeyondIt) {
  const std::string config = (work_ / "irregular.yaml").string();
  cfg::SaveConfig(config, IrregularConfig());
  const brachio::testing::CliResult ok = Run({"run", config, "--robot", "sim", "--json"});
  ASSERT_EQ(ok.exit_code, 0) << ok;
  const nlohmann::json j = nlohmann::json::parse(ok.out);
  EXPECT_EQ(j["rungs_completed"], 3);
  ASSERT_EQ(j["grasps"].size(), 3u) << ok.out;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(j["grasps"][i]["swing"], static_cast<int>(i) + 1);
    EXPECT_GT(j["grasps"][i]["capture_speed"].get<double>(), 0.0);
    EXPECT_LT(j["grasps"][i]["capture_speed"].get<double>(), 2.0);
  }
  const brachio::testing::CliResult text = Run({"run", config, "--robot", "sim"});
  EXPECT_NE(text.out.find("grasps     speed as the gripper closed on the bar: rung 1 "), std::string::npos) << text;
  const brachio::testing::CliResult beyond = Run({"run", config, "--robot", "sim", "--rungs", "4"});
  brachio::testing::ExpectBadInputResult(beyond, {"error: --rungs: 4: the config's ladder has 5 bars, 3 ladder swings"});
}

}  // namespace
