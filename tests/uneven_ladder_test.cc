// Ladders as they are: irregular spacings and bars at other heights, designed rung by rung from
// the pose the robot has there (design::DesignLadderRungs) and flown by the runtime against the
// simulated robot (lock-step, nominal model: the plant is the design's). Each refused rung is
// checked to be physical by simulating what was refused.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/design/ladder_report.h"
#include "brachio/design/problem.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/run.h"
#include "brachio/world/ladder.h"

namespace {

namespace design = brachio::design;
namespace rt = brachio::runtime;
using brachio::world::Ladder;
using brachio::world::Point;

const brachio::model::RobotModel& Table1() {
  static const brachio::model::RobotModel m = brachio::model::LoadModel("table1");
  return m;
}

design::LadderRungs Design(const Ladder& ladder) {
  design::LadderProblem base = design::LadderProblemFor(Table1(), ladder.Gap(0), design::LadderCondition::kReach);
  return design::DesignLadderRungs(base, ladder, design::LadderOptions{});
}

// The config of the designed rungs: the ladder cut after the last bar they reach.
brachio::config::ControllerConfig ConfigOf(const design::LadderRungs& r, std::size_t rungs) {
  brachio::config::ControllerConfig c;
  c.model = Table1();
  std::vector<Point> bars(r.ladder.bars().begin(), r.ladder.bars().begin() + static_cast<long>(rungs + 2));
  c.ladder = Ladder::FromBars(bars);
  for (std::size_t i = 0; i < rungs; ++i) c.rungs.push_back({r.designs[i].omega, brachio::config::RungArm::kEither});
  c.provenance.tool = "test";
  return c;
}

rt::RunResult Fly(const brachio::config::ControllerConfig& c, int rungs, std::uint64_t seed) {
  rt::SupervisorOptions task;
  task.rungs = rungs;
  return rt::RunSimulatedTask(c, task, Table1(), rt::SimulatedRobotOptionsFor(c, Table1(), seed), rt::RunOptions{});
}

std::size_t Designed(const design::LadderRungs& r) { return r.converged() ? r.designs.size() : r.designs.size() - 1; }

// The ladder up to and including rung k, rung k flown on `omega`.
brachio::config::ControllerConfig WithRung(const design::LadderRungs& r, std::size_t k, double omega) {
  brachio::config::ControllerConfig c = ConfigOf(r, k);
  std::vector<Point> bars(r.ladder.bars().begin(), r.ladder.bars().begin() + static_cast<long>(k + 3));
  c.ladder = Ladder::FromBars(bars);
  c.rungs.push_back({omega, brachio::config::RungArm::kEither});
  return c;
}

// A refused rung is physical: flown by the runtime on the ω the scan found closest (no root at
// all) or on each root rejected for how the swing goes (it misses, or the elbow wraps), the robot
// does not take the bar. Roots rejected against the drive's limits are flown too and counted:
// the simulated drive only stops adding torque at its speed limit and can coast past it, so it
// may take a bar the design refuses (docs/conventions.md, "Bars at other heights").
int ExpectRefusalIsPhysical(const design::LadderRungs& r, const std::string& what) {
  SCOPED_TRACE(what + ": " + r.stopped);
  EXPECT_FALSE(r.stopped.empty());
  const std::size_t k = r.designs.size() - 1;
  const design::LadderDesign& refused = r.designs[k];
  int flown_beyond_limits = 0;
  if (refused.roots.empty()) {
    const rt::RunResult run = Fly(WithRung(r, k, refused.closest_omega), static_cast<int>(k + 1), 1);
    EXPECT_NE(run.outcome, rt::Outcome::kCompleted) << "the closest omega " << refused.closest_omega << " flew";
  }
  for (const design::LadderRoot& root : refused.roots) {
    const rt::RunResult run = Fly(WithRung(r, k, root.omega), static_cast<int>(k + 1), 1);
    if (root.verdict == design::RootVerdict::kBeyondLimits || root.verdict == design::RootVerdict::kFastArrival) {
      if (run.outcome == rt::Outcome::kCompleted) ++flown_beyond_limits;
      continue;
    }
    EXPECT_NE(run.outcome, rt::Outcome::kCompleted)
        << "omega " << root.omega << " (" << root.rejection << ") flew all " << k + 1 << " rungs";
  }
  return flown_beyond_limits;
}

// problems/uneven-ladder.yaml: bars 0.5–0.65 m apart, each within 0.1 m of the one before in
// height; designed from the file, then flown from the ceiling on 20 seeds, every grasp within the
// capture speed limit.
TEST(UnevenLadder, ProblemFileIsDesignedAndFlownOnTwentySeeds) {
  const design::DesignProblem p = design::LoadProblem(std::string(BRACHIO_SOURCE_DIR) + "/problems/uneven-ladder.yaml");
  const design::ProblemModels m = design::LoadModels(p);
  const design::LadderSolution s = design::SolveLadder(p, m, design::LadderOptions{});
  ASSERT_TRUE(s.converged()) << s.rungs.stopped;
  const brachio::config::ControllerConfig c = design::ToControllerConfig(p, m, s, "uneven_ladder_test");
  ASSERT_EQ(c.ladder.rungs(), 5u);
  double fastest = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const rt::RunResult run = Fly(c, 5, seed);
    EXPECT_EQ(run.outcome, rt::Outcome::kCompleted) << "seed " << seed << ": " << run.reason;
    for (const rt::SwingRecord& w : run.swings) {
      ASSERT_TRUE(std::isfinite(w.capture_speed));
      fastest = std::max(fastest, w.capture_speed);
    }
  }
  EXPECT_LE(fastest, c.capture_max_speed);
  std::printf("problems/uneven-ladder.yaml: 20 seeds, fastest grasp %.3f m/s\n", fastest);
}

