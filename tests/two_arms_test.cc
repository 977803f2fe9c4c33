// Two arms, one robot (docs/model.md, "Two arms"): AcroMonk held by either hook, imported from its
// URDF into one model with both pivots; the ladder designed for the arm that pivots in each
// swing; the runtime flying 10 rungs with the right model each swing, beside the "flipped over"
// design (pivot A's ω for both arms) on the same robot; and for a symmetric robot, a model that
// names its second pivot the same as its first changes no number.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/design/problem.h"
#include "brachio/interop/urdf_import.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/run.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/supervisor.h"
#include "brachio/study/uncertainty.h"
#include "brachio/study/verify.h"

namespace {

namespace cfg = brachio::config;
namespace design = brachio::design;
namespace model = brachio::model;
namespace rt = brachio::runtime;

std::string Source(const std::string& relative) { return std::string(BRACHIO_SOURCE_DIR) + "/" + relative; }

brachio::interop::UrdfImport ImportBothArms() {
  brachio::interop::UrdfImportOptions o;
  o.pivot_link = "hook_1";
  o.elbow_joint = "joint_1";
  o.tip_frame = "hook_2";
  o.both_arms = true;
  return brachio::interop::ImportUrdf(Source("tests/data/acromonk/acromonk.urdf"), o);
}

// The shipped two-arm model and the problem that designs its ladder.
const model::RobotModel& Arms() {
  static const model::RobotModel m = model::LoadModel(Source("problems/models/acromonk-arms.yaml"));
  return m;
}

design::DesignProblem ArmsProblem() { return design::LoadProblem(Source("problems/acromonk-arms-ladder-0.34.yaml")); }

cfg::ControllerConfig Design(const design::DesignProblem& p) {
  const design::ProblemModels m = design::LoadModels(p);
  const design::LadderSolution s = design::SolveLadder(p, m, {});
  EXPECT_TRUE(s.converged()) << s.rungs.stopped;
  return design::ToControllerConfig(p, m, s, "two_arms_test");
}

// A task flown tick by tick, with the true closest approach of the free gripper to the bar ahead
// in each swing (from the release of the rear gripper to the grasp or the end), m: where the
// gripper closed on the bar for a rung that was taken (within the simulated robot's grab radius,
// 0.03 m), how far the swing stayed from it for one that was missed.
struct Flight {
  rt::Outcome outcome = rt::Outcome::kRunning;
  std::string reason;
  int rungs = 0;
  std::vector<double> miss;
};

Flight Fly(const cfg::ControllerConfig& c, const model::RobotModel& plant, int rungs, std::uint64_t seed) {
  rt::SupervisorOptions so;
  so.rungs = rungs;
  rt::Supervisor sup;
  sup.Configure(c, so);
  const std::vector<brachio::world::Point> bars = rt::TaskBars(c, rungs);
  rt::SimulatedRobot robot(plant, bars, so.start, rt::SimulatedRobotOptionsFor(c, plant, seed));
  Flight f;
  rt::Command command;
  rt::SensorReading reading;
  bool fresh = robot.Exchange(command, reading);
  for (long tick = 0; tick < 40000 && sup.outcome() == rt::Outcome::kRunning; ++tick) {
    rt::StepReport report;
    command = sup.Step(static_cast<double>(tick) / c.control_rate, reading, fresh, report);
    fresh = robot.Exchange(command, reading);
    const int free_arm = 1 - robot.pivot_arm();
    if (robot.fallen() || robot.held_bar(free_arm) >= 0) continue;
    const auto swing = static_cast<std::size_t>(robot.pivot_bar() - 1);
    const auto target = static_cast<std::size_t>(robot.pivot_bar() + 1);
    if (target >= bars.size()) continue;
    if (f.miss.size() <= swing) f.miss.resize(swing + 1, std::numeric_limits<double>::infinity());
    f.miss[swing] = std::min(f.miss[swing], (robot.FreeGripperPosition() - model::AsVector(bars[target])).norm());
  }
  f.outcome = sup.outcome();
  f.reason = sup.reason();
  f.rungs = sup.rungs_completed();
  return f;
}

// The robot held by hook_2 reduced from the URDF's own bodies agrees with model::Flipped of the
// robot held by hook_1 to rounding (4.4e-16 measured; 1e-12 allows for the transforms' rounding),
// and its arms differ: link 1 weighs 1.0419 kg held by hook_1, 0.631 kg held by hook_2.
TEST(TwoArms, UrdfPivotBIsTheFlippedPivotAToRounding) {
  const brachio::interop::UrdfImport r = ImportBothArms();
  ASSERT_TRUE(r.model.pivot_b.has_value());
  const model::Parameters& a = r.model.parameters;
  const model::Parameters& b = *r.model.pivot_b;
  const model::Parameters f = model::Flipped(a);
  std::printf("[measured] pivot B against Flipped(pivot A): largest relative difference %.2g (%s)\n",
              r.flipped_difference, r.flipped_difference_field.c_str());
  EXPECT_LT(r.flipped_difference, 1e-12);
  for (const model::ParameterField& field : model::kParameterFields) {
    EXPECT_NEAR(b.*field.member, f.*field.member, 1e-12 * std::max(1.0, std::abs(f.*field.member))) << field.name;
  }
  EXPECT_NEAR(r.pivot_b_link1.com_offset, -r.link2.com_offset, 1e-15);
  EXPECT_NEAR(r.pivot_b_link2.com_offset, -r.link1.com_offset, 1e-15);
  EXPECT_DOUBLE_EQ(a.m1, 1.0419);
  EXPECT_DOUBLE_EQ(b.m1, 0.631065);
  EXPECT_FALSE(r.model.SharesOnePivotModel());
  // The lengths are exchanged exactly, as the pivot pair requires.
  EXPECT_EQ(b.l1, a.l2);
  EXPECT_EQ(b.l2, a.l1);
}

// problems/models/acromonk-arms.yaml is that import: pivot A is the shipped one-pivot AcroMonk
// model, pivot B the import's, to the digits the file keeps (17 significant).
TEST(TwoArms, ShippedModelIsTheImportOfBothArms) {
  const brachio::interop::UrdfImport r = ImportBothArms();
  const model::RobotModel one = model::LoadModel(Source("problems/models/acromonk.yaml"));
  EXPECT_EQ(Arms().parameters, one.parameters);
  ASSERT_TRUE(Arms().pivot_b.has_value());
  EXPECT_EQ(*Arms().pivot_b, *r.model.pivot_b);
  EXPECT_EQ(Arms().limits, one.limits);
}

// The design carries one ω per arm, each for the model of the arm on the pivot: pivot A's is the
// one-pivot AcroMonk design's ω (the same model), pivot B's is its own (4.638993 and 4.841985 rad/s
// measured; 1e-6 rad/s is far above the design's 1e-9 tolerance and far below their 0.2 rad/s
// difference). A spacing list writes each rung with the arm that pivots in it.
TEST(TwoArms, LadderDesignHasTheOmegaOfEachPivot) {
  const cfg::ControllerConfig c = Design(ArmsProblem());
  ASSERT_EQ(c.rungs.size(), 2u);
  EXPECT_EQ(c.rungs[0].arm, cfg::RungArm::kA);
  EXPECT_EQ(c.rungs[1].arm, cfg::RungArm::kB);
  design::DesignProblem one = ArmsProblem();
  one.plant = "acromonk";
  const cfg::ControllerConfig flipped = Design(one);
  ASSERT_EQ(flipped.rungs.size(), 1u);
  EXPECT_EQ(flipped.rungs[0].arm, cfg::RungArm::kEither);
  std::printf("[measured] omega pivot A %.6f rad/s, pivot B %.6f rad/s; flipped-over design %.6f rad/s\n",
              c.rungs[0].omega, c.rungs[1].omega, flipped.rungs[0].omega);
  EXPECT_NEAR(c.rungs[0].omega, flipped.rungs[0].omega, 1e-9);
  EXPECT_NEAR(c.rungs[0].omega, 4.638993, 1e-6);
  EXPECT_NEAR(c.rungs[1].omega, 4.841985, 1e-6);
  // Each pivot's design is the one-model design of that pivot's parameters.
  design::LadderProblem b = design::LadderProblemFor(Arms(), 0.34);
  b.plant = b.controller = *Arms().pivot_b;
  const design::LadderDesign db = design::DesignLadder(b, {});
  ASSERT_TRUE(db.report.converged());
  EXPECT_NEAR(c.rungs[1].omega, db.omega, 1e-9);
  // The flipped-over swing with arm B on the pivot, as the design's simulation sees it: pivot A's
  // ω and model in the law, pivot B's robot swinging. It arrives at π/ω far from the bar.
  design::LadderProblem crossed = b;
  crossed.controller = Arms().parameters;
  crossed.condition = design::LadderCondition::kCapture;
  const brachio::design::ShootingEvaluation e =
      design::EvaluateLadderResidual(crossed, flipped.rungs[0].omega, 1e-9, 1e-9, false);
  ASSERT_TRUE(e.ok);
  std::printf("[measured] flipped-over swing on pivot B: the gripper %.4f m from the bar at pi/omega\n", e.residual);
  EXPECT_GT(e.residual, 0.1);

  design::DesignProblem listed = ArmsProblem();
  listed.spacings.form = design::Spacings::Form::kList;
  listed.spacings.values = {0.34, 0.34, 0.34, 0.34};
  const cfg::ControllerConfig l = Design(listed);
  ASSERT_EQ(l.rungs.size(), l.ladder.rungs());
  ASSERT_GE(l.rungs.size(), 3u);
  for (std::size_t k = 0; k < l.rungs.size(); ++k) {
    EXPECT_EQ(l.rungs[k].arm, k % 2 == 0 ? cfg::RungArm::kA : cfg::RungArm::kB) << "rung " << k + 1;
    EXPECT_NEAR(l.rungs[k].omega, c.rungs[k % 2].omega, 1e-6) << "rung " << k + 1;
  }
}

// The goal: the two-arm design flies 10 rungs on the two-arm robot on seeds 1 to 5, each gripper
// closing on its bar within the grab radius (0.025-0.027 m measured, as the one-pivot design's
// rung 1). The flipped-over design (pivot A's ω and model for both arms) on the same robot takes
// rung 1 (arm A, as designed) and misses rung 2, where arm B pivots, by 0.189 m (measured; its
// closest approach is asserted beyond 0.1 m, five times the capture tolerance).
TEST(TwoArms, RuntimeFliesTenRungsWithEachPivotsModelAndTheFlippedOverDesignMisses) {
  const cfg::ControllerConfig c = Design(ArmsProblem());
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Flight f = Fly(c, Arms(), 10, seed);
    ASSERT_EQ(f.outcome, rt::Outcome::kCompleted) << "seed " << seed << ": " << f.reason;
    EXPECT_EQ(f.rungs, 10);
    ASSERT_EQ(f.miss.size(), 10u);
    for (std::size_t k = 0; k < f.miss.size(); ++k) {
      EXPECT_LE(f.miss[k], rt::SimulatedRobotOptions{}.grab_radius) << "seed " << seed << " rung " << k + 1;
    }
    if (seed == 1) {
      std::printf("[measured] two-arm design, seed 1: closest approach per rung (m):");
      for (double m : f.miss) std::printf(" %.4f", m);
      std::printf("\n");
    }
  }
  design::DesignProblem one = ArmsProblem();
  one.plant = "acromonk";
  const cfg::ControllerConfig flipped = Design(one);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Flight f = Fly(flipped, Arms(), 10, seed);
    EXPECT_EQ(f.outcome, rt::Outcome::kMissedBar) << "seed " << seed << ": " << f.reason;
    EXPECT_EQ(f.rungs, 1) << "seed " << seed;
    ASSERT_GE(f.miss.size(), 2u);
    EXPECT_LE(f.miss[0], rt::SimulatedRobotOptions{}.grab_radius);
    EXPECT_GT(f.miss[1], 0.1);
    std::printf("[measured] flipped-over design, seed %d: rung 1 closest %.4f m, rung 2 closest %.4f m (%s)\n",
                static_cast<int>(seed), f.miss[0], f.miss[1], f.reason.c_str());
  }
}

