// The uncertainty file's `ladder` section (study/uncertainty.h): bar displacements read and
// checked, drawn with their moments per bar and for the whole ladder, seeded by (seed, i, bar)
// alone, and flown by `verify` (the simulated robot on the displaced bars, the controller on the
// config's), a draw that cannot be flown failing with its reason.

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/model/model_io.h"
#include "brachio/study/uncertainty.h"
#include "brachio/study/verify.h"
#include "test_designs.h"

namespace {

using brachio::InputError;
using brachio::runtime::TaskStart;
using brachio::study::DrawSample;
using brachio::study::ParseUncertainty;
using brachio::study::PerturbBars;
using brachio::study::Uncertainty;
using brachio::world::Point;

const std::string kLadderFile = std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-ladder.yaml";

const brachio::model::Parameters& Table1() {
  static const brachio::model::Parameters p = brachio::model::LoadModel("table1").parameters;
  return p;
}

// Bars 0.6 m apart at one height, bar 0 first.
std::vector<Point> Regular(std::size_t count) {
  std::vector<Point> bars;
  for (std::size_t i = 0; i < count; ++i) bars.push_back({0.6 * static_cast<double>(i), 0.0});
  return bars;
}

// Sample i's bars for a file.
std::vector<Point> Bars(const Uncertainty& u, std::uint64_t i, std::size_t count, TaskStart start = TaskStart::kCeiling) {
  return PerturbBars(DrawSample(u, i, Table1(), {}, nullptr), Regular(count), start);
}

struct Moments {
  double mean = 0.0, sd = 0.0, min = 0.0, max = 0.0;
};
Moments MomentsOf(const std::vector<double>& v) {
  Moments m;
  m.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - m.mean) * (x - m.mean);
  m.sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
  m.min = *std::min_element(v.begin(), v.end());
  m.max = *std::max_element(v.begin(), v.end());
  return m;
}

TEST(LadderUncertainty, ShippedFileReadsItsEntries) {
  const Uncertainty u = brachio::study::LoadUncertainty(kLadderFile);
  EXPECT_EQ(u.quantities.size(), 3u);  // the paper's m1, m2 and c2
  ASSERT_TRUE(u.ladder.each.x && u.ladder.each.y);
  EXPECT_EQ(u.ladder.each.x->distribution, brachio::study::Distribution::kUniform);
  EXPECT_FALSE(u.ladder.each.x->relative);
  EXPECT_DOUBLE_EQ(u.ladder.each.x->spread, 0.005);
  EXPECT_EQ(u.ladder.each.y->distribution, brachio::study::Distribution::kRange);
  EXPECT_DOUBLE_EQ(u.ladder.each.y->from, -0.01);
  EXPECT_DOUBLE_EQ(u.ladder.each.y->to, 0.01);
  EXPECT_TRUE(u.ladder.whole.empty());

  const Uncertainty named = ParseUncertainty(
      "uncertainty: t\nladder:\n  whole: {y: {distribution: normal, absolute: 1 cm}}\n"
      "  bars:\n    3: {x: {fixed: -2 cm}}\n    5: {y: {distribution: uniform, absolute: 3 mm}}\n",
      "u.yaml");
  ASSERT_TRUE(named.ladder.whole.y);
  EXPECT_FALSE(named.ladder.whole.x);
  EXPECT_DOUBLE_EQ(named.ladder.whole.y->spread, 0.01);
  ASSERT_EQ(named.ladder.bars.size(), 2u);
  ASSERT_TRUE(named.ladder.bars.at(3).x);
  EXPECT_DOUBLE_EQ(named.ladder.bars.at(3).x->value, -0.02);
  EXPECT_TRUE(named.ladder.bars.at(5).y && !named.ladder.bars.at(5).x);
  // A fixed displacement of a named bar moves it, and only it.
  const std::vector<Point> bars = PerturbBars(DrawSample(named, 4, Table1(), {}, nullptr), Regular(5), TaskStart::kCeiling);
  const brachio::study::Sample drawn = DrawSample(named, 4, Table1(), {}, nullptr);
  const double shift = drawn.ladder_shift.y;
  EXPECT_NE(shift, 0.0);
  EXPECT_EQ(drawn.values, std::vector<double>{shift});  // the whole ladder's draw, as the samples CSV has it
  EXPECT_EQ(brachio::study::DrawnNames(named), std::vector<std::string>{"ladder.whole.y"});
  EXPECT_DOUBLE_EQ(bars[3].x, 1.8 - 0.02);
  EXPECT_DOUBLE_EQ(bars[2].x, 1.2);
  for (std::size_t j = 2; j < 5; ++j) EXPECT_DOUBLE_EQ(bars[j].y, shift);
}