// One-step changes of spacing at one height on the 0.45–0.75 m grid in 0.05 m steps: every pair
// the design accepts is flown by the runtime on 5 seeds; every pair it refuses says why, and the
// refusal is physical.
TEST(UnevenLadder, OneStepChangesOfSpacing) {
  int designed = 0, pairs = 0, flown_beyond = 0;
  double fastest = 0.0;
  for (int i = 0; i < 7; ++i) {
    for (int j = 0; j < 7; ++j) {
      const double a = 0.45 + 0.05 * i, b = 0.45 + 0.05 * j;
      const std::string what = std::to_string(a) + " then " + std::to_string(b) + " m";
      ++pairs;
      const design::LadderRungs r = Design(Ladder::FromSpacings({a, b}));
      if (!r.converged()) {
        flown_beyond += ExpectRefusalIsPhysical(r, what);
        continue;
      }
      ++designed;
      for (const auto& d : r.designs) fastest = std::max(fastest, d.arrival_speed);
      const brachio::config::ControllerConfig c = ConfigOf(r, 2);
      for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const rt::RunResult run = Fly(c, 2, seed);
        EXPECT_EQ(run.outcome, rt::Outcome::kCompleted) << what << ", seed " << seed << ": " << run.reason;
      }
    }
  }
  std::printf("one-step changes: %d of %d pairs designed and flown, fastest arrival %.3f m/s; %d refused roots "
              "(beyond the drive's limits or too fast) the simulated robot flies anyway\n",
              designed, pairs, fastest, flown_beyond);
  // Measured: 43 of 49 (the relative speed rule it replaces allowed 29).
  EXPECT_GE(designed, 40);
}

// 30 random ladders of 10 bars (seeds 1 to 30, std::mt19937): each spacing the previous one plus
// a uniform step in ±0.15 m, kept within 0.45–0.75 m; each bar's height the previous one's plus a
// uniform step in −0.1–0.1 m; Table 1. The design stops at the first bar it calls unreachable,
// with the reason (checked by flying the refused swing); the bars before it are flown by the
// runtime (3 seeds each) and the fraction flown is asserted and printed.
TEST(UnevenLadder, RandomLaddersOfTenBars) {
  int bars_reached = 0, bars_asked = 0, ladders_whole = 0, flown_beyond = 0, bars_flown = 0, bars_to_fly = 0;
  double fastest = 0.0, slowest = 1e9;
  for (unsigned seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> spacing_step(-0.15, 0.15), height_step(-0.1, 0.1);
    std::vector<Point> bars = {{0.0, 0.0}};
    double spacing = 0.6;
    bars.push_back({spacing, 0.0});
    while (bars.size() < 10) {
      spacing = std::clamp(spacing + spacing_step(rng), 0.45, 0.75);
      const Point& last = bars.back();
      bars.push_back({last.x + spacing, last.y + height_step(rng)});
    }
    const Ladder ladder = Ladder::FromBars(bars);
    const design::LadderRungs r = Design(ladder);
    const std::size_t designed = Designed(r);
    bars_asked += static_cast<int>(ladder.rungs());
    bars_reached += static_cast<int>(designed);
    if (r.converged()) ++ladders_whole;
    for (std::size_t i = 0; i < designed; ++i) {
      fastest = std::max(fastest, r.designs[i].arrival_speed);
      slowest = std::min(slowest, r.designs[i].arrival_speed);
    }
    if (!r.converged()) flown_beyond += ExpectRefusalIsPhysical(r, "ladder " + std::to_string(seed));
    if (designed == 0) continue;
    const brachio::config::ControllerConfig c = ConfigOf(r, designed);
    for (std::uint64_t s = 1; s <= 3; ++s) {
      const rt::RunResult run = Fly(c, static_cast<int>(designed), s);
      bars_flown += run.rungs_completed;
      bars_to_fly += static_cast<int>(designed);
      if (run.outcome == rt::Outcome::kCompleted) continue;
      std::printf("ladder %u (%s), seed %llu: %d of %zu designed rungs flown: %s\n", seed,
                  brachio::world::Describe(c.ladder).c_str(), static_cast<unsigned long long>(s), run.rungs_completed,
                  designed, run.reason.c_str());
    }
  }
  std::printf("random ladders: %d of %d bars reached (%.2f), %d of 30 ladders whole, design arrival speeds %.3f to %.3f "
              "m/s; %d refused roots the simulated robot flies anyway\n",
              bars_reached, bars_asked, static_cast<double>(bars_reached) / bars_asked, ladders_whole, slowest, fastest,
              flown_beyond);
  std::printf("the runtime flew %d of %d designed rungs (3 seeds each)\n", bars_flown, bars_to_fly);
  // Measured: 190 of 240 bars designed (0.79), 21 of 30 ladders whole; the runtime flies all 570
  // designed rungs. (Before the runtime compensated friction in the direction a swing breaks away
  // from rest, ladder 26 stuck from rung 3 on: 552 of 570.)
  EXPECT_GT(bars_reached, bars_asked * 7 / 10);
  EXPECT_EQ(bars_flown, bars_to_fly);
}

}  // namespace