// `verify` flies each sample's two pivots: the drawn robot held by arm B is model::Flipped of the
// drawn arm-A parameters (one body). The flipped-over config, which the one-pivot verification
// would pass, fails every sample on the rung arm B pivots; the two-arm design completes the
// samples whose arm A is not much heavier than nominal (measured, 40 samples of the paper's
// uncertainty, masses +-5 %: 20 of 40, every failure with m1 above +1.4 % and on rung 2: the
// swings arm B pivots, with the heavier arm A free, are the sensitive ones).
TEST(TwoArms, VerifyDrawsBothPivotsOfOneRobot) {
  const brachio::study::Uncertainty u = brachio::study::LoadUncertainty(Source("problems/uncertainty-paper.yaml"));
  brachio::study::VerifyOptions o;
  o.samples = 40;
  o.threads = 2;
  o.rungs = 3;
  const brachio::study::Sample s = brachio::study::DrawSample(u, 3, Arms().parameters, rt::SimulatedRobotOptions{}, nullptr,
                                                             &*Arms().pivot_b);
  const model::Parameters expected = model::Flipped(s.plant);
  EXPECT_NEAR(s.plant_b.m1, expected.m1, 1e-12);
  EXPECT_NEAR(s.plant_b.m2, expected.m2, 1e-12);
  EXPECT_NE(s.plant_b.m2, Arms().pivot_b->m2);  // arm A's drawn mass moved pivot B's link 2

  const brachio::study::VerifyResult arms = brachio::study::Verify(Design(ArmsProblem()), Arms(), u, o);
  design::DesignProblem one = ArmsProblem();
  one.plant = "acromonk";
  const brachio::study::VerifyResult flipped = brachio::study::Verify(Design(one), Arms(), u, o);
  std::printf("[measured] verify on the two-arm robot: two-arm design %ld of %ld, flipped-over design %ld of %ld\n",
              arms.successes, arms.samples, flipped.successes, flipped.samples);
  EXPECT_EQ(flipped.successes, 0);
  EXPECT_GE(arms.successes, 12);
}