TEST(LadderUncertainty, BadEntriesNameTheField) {
  const std::string head = "uncertainty: t\nladder:\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"  each: {x: {distribution: normal, relative: 5 %}}\n", "ladder.each.x.relative"},
      {"  each: {x: {distribution: lognormal, absolute: 5 mm}}\n", "ladder.each.x.distribution"},
      {"  each: {x: {distribution: normal, absolute: 5 kg}}\n", "ladder.each.x.absolute"},
      {"  each: {x: {distribution: normal, absolute: -5 mm}}\n", "ladder.each.x.absolute"},
      {"  each: {x: {distribution: normal}}\n", "ladder.each.x"},
      {"  each: {x: {distribution: uniform, from: 1 cm, to: -1 cm}}\n", "ladder.each.x"},
      {"  each: {y: {distribution: uniform, from: -2 m, to: 1 cm}}\n", "ladder.each.y.from"},
      {"  each: {y: {distribution: normal, from: -1 cm, to: 1 cm}}\n", "ladder.each.y"},
      {"  each: {z: {fixed: 1 cm}}\n", "ladder.each.z"},
      {"  each: {x: {fixed: nan m}}\n", "ladder.each.x.fixed"},
      {"  each: [1, 2]\n", "ladder.each"},
      {"  whole: {y: {distribution: gamma, absolute: 1 cm}}\n", "ladder.whole.y.distribution"},
      {"  tilt: {y: {fixed: 1 cm}}\n", "ladder.tilt"},
      {"  bars:\n    0: {y: {fixed: 1 cm}}\n", "ladder.bars.0"},
      {"  bars:\n    two: {y: {fixed: 1 cm}}\n", "ladder.bars.two"},
      {"  bars:\n    3: {y: {fixed: 1 kg}}\n", "ladder.bars.3.y.fixed"},
      {"  bars: [3]\n", "ladder.bars"},
      {"  {}\n", "ladder"},
  };
  for (const auto& [tail, field] : cases) {
    try {
      ParseUncertainty(head + tail, "u.yaml");
      ADD_FAILURE() << "accepted:\n" << tail;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what() << "\n" << tail;
    }
  }
}

// 2000 samples: a normal 5 mm in x and a uniform ±1 cm in y for every bar; the sample standard
// deviations within 5 % of 5 mm and of 0.02/√12 m (their standard errors are about 1.6 % and
// 1.3 %), the means within 4 standard errors of 0, the uniform inside its range, two bars'
// displacements uncorrelated (|r| < 0.1, 4.5 standard errors); the start bars exactly where
// they were: bars 0 and 1 from the ceiling, bar 0 hanging (where bar 1 moves).
TEST(LadderUncertainty, DrawsHaveTheirMomentsAndTheStartBarsStay) {
  const Uncertainty u = ParseUncertainty(
      "uncertainty: t\nseed: 11\nladder:\n  each:\n    x: {distribution: normal, absolute: 5 mm}\n"
      "    y: {distribution: uniform, from: -1 cm, to: 1 cm}\n",
      "u.yaml");
  const int n = 2000;
  std::vector<double> dx2, dy2, dx3, hanging_dx1;
  for (int i = 0; i < n; ++i) {
    const std::vector<Point> b = Bars(u, static_cast<std::uint64_t>(i), 5);
    ASSERT_EQ(b.size(), 5u);
    EXPECT_EQ(b[0], (Point{0.0, 0.0}));
    EXPECT_EQ(b[1], (Point{0.6, 0.0}));
    dx2.push_back(b[2].x - 1.2);
    dy2.push_back(b[2].y);
    dx3.push_back(b[3].x - 1.8);
    const std::vector<Point> h = Bars(u, static_cast<std::uint64_t>(i), 3, TaskStart::kHanging);
    EXPECT_EQ(h[0], (Point{0.0, 0.0}));
    hanging_dx1.push_back(h[1].x - 0.6);
  }
  const Moments x = MomentsOf(dx2), y = MomentsOf(dy2), h = MomentsOf(hanging_dx1);
  EXPECT_NEAR(x.sd, 0.005, 0.05 * 0.005);
  EXPECT_NEAR(x.mean, 0.0, 4.0 * 0.005 / std::sqrt(n));
  const double uniform_sd = 0.02 / std::sqrt(12.0);
  EXPECT_NEAR(y.sd, uniform_sd, 0.05 * uniform_sd);
  EXPECT_NEAR(y.mean, 0.0, 4.0 * uniform_sd / std::sqrt(n));
  EXPECT_GE(y.min, -0.01);
  EXPECT_LE(y.max, 0.01);
  EXPECT_LT(y.min, -0.0099);  // the range is covered
  EXPECT_GT(y.max, 0.0099);
  EXPECT_NEAR(h.sd, 0.005, 0.05 * 0.005);
  double sxy = 0.0;
  const Moments x3 = MomentsOf(dx3);
  for (int i = 0; i < n; ++i) sxy += (dx2[i] - x.mean) * (dx3[i] - x3.mean);
  EXPECT_LT(std::abs(sxy / (n - 1) / (x.sd * x3.sd)), 0.1);
}