namespace {

// The runtime's capture-speed check: the paper's ladder (capture called at ~1.1 m/s estimated)
// with capture.max_speed half that is a missed bar with the reason. The fast root the design
// refuses for 0.5 then 0.7 m (arriving at 2.6 m/s) is not flown either with the limit, nor with
// it lifted to 20 m/s (measured: the swing never brings the predicted gripper within the
// tolerance; printed).
TEST(UnevenLadder, CaptureSpeedLimitIsCheckedByTheRuntime) {
  const design::LadderRungs paper = Design(Ladder::Regular(0.6));
  ASSERT_TRUE(paper.converged());
  brachio::config::ControllerConfig c;
  c.model = Table1();
  c.provenance.tool = "test";
  c.ladder = Ladder::Regular(0.6);
  c.rungs = {{paper.designs[0].omega, brachio::config::RungArm::kEither}};
  const rt::RunResult nominal = Fly(c, 3, 1);
  ASSERT_EQ(nominal.outcome, rt::Outcome::kCompleted) << nominal.reason;
  double estimated = 0.0;
  for (const rt::SwingRecord& w : nominal.swings) estimated = std::max(estimated, w.close_speed);
  c.capture_max_speed = 0.5 * estimated;
  const rt::RunResult refused = Fly(c, 3, 1);
  EXPECT_EQ(refused.outcome, rt::Outcome::kMissedBar);
  EXPECT_NE(refused.reason.find("faster than it catches"), std::string::npos) << refused.reason;
  EXPECT_EQ(refused.rungs_completed, 0);

  const design::LadderRungs step = Design(Ladder::FromSpacings({0.5, 0.7}));
  ASSERT_FALSE(step.converged());
  const design::LadderDesign& refused_rung = step.designs.back();
  int fast_roots = 0;
  for (const design::LadderRoot& root : refused_rung.roots) {
    if (root.verdict != design::RootVerdict::kFastArrival) continue;
    ++fast_roots;
    brachio::config::ControllerConfig fast = ConfigOf(step, 1);
    std::vector<Point> bars(step.ladder.bars().begin(), step.ladder.bars().begin() + 4);
    fast.ladder = Ladder::FromBars(bars);
    fast.rungs.push_back({root.omega, brachio::config::RungArm::kEither});
    const rt::RunResult with_limit = Fly(fast, 2, 1);
    EXPECT_NE(with_limit.outcome, rt::Outcome::kCompleted) << "omega " << root.omega;
    fast.capture_max_speed = 20.0;
    const rt::RunResult lifted = Fly(fast, 2, 1);
    std::printf("fast root omega %.4f rad/s (design arrival %.3f m/s): with capture.max_speed 2 m/s %s; lifted to 20 m/s "
                "%s (%s)\n",
                root.omega, root.arrival_speed, rt::OutcomeName(with_limit.outcome), rt::OutcomeName(lifted.outcome),
                lifted.reason.c_str());
  }
  EXPECT_GE(fast_roots, 1);
}

}  // namespace