// From hanging: the swing-up hangs from arm A and cancels pivot A's model; the first ladder swing
// after it has arm B on the pivot. The two-arm swing-up config carries both arms' rungs and flies
// the swing-up and 10 rungs; the one-pivot AcroMonk swing-up config on the two-arm robot catches
// the swing-up's bar (arm A, as designed) and misses the first ladder rung (arm B).
TEST(TwoArms, SwingUpConfigCarriesBothArmsAndFliesTenRungsFromHanging) {
  const auto solve = [](design::DesignProblem p) {
    p = design::ForConfig(p);
    const design::ProblemModels m = design::LoadModels(p);
    const design::SwingUpSolution s = design::SolveSwingUp(p, m);
    EXPECT_TRUE(s.converged()) << s.design.report.message;
    return design::ToControllerConfig(p, m, s, "two_arms_test");
  };
  const cfg::ControllerConfig c = solve(design::LoadProblem(Source("problems/acromonk-arms-swingup-0.34.yaml")));
  ASSERT_EQ(c.rungs.size(), 2u);
  EXPECT_EQ(c.rungs[0].arm, cfg::RungArm::kA);
  EXPECT_EQ(c.rungs[1].arm, cfg::RungArm::kB);
  EXPECT_NEAR(c.rungs[0].omega, 4.638993, 1e-6);
  EXPECT_NEAR(c.rungs[1].omega, 4.841985, 1e-6);
  ASSERT_TRUE(c.swingup.has_value());
  const cfg::ControllerConfig one = solve(design::LoadProblem(Source("problems/acromonk-swingup-0.34.yaml")));
  ASSERT_EQ(one.rungs.size(), 1u);
  rt::SupervisorOptions so;
  so.start = rt::TaskStart::kHanging;
  so.rungs = 10;
  rt::RunOptions run;
  run.max_time = 60.0;
  const rt::RunResult r = rt::RunSimulatedTask(c, so, Arms(), rt::SimulatedRobotOptionsFor(c, Arms(), 1), run);
  EXPECT_EQ(r.outcome, rt::Outcome::kCompleted) << r.reason;
  EXPECT_EQ(r.rungs_completed, 10);
  const rt::RunResult f = rt::RunSimulatedTask(one, so, Arms(), rt::SimulatedRobotOptionsFor(one, Arms(), 1), run);
  EXPECT_EQ(f.outcome, rt::Outcome::kMissedBar) << f.reason;
  EXPECT_EQ(f.rungs_completed, 0);
  std::printf("[measured] from hanging: two-arm config %s, %d rungs; one-pivot config %s, %d rungs (%s)\n",
              rt::OutcomeName(r.outcome), r.rungs_completed, rt::OutcomeName(f.outcome), f.rungs_completed,
              f.reason.c_str());
}