// The whole ladder: one draw per sample shifting every moving bar alike; its moments over 2000
// samples as above.
TEST(LadderUncertainty, WholeLadderShiftsEveryMovingBarAlike) {
  const Uncertainty u = ParseUncertainty(
      "uncertainty: t\nseed: 2\nladder:\n  whole: {x: {distribution: normal, absolute: 5 mm}, y: {fixed: 3 cm}}\n", "u.yaml");
  std::vector<double> dx;
  for (int i = 0; i < 2000; ++i) {
    const std::vector<Point> b = Bars(u, static_cast<std::uint64_t>(i), 6);
    EXPECT_EQ(b[1], (Point{0.6, 0.0}));
    for (std::size_t j = 2; j < b.size(); ++j) {
      EXPECT_NEAR(b[j].x - 0.6 * static_cast<double>(j), b[2].x - 1.2, 1e-12);
      EXPECT_DOUBLE_EQ(b[j].y, 0.03);
    }
    dx.push_back(b[2].x - 1.2);
  }
  EXPECT_NEAR(MomentsOf(dx).sd, 0.005, 0.05 * 0.005);
}

// Sample i's bars depend on (seed, i, bar) alone: drawn twice, for a longer task, or with another
// entry added, bar j is displaced the same; another seed draws other bars; the plant's draws are
// those of the file without the ladder.
TEST(LadderUncertainty, DrawsAreSeededBySampleAndBarAlone) {
  const std::string plant = "uncertainty: t\nseed: 7\nplant:\n  m1: {distribution: normal, relative: 5 %}\n";
  const std::string ladder = "ladder:\n  each: {x: {distribution: normal, absolute: 5 mm}}\n";
  const Uncertainty u = ParseUncertainty(plant + ladder, "u.yaml");
  const Uncertainty more = ParseUncertainty(plant + ladder + "  bars:\n    3: {y: {distribution: normal, absolute: 1 cm}}\n", "u.yaml");
  const Uncertainty other = ParseUncertainty("uncertainty: t\nseed: 8\n" + ladder, "u.yaml");
  const Uncertainty without = ParseUncertainty(plant, "u.yaml");
  for (std::uint64_t i : {0u, 1u, 17u, 999u}) {
    const std::vector<Point> a = Bars(u, i, 6), b = Bars(u, i, 6), longer = Bars(u, i, 12), named = Bars(more, i, 6);
    EXPECT_EQ(a, b);
    for (std::size_t j = 0; j < a.size(); ++j) {
      EXPECT_EQ(longer[j], a[j]) << "sample " << i << ", bar " << j;
      EXPECT_EQ(named[j].x, a[j].x) << "sample " << i << ", bar " << j;
    }
    EXPECT_NE(named[3].y, 0.0);
    EXPECT_NE(Bars(other, i, 6)[2].x, a[2].x);
    EXPECT_EQ(DrawSample(u, i, Table1(), {}, nullptr).values, DrawSample(without, i, Table1(), {}, nullptr).values);
  }
}

// Drawn bars that cannot be flown are named: out of order, at one point, out of reach.
TEST(LadderUncertainty, DrawnLadderProblems) {
  using brachio::study::DrawnLadderProblem;
  EXPECT_EQ(DrawnLadderProblem(Regular(5), 1.0), "");
  EXPECT_NE(DrawnLadderProblem({{0, 0}, {0.6, 0}, {0.5, 0}}, 1.0).find("out of order"), std::string::npos);
  EXPECT_NE(DrawnLadderProblem({{0, 0}, {0.6, 0}, {0.6004, 0}}, 1.0).find("one point"), std::string::npos);
  EXPECT_NE(DrawnLadderProblem({{0, 0}, {0.6, 0}, {1.7, 0}}, 1.0).find("out of reach"), std::string::npos);
  EXPECT_NE(DrawnLadderProblem({{0, 0}, {0.6, 0}, {std::nan(""), 0}}, 1.0).find("out of order"), std::string::npos);
}

// --- verify on the paper's 0.6 m ladder config -----------------------------------------------------

// Every count adds up: the successes and the failures by reason are the samples taken.
void ExpectConsistent(const brachio::study::VerifyResult& r, long samples) {
  EXPECT_EQ(r.samples, samples);
  EXPECT_GE(r.success_probability, 0.0);
  EXPECT_LE(r.success_probability, 1.0);
  long failed = 0;
  for (const auto& [reason, count] : r.failures) {
    EXPECT_FALSE(reason.empty());
    EXPECT_GT(count, 0);
    failed += count;
  }
  EXPECT_EQ(r.successes + failed, samples);
  EXPECT_DOUBLE_EQ(r.success_probability, static_cast<double>(r.successes) / static_cast<double>(samples));
  EXPECT_LE(r.interval.low, r.success_probability);
  EXPECT_GE(r.interval.high, r.success_probability);
}