// A symmetric robot: a model whose pivot_b is its parameters flies bit for bit as the model
// without one (the simulated robot shares one plant, the supervisor the same laws), and designs
// the one rung for either arm.
TEST(TwoArms, ASecondPivotEqualToTheFirstChangesNoNumber) {
  design::DesignProblem p = ArmsProblem();
  p.plant = "table1";
  p.spacings.values = {0.6};
  const cfg::ControllerConfig c = Design(p);
  ASSERT_EQ(c.rungs.size(), 1u);
  EXPECT_EQ(c.rungs[0].arm, cfg::RungArm::kEither);
  cfg::ControllerConfig twin = c;
  twin.model.pivot_b = twin.model.parameters;
  const Flight a = Fly(c, c.model, 4, 3);
  const Flight b = Fly(twin, twin.model, 4, 3);
  ASSERT_EQ(a.outcome, rt::Outcome::kCompleted) << a.reason;
  EXPECT_EQ(b.outcome, a.outcome);
  ASSERT_EQ(a.miss.size(), b.miss.size());
  for (std::size_t k = 0; k < a.miss.size(); ++k) EXPECT_EQ(a.miss[k], b.miss[k]) << "rung " << k + 1;
  rt::SupervisorOptions so;
  so.rungs = 4;
  rt::RunOptions run;
  const rt::RunResult ra = rt::RunSimulatedTask(c, so, c.model, rt::SimulatedRobotOptionsFor(c, c.model, 3), run);
  const rt::RunResult rb =
      rt::RunSimulatedTask(twin, so, twin.model, rt::SimulatedRobotOptionsFor(twin, twin.model, 3), run);
  EXPECT_EQ(ra.ticks, rb.ticks);
  EXPECT_EQ(ra.peak_voltage, rb.peak_voltage);
  ASSERT_EQ(ra.swings.size(), rb.swings.size());
  for (std::size_t k = 0; k < ra.swings.size(); ++k) EXPECT_EQ(ra.swings[k].capture_speed, rb.swings[k].capture_speed);
}

// problems/models/table1-arms.yaml is Table 1 with Flipped(Table 1) as its pivot B, to the
// rounding of the file's decimals (0.5 - 0.333 is not 0.167 in binary: 1e-15).
TEST(TwoArms, TableOneArmsIsTableOneAndItsFlip) {
  const model::RobotModel arms = model::LoadModel(Source("problems/models/table1-arms.yaml"));
  const model::RobotModel table1 = model::LoadModel("table1");
  EXPECT_EQ(arms.parameters, table1.parameters);
  EXPECT_EQ(arms.limits, table1.limits);
  ASSERT_TRUE(arms.pivot_b.has_value());
  const model::Parameters f = model::Flipped(table1.parameters);
  for (const model::ParameterField& field : model::kParameterFields) {
    EXPECT_NEAR((*arms.pivot_b).*field.member, f.*field.member, 1e-15) << field.name;
  }
}

// The pivot of each swing the design assumes is the runtime's: from the ceiling, arm A first.
TEST(TwoArms, DesignAndRuntimeAgreeOnWhichArmPivots) {
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(design::RungPivotArm(k), rt::PivotArmOf(rt::TaskStart::kCeiling, k)) << "swing " << k;
  }
}

}  // namespace