// Bar heights drawn normal 1 cm: a success probability, counts consistent. Bars drawn normal
// 1 cm in x and y: some samples fail (about one in five over 400), and the figures are the same
// on 1 and 2 threads. A zero displacement gives the nominal verification's figures exactly.
TEST(LadderUncertaintyVerify, PaperLadderWithBarHeightsDrawn) {
  const auto config = brachio::testing::PaperLadderConfig("table1", "ladder_uncertainty_test");
  const auto plant = config.model.parameters;
  brachio::study::VerifyOptions o;
  o.samples = 24;
  const Uncertainty heights =
      ParseUncertainty("uncertainty: t\nseed: 3\nladder:\n  each: {y: {distribution: normal, absolute: 1 cm}}\n", "u");
  ExpectConsistent(brachio::study::Verify(config, plant, heights, o), 24);
  const Uncertainty both = ParseUncertainty(
      "uncertainty: t\nseed: 3\nladder:\n  each: {x: {distribution: normal, absolute: 1 cm}, y: {distribution: normal, absolute: 1 cm}}\n",
      "u");
  const auto one = brachio::study::Verify(config, plant, both, o);
  ExpectConsistent(one, 24);
  EXPECT_GT(one.successes, 0);
  EXPECT_LT(one.successes, 24);
  o.threads = 2;
  const auto two = brachio::study::Verify(config, plant, both, o);
  ExpectConsistent(two, 24);
  EXPECT_EQ(one.successes, two.successes);
  EXPECT_EQ(one.failures, two.failures);
  EXPECT_EQ(one.worst_miss, two.worst_miss);
  EXPECT_EQ(one.peak_voltage.p95, two.peak_voltage.p95);
  EXPECT_EQ(one.peak_elbow_speed.max, two.peak_elbow_speed.max);

  o.threads = 1;
  const Uncertainty zero = ParseUncertainty(
      "uncertainty: t\nplant:\n  c2: {distribution: uniform, relative: 0 %}\nladder:\n  each: {x: {fixed: 0 m}, y: {fixed: 0 m}}\n"
      "  whole: {y: {distribution: normal, absolute: 0 m}}\n",
      "u");
  const Uncertainty nominal = ParseUncertainty("uncertainty: t\nplant:\n  c2: {distribution: uniform, relative: 0 %}\n", "u");
  const auto z = brachio::study::Verify(config, plant, zero, o);
  const auto n = brachio::study::Verify(config, plant, nominal, o);
  ExpectConsistent(z, 24);
  EXPECT_EQ(n.successes, 24);
  EXPECT_EQ(z.successes, n.successes);
  EXPECT_EQ(z.failures, n.failures);
  EXPECT_EQ(z.peak_voltage.p95, n.peak_voltage.p95);
  EXPECT_EQ(z.peak_elbow_speed.max, n.peak_elbow_speed.max);
}

// A bar displaced beyond the capture tolerance (2 cm) is missed; bars drawn out of order or out
// of reach fail every sample with that reason, unrun, and the counts add up.
TEST(LadderUncertaintyVerify, DisplacedBarsAreMissedOrRefusedWithTheReason) {
  const auto config = brachio::testing::PaperLadderConfig("table1", "ladder_uncertainty_test");
  const auto plant = config.model.parameters;
  brachio::study::VerifyOptions o;
  o.samples = 4;
  const auto verify = [&](const std::string& ladder) {
    return brachio::study::Verify(config, plant, ParseUncertainty("uncertainty: t\nladder:\n" + ladder, "u"), o);
  };
  const auto far = verify("  bars:\n    2: {x: {fixed: 8 cm}}\n");
  ExpectConsistent(far, 4);
  EXPECT_EQ(far.successes, 0);
  EXPECT_GT(far.worst_miss, 0.02);

  const auto reach = verify("  whole: {x: {fixed: 60 cm}}\n");  // the first gap 1.2 m, beyond l1 + l2
  ExpectConsistent(reach, 4);
  ASSERT_EQ(reach.failures.size(), 1u);
  EXPECT_NE(reach.failures.begin()->first.find("out of reach"), std::string::npos);

  const auto order = verify("  bars:\n    3: {x: {fixed: -70 cm}}\n");  // bar 3 behind bar 2
  ExpectConsistent(order, 4);
  ASSERT_EQ(order.failures.size(), 1u);
  EXPECT_NE(order.failures.begin()->first.find("out of order"), std::string::npos);
  EXPECT_EQ(order.failures.begin()->second, 4);
}

}  // namespace
