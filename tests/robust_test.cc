// Uncertainty files, seeded sampling, verification through the runtime stack and the robust
// ladder design (study/uncertainty.h, verify.h, robust.h), and `brachio verify` end to end.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/model/model_io.h"
#include "brachio/study/robust.h"
#include "brachio/study/uncertainty.h"
#include "brachio/study/verify.h"
#include "cli_harness.h"
#include "test_designs.h"

namespace {

using brachio::InputError;
using brachio::study::DrawSample;
using brachio::study::ParseUncertainty;
using brachio::study::Uncertainty;

const std::string kPaperFile = std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml";

brachio::model::Parameters Table1() { return brachio::model::LoadModel("table1").parameters; }

TEST(Uncertainty, ShippedFileIsThePapersRetuning) {
  const Uncertainty u = brachio::study::LoadUncertainty(kPaperFile);
  ASSERT_EQ(u.quantities.size(), 3u);
  EXPECT_EQ(u.quantities[0].name, "m1");
  EXPECT_EQ(u.quantities[2].name, "c2");
  EXPECT_DOUBLE_EQ(u.quantities[0].spread, 0.05);
  EXPECT_DOUBLE_EQ(u.quantities[2].spread, 0.30);
  EXPECT_EQ(u.sha256.size(), 64u);
}

// Sample i depends on (seed, i) alone: drawn in any order, the same; uniform ±5 % stays inside
// ±5 %; the other parameters stay nominal; the robot's seed differs per sample.
TEST(Uncertainty, SampleIDependsOnTheSeedAndIOnly) {
  const Uncertainty u = brachio::study::LoadUncertainty(kPaperFile);
  const auto p = Table1();
  const brachio::runtime::SimulatedRobotOptions robot;
  const auto a = DrawSample(u, 7, p, robot, nullptr);
  for (int i = 0; i < 50; ++i) DrawSample(u, static_cast<std::uint64_t>(i), p, robot, nullptr);
  const auto b = DrawSample(u, 7, p, robot, nullptr);
  EXPECT_EQ(a.values, b.values);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_NE(DrawSample(u, 8, p, robot, nullptr).seed, a.seed);
  for (int i = 0; i < 2000; ++i) {
    const auto s = DrawSample(u, static_cast<std::uint64_t>(i), p, robot, nullptr);
    ASSERT_LE(std::abs(s.plant.m1 / p.m1 - 1.0), 0.05 + 1e-15);
    ASSERT_LE(std::abs(s.plant.c2 / p.c2 - 1.0), 0.30 + 1e-15);
    ASSERT_EQ(s.plant.I1, p.I1);
    ASSERT_EQ(s.plant.c1, p.c1);
    ASSERT_EQ(s.robot.seed, s.seed);
  }
}

// The distributions have the moments they claim (20,000 draws: 4 standard errors).
TEST(Uncertainty, DistributionsHaveTheirMoments) {
  const Uncertainty u = ParseUncertainty(
      "uncertainty: t\nseed: 3\nplant:\n  m1: {distribution: normal, relative: 10 %}\n"
      "  m2: {distribution: uniform, absolute: 0.2 kg}\n  K: {distribution: lognormal, relative: 20 %}\n"
      "robot:\n  cable_drag: {distribution: uniform, from: 0.1 N*m*s/rad, to: 0.3 N*m*s/rad}\n"
      "  close_time: {fixed: 0.04 s}\n",
      "test.yaml");
  const auto p = Table1();
  const int n = 20000;
  double m1 = 0, m1sq = 0, m2 = 0, logk = 0, drag = 0;
  for (int i = 0; i < n; ++i) {
    const auto s = DrawSample(u, static_cast<std::uint64_t>(i), p, {}, nullptr);
    m1 += s.plant.m1;
    m1sq += s.plant.m1 * s.plant.m1;
    m2 += s.plant.m2;
    logk += std::log(s.plant.K / p.K);
    drag += s.robot.cable_drag;
    ASSERT_EQ(s.robot.close_time, 0.04);
    ASSERT_GE(s.robot.cable_drag, 0.1);
    ASSERT_LE(s.robot.cable_drag, 0.3);
  }
  m1 /= n;
  const double sd = std::sqrt(m1sq / n - m1 * m1);
  EXPECT_NEAR(m1, p.m1, 4 * 0.1 * p.m1 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.1 * p.m1, 0.03 * 0.1 * p.m1);
  EXPECT_NEAR(m2 / n, p.m2, 4 * 0.2 / std::sqrt(3.0 * n));
  EXPECT_NEAR(logk / n, 0.0, 4 * 0.2 / std::sqrt(n));
  EXPECT_NEAR(drag / n, 0.2, 4 * 0.1 / std::sqrt(3.0 * n));
}

TEST(Uncertainty, BadFilesNameTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"uncertainty: t\nplant:\n  m9: {distribution: uniform, relative: 5 %}\n", "plant.m9"},
      {"uncertainty: t\nplant:\n  m1: {distribution: gamma, relative: 5 %}\n", "plant.m1.distribution"},
      {"uncertainty: t\nplant:\n  m1: {distribution: uniform}\n", "plant.m1"},
      {"uncertainty: t\nplant:\n  m1: {distribution: uniform, relative: 5 %, absolute: 1 kg}\n", "plant.m1"},
      {"uncertainty: t\nplant:\n  m1: {distribution: uniform, absolute: 1 m}\n", "plant.m1.absolute"},
      {"uncertainty: t\nplant:\n  m1: {distribution: lognormal, absolute: 1 kg}\n", "plant.m1.absolute"},
      {"uncertainty: t\nplant:\n  m1: {distribution: uniform, relative: -5 %}\n", "plant.m1.relative"},
      {"uncertainty: t\nrobot:\n  packet_loss: {distribution: uniform, from: 0.5, to: 0.1}\n", "robot.packet_loss"},
      {"uncertainty: t\n", "plant"},
      {"uncertainty: t\nseed: -1\nplant:\n  m1: {fixed: 3 kg}\n", "seed"},
      {"plant:\n  m1: {fixed: 3 kg}\n", "uncertainty"},
  };
  for (const auto& [text, field] : cases) {
    try {
      ParseUncertainty(text, "u.yaml");
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what() << "\n" << text;
    }
  }
  // A normal spread that keeps drawing non-positive masses is refused, not looped on.
  const Uncertainty wide = ParseUncertainty("uncertainty: t\nplant:\n  m1: {distribution: normal, relative: 1000 %}\n", "u.yaml");
  int refused = 0;
  for (int i = 0; i < 200; ++i) {
    try {
      DrawSample(wide, static_cast<std::uint64_t>(i), Table1(), {}, nullptr);
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_EQ(refused, 0);  // redrawn until positive: a 1000 % normal is still positive half the time
}

// --- correlated groups ---------------------------------------------------------------------------

// The file of the golden samples below, independent quantities of every form.
constexpr const char* kGoldenText =
    "uncertainty: golden\nseed: 7\nplant:\n"
    "  m1: {distribution: normal, relative: 5 %}\n"
    "  m2: {distribution: lognormal, relative: 10 %}\n"
    "  c2: {distribution: uniform, relative: 30 %}\n"
    "  l1: {distribution: uniform, absolute: 0.01 m}\n"
    "robot:\n"
    "  gyro_bias: {distribution: normal, absolute: 0.002 rad/s}\n"
    "  release_delay: {distribution: uniform, from: 0.08 s, to: 0.12 s}\n";

// Samples 0, 1, 17 and 999 of kGoldenText on Table 1, as drawn by the code before correlated
// groups existed (printed with %.17g): a file without groups draws exactly the same values.
TEST(Uncertainty, FileWithoutGroupsDrawsTheSamplesItDrewBefore) {
  const Uncertainty u = ParseUncertainty(kGoldenText, "golden.yaml");
  EXPECT_TRUE(u.groups.empty());
  const std::vector<std::pair<std::uint64_t, std::vector<double>>> golden = {
      {0, {3.546243457379648, 1.1492268894689863, 0.41274699230423967, 0.50416558712543502, 0.0039836238234844017, 0.090402506736157448}},
      {1, {3.1496348660172551, 1.2867984720994492, 0.36032700206391571, 0.50457995817519641, 0.0056753876128092101, 0.098925370326610987}},
      {17, {3.5737599940580038, 1.4988616152177709, 0.47831867258365585, 0.49871659716160749, 0.0043235789662054921, 0.085025113402840469}},
      {999, {3.1386518035442927, 1.2433491146842637, 0.48369465978560849, 0.49719424875227547, 0.0042659998611989181, 0.086821803463137157}},
  };
  for (const auto& [index, values] : golden) {
    EXPECT_EQ(DrawSample(u, index, Table1(), {}, nullptr).values, values) << "sample " << index;
  }
  // A group leaves the ungrouped quantities' draws alone.
  const Uncertainty grouped = ParseUncertainty(
      std::string(kGoldenText) + "groups:\n  - {name: masses, members: [m1, c2], correlation: 0.8}\n", "golden.yaml");
  ASSERT_EQ(grouped.groups.size(), 1u);
  for (const auto& [index, values] : golden) {
    const auto s = DrawSample(grouped, index, Table1(), {}, nullptr);
    for (std::size_t k : {1u, 3u, 4u, 5u}) EXPECT_EQ(s.values[k], values[k]) << "sample " << index << ", quantity " << k;
    EXPECT_NE(s.values[0], values[0]);
  }
}

// Groups through the Gaussian copula, 4000 samples: the normals' sample correlation within 0.03
// of ρ (its standard error is (1 − ρ²)/√n = 0.006 for ρ = 0.8, 0.016 for 0), the lognormals'
// logs likewise, two uniforms at (6/π)·asin(ρ/2); marginals unchanged: the normal's mean and
// standard deviation, the uniform's range and mean (4 standard errors). The sample for index i
// is the same drawn alone or after others.
TEST(Uncertainty, CorrelatedGroupsHaveTheirCorrelationAndMarginals) {
  const Uncertainty u = ParseUncertainty(
      "uncertainty: t\nseed: 5\nplant:\n"
      "  m1: {distribution: normal, relative: 10 %}\n"
      "  m2: {distribution: normal, absolute: 0.2 kg}\n"
      "  I1: {distribution: lognormal, relative: 20 %}\n"
      "  I2: {distribution: lognormal, relative: 10 %}\n"
      "  c1: {distribution: uniform, relative: 30 %}\n"
      "  c2: {distribution: uniform, from: 0.3 N*m, to: 0.6 N*m}\n"
      "  K: {distribution: normal, relative: 5 %}\n"
      "groups:\n"
      "  - name: masses\n    members: [m1, m2]\n    correlation: 0.8\n"
      "  - name: inertias\n    members: [I1, I2, K]\n    correlation: [[1, -0.5, 0], [-0.5, 1, 0.3], [0, 0.3, 1]]\n"
      "  - name: friction\n    members: [c1, c2]\n    correlation: 0.8\n",
      "t.yaml");
  ASSERT_EQ(u.groups.size(), 3u);
  const auto p = Table1();
  const int n = 4000;
  std::vector<std::vector<double>> x(7, std::vector<double>(n));
  for (int i = 0; i < n; ++i) {
    const auto s = DrawSample(u, static_cast<std::uint64_t>(i), p, {}, nullptr);
    ASSERT_EQ(s.values.size(), 7u);
    for (int k = 0; k < 7; ++k) x[k][i] = s.values[k];
  }
  for (int i : {2, 3}) {
    for (double& v : x[i]) v = std::log(v);
  }
  const auto mean = [&](const std::vector<double>& v) {
    double s = 0;
    for (double a : v) s += a;
    return s / static_cast<double>(v.size());
  };
  const auto sd = [&](const std::vector<double>& v) {
    const double m = mean(v);
    double s = 0;
    for (double a : v) s += (a - m) * (a - m);
    return std::sqrt(s / static_cast<double>(v.size()));
  };
  const auto corr = [&](int a, int b) {
    const double ma = mean(x[a]), mb = mean(x[b]);
    double s = 0;
    for (int i = 0; i < n; ++i) s += (x[a][i] - ma) * (x[b][i] - mb);
    return s / static_cast<double>(n) / (sd(x[a]) * sd(x[b]));
  };
  EXPECT_NEAR(corr(0, 1), 0.8, 0.03);
  EXPECT_NEAR(corr(2, 3), -0.5, 0.03);
  EXPECT_NEAR(corr(3, 6), 0.3, 0.03);
  EXPECT_NEAR(corr(2, 6), 0.0, 0.05);
  EXPECT_NEAR(corr(4, 5), 6.0 / M_PI * std::asin(0.4), 0.03);
  EXPECT_NEAR(corr(0, 4), 0.0, 0.05);  // different groups stay independent
  const double root_n = std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(mean(x[0]), p.m1, 4 * 0.1 * p.m1 / root_n);
  EXPECT_NEAR(sd(x[0]), 0.1 * p.m1, 0.05 * 0.1 * p.m1);
  EXPECT_NEAR(mean(x[1]), p.m2, 4 * 0.2 / root_n);
  EXPECT_NEAR(sd(x[1]), 0.2, 0.05 * 0.2);
  EXPECT_NEAR(mean(x[2]) - std::log(p.I1), 0.0, 4 * 0.2 / root_n);
  EXPECT_NEAR(sd(x[2]), 0.2, 0.05 * 0.2);
  EXPECT_NEAR(mean(x[4]), p.c1, 4 * 0.3 * p.c1 / std::sqrt(3.0 * n) + 1e-12);
  EXPECT_NEAR(mean(x[5]), 0.45, 4 * 0.15 / std::sqrt(3.0 * n));
  EXPECT_GE(*std::min_element(x[5].begin(), x[5].end()), 0.3);
  EXPECT_LE(*std::max_element(x[5].begin(), x[5].end()), 0.6);
  EXPECT_NEAR(sd(x[5]), 0.15 / std::sqrt(3.0), 0.05 * 0.15 / std::sqrt(3.0));
  // Sample i is a function of (seed, i) only.
  EXPECT_EQ(DrawSample(u, 1234, p, {}, nullptr).values, DrawSample(u, 1234, p, {}, nullptr).values);
  EXPECT_EQ(DrawSample(u, 17, p, {}, nullptr).values[0], x[0][17]);
}

TEST(Uncertainty, BadGroupsNameTheField) {
  const std::string head =
      "uncertainty: t\nplant:\n  m1: {distribution: normal, relative: 5 %}\n  m2: {distribution: normal, relative: 5 %}\n"
      "  c2: {distribution: uniform, relative: 30 %}\n  K: {fixed: 0.1 N*m/V}\ngroups:\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"  - {name: g, members: [m1, m9], correlation: 0.5}\n", "groups[0].members[1]"},
      {"  - {name: g, members: [m1, K], correlation: 0.5}\n", "groups[0].members[1]"},
      {"  - {name: g, members: [m1], correlation: 0.5}\n", "groups[0].members"},
      {"  - {name: g, members: [m1, m2], correlation: 0.5}\n  - {name: h, members: [c2, m1], correlation: 0.5}\n",
       "groups[1].members[1]"},
      {"  - {name: g, members: [m1, m1], correlation: 0.5}\n", "groups[0].members[1]"},
      {"  - {name: g, members: [m1, m2], correlation: 1}\n", "groups[0].correlation"},
      {"  - {name: g, members: [m1, m2], correlation: -1.5}\n", "groups[0].correlation"},
      {"  - {name: g, members: [m1, m2, c2], correlation: -0.6}\n", "groups[0].correlation"},
      {"  - {name: g, members: [m1, m2, c2], correlation: [[1, 0.9, 0.9], [0.9, 1, -0.9], [0.9, -0.9, 1]]}\n",
       "groups[0].correlation"},
      {"  - {name: g, members: [m1, m2], correlation: [[1, 0.5], [0.4, 1]]}\n", "groups[0].correlation"},
      {"  - {name: g, members: [m1, m2], correlation: [[1, 0.5]]}\n", "groups[0].correlation"},
      {"  - {name: g, members: [m1, m2]}\n", "groups[0].correlation"},
      {"  - {members: [m1, m2], correlation: 0.5}\n", "groups[0].name"},
      {"  - {name: g, members: [m1, m2], correlation: 0.5, copula: t}\n", "groups[0].copula"},
      {"  name: g\n", "groups"},
  };
  for (const auto& [tail, field] : cases) {
    try {
      ParseUncertainty(head + tail, "u.yaml");
      ADD_FAILURE() << "accepted:\n" << tail;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what() << "\n" << tail;
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  }
}

// Wilson intervals at known points (hand-computed from the formula with z = 1.959964).
TEST(Uncertainty, WilsonIntervalAtKnownPoints) {
  const auto a = brachio::study::WilsonInterval(50, 100);
  EXPECT_NEAR(a.low, 0.40383, 1e-5);
  EXPECT_NEAR(a.high, 0.59617, 1e-5);
  const auto b = brachio::study::WilsonInterval(0, 10);
  EXPECT_EQ(b.low, 0.0);
  EXPECT_NEAR(b.high, 0.27754, 1e-5);
  const auto c = brachio::study::WilsonInterval(10, 10);
  EXPECT_NEAR(c.low, 0.72246, 1e-5);
  EXPECT_NEAR(c.high, 1.0, 1e-12);
}

// The nominal 0.6 m ladder config through the runtime: every sample completes on a robot that
// is its model; none with the elbow friction 30 % above it; the rows are the same on 1 and 2
// threads and come back in index order.
TEST(Verify, NominalLadderConfigOnItsModelAndWithMoreFriction) {
  const auto config = brachio::testing::PaperLadderConfig("table1", "robust_test");
  const auto plant = config.model.parameters;
  brachio::study::VerifyOptions o;
  o.samples = 12;
  const Uncertainty same = ParseUncertainty("uncertainty: t\nplant:\n  c2: {distribution: uniform, relative: 0 %}\n", "u");
  const auto ok = brachio::study::Verify(config, plant, same, o);
  EXPECT_EQ(ok.successes, 12);
  EXPECT_EQ(ok.failures.size(), 0u);
  EXPECT_TRUE(std::isnan(ok.worst_miss));
  EXPECT_GT(ok.peak_elbow_speed.max, 5.0);
  const Uncertainty more = ParseUncertainty("uncertainty: t\nplant:\n  c2: {fixed: 0.585 N*m}\n", "u");
  const auto bad = brachio::study::Verify(config, plant, more, o);
  EXPECT_EQ(bad.successes, 0);
  ASSERT_EQ(bad.failures.size(), 1u);
  EXPECT_EQ(bad.failures.begin()->second, 12);
  EXPECT_GT(bad.worst_miss, 0.02);  // short of the bar by more than the capture tolerance
  EXPECT_LT(bad.worst_miss, 0.10);
  const Uncertainty paper = brachio::study::LoadUncertainty(kPaperFile);
  o.samples = 20;
  std::vector<brachio::study::SampleOutcome> one_rows, two_rows;
  o.on_sample = [&](const brachio::study::SampleOutcome& s) { one_rows.push_back(s); };
  const auto one = brachio::study::Verify(config, plant, paper, o);
  o.threads = 2;
  o.on_sample = [&](const brachio::study::SampleOutcome& s) { two_rows.push_back(s); };
  const auto two = brachio::study::Verify(config, plant, paper, o);
  ASSERT_EQ(one_rows.size(), 20u);
  ASSERT_EQ(one_rows.size(), two_rows.size());
  for (std::size_t i = 0; i < one_rows.size(); ++i) {
    EXPECT_EQ(one_rows[i].index, i);
    EXPECT_EQ(two_rows[i].index, i);
    EXPECT_EQ(one_rows[i].values, two_rows[i].values);
    EXPECT_EQ(one_rows[i].outcome, two_rows[i].outcome);
    EXPECT_EQ(one_rows[i].duration, two_rows[i].duration);
  }
  EXPECT_EQ(one.successes, two.successes);
  EXPECT_EQ(one.peak_voltage.p95, two.peak_voltage.p95);
  EXPECT_EQ(one.percentile_samples, 20);
}

// The robust design on a small budget: at least as likely to complete as the nominal one on the
// same samples and more likely on samples it was not designed on, with the compensated elbow
// friction above the model's.
TEST(RobustLadder, BeatsTheNominalDesignOnSamplesItWasNotDesignedOn) {
  brachio::design::DesignProblem p = brachio::testing::PaperProblem(brachio::design::ProblemKind::kLadder, "table1");
  const auto models = brachio::design::LoadModels(p);
  const Uncertainty u = brachio::study::LoadUncertainty(kPaperFile);
  brachio::study::RobustLadderOptions o;
  o.samples = 60;
  o.evaluations = 12;
  o.threads = 2;
  const auto r = brachio::study::DesignRobustLadder(p, models, u, o, "robust_test");
  EXPECT_GE(r.robust.successes, r.nominal.successes);
  EXPECT_GT(r.scale, 1.05);
  EXPECT_GT(r.config.model.parameters.c2, models.plant.parameters.c2);
  brachio::study::VerifyOptions v;
  v.samples = 100;
  v.first_sample = 5000;
  v.threads = 2;
  const auto nominal_config = brachio::testing::PaperLadderConfig("table1", "robust_test");
  const auto fresh_nominal = brachio::study::Verify(nominal_config, models.plant.parameters, u, v);
  const auto fresh_robust = brachio::study::Verify(r.config, models.plant.parameters, u, v);
  EXPECT_GT(fresh_robust.successes, fresh_nominal.successes + 10);
  EXPECT_GE(fresh_robust.success_probability, 0.9);
}

// The robust swing-up on a small budget (a coarse grid, two compensation scales, 40 samples):
// never worse than the problem's own design on the samples it was chosen on (that design is a
// candidate), candidates found in the screened grid, and a config that runs from hanging.
TEST(RobustSwingUp, SmallBudgetIsNoWorseThanTheNominalDesign) {
  brachio::design::DesignProblem p = brachio::testing::PaperProblem(brachio::design::ProblemKind::kSwingUp, "swingup-tuned");
  const auto models = brachio::design::LoadModels(p);
  const Uncertainty u = brachio::study::LoadUncertainty(kPaperFile);
  brachio::study::RobustSwingUpOptions o;
  o.samples = 40;
  o.grid_ke = 12;
  o.grid_ratio = 7;
  o.scales = {1.0, 1.3};
  o.finalists = 2;
  o.threads = 2;
  const auto r = brachio::study::DesignRobustSwingUp(p, models, u, o, "robust_test");
  EXPECT_EQ(r.screened, 2 * 12 * 7);
  EXPECT_GT(r.candidates.size(), 1u);
  EXPECT_GE(r.robust.successes, r.nominal.successes);
  ASSERT_TRUE(r.config.swingup.has_value());
  EXPECT_NEAR(r.config.model.parameters.c2, r.scale * models.plant.parameters.c2, 1e-12);
  EXPECT_EQ(r.robust.samples, 40);
}

class VerifyCli : public brachio::testing::CliTest {};

TEST_F(VerifyCli, JsonAndSamplesCsv) {
  ASSERT_EQ(Run({"design", "ladder", "--spacing", "0.6", "-o", "ladder.yaml"}).exit_code, 0);
  const auto r = Run({"verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "24", "-j", "2", "--json", "-o",
                      "samples.csv"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"samples", "successes", "success_probability", "ci_low", "ci_high", "failures", "wall_seconds"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["samples"], 24);
  EXPECT_LE(j["ci_low"].get<double>(), j["success_probability"].get<double>());
  EXPECT_GE(j["ci_high"].get<double>(), j["success_probability"].get<double>());
  long failed = 0;
  for (const auto& [reason, count] : j["failures"].items()) failed += count.get<long>();
  EXPECT_EQ(failed + j["successes"].get<long>(), 24);
  const auto csv = brachio::testing::ParseCsv(brachio::testing::ReadText(work_ / "samples.csv"), false);
  ASSERT_EQ(csv.rows.size(), 24u);
  EXPECT_EQ(csv.header.front(), "index");
  for (std::size_t i = 0; i < csv.rows.size(); ++i) EXPECT_EQ(csv.rows[i][0], static_cast<double>(i));
}

// Across two MPI ranks (each with one thread) the samples and their CSV are byte-identical to
// one process's, and rank 0 alone prints (one JSON document).
TEST_F(VerifyCli, TwoMpiRanksGiveTheSingleProcessResult) {
  ASSERT_EQ(Run({"design", "ladder", "--spacing", "0.6", "-o", "ladder.yaml"}).exit_code, 0);
  const auto one = Run({"verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "60", "-o", "one.csv", "--json"});
  ASSERT_EQ(one.exit_code, 0) << one;
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  const auto two = brachio::testing::RunProgram("mpirun", work_, capture_,
                                                {"--oversubscribe", "-np", "2", BRACHIO_CLI, "verify", "ladder.yaml",
                                                 "--uncertainty", kPaperFile, "--samples", "60", "-o", "two.csv", "--json"});
  ASSERT_EQ(two.exit_code, 0) << two;
  const auto a = nlohmann::json::parse(one.out), b = nlohmann::json::parse(two.out);  // one document: rank 0's
  EXPECT_EQ(b["ranks"], 2);
  EXPECT_EQ(a["successes"], b["successes"]);
  EXPECT_EQ(a["failures"], b["failures"]);
  const std::string csv = brachio::testing::ReadText(work_ / "one.csv");
  EXPECT_GT(csv.size(), 1000u);
  EXPECT_EQ(csv, brachio::testing::ReadText(work_ / "two.csv"));
}

// Killed with SIGKILL part-way (a few times) and started again with the same command, the
// verification skips what its results file holds and ends with the same CSV, byte for byte, as
// an uninterrupted run; a results file of another verification is refused.
TEST_F(VerifyCli, KilledAndResumedEndsIdenticalToAnUninterruptedRun) {
  ASSERT_EQ(Run({"design", "ladder", "--spacing", "0.6", "-o", "ladder.yaml"}).exit_code, 0);
  const brachio::testing::Args base = {BRACHIO_CLI, "verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "300"};
  brachio::testing::Args whole = base;
  for (const char* a : {"-o", "whole.csv", "--json"}) whole.push_back(a);
  const auto uninterrupted = brachio::testing::RunProgram(whole[0], work_, capture_, {whole.begin() + 1, whole.end()});
  ASSERT_EQ(uninterrupted.exit_code, 0) << uninterrupted;
  brachio::testing::Args resumable = base;
  for (const char* a : {"--results", "r.txt", "-o", "resumed.csv", "--json"}) resumable.push_back(a);
  int kills = 0;
  // Later each time (each run resumes the last), as fractions of the uninterrupted run's wall
  // time, so that a slow or busy machine still kills each run part-way.
  // (Their sum stays below 1: the killed runs together must not finish the work.)
  for (const auto& [at_least, fraction] : {std::pair{0.08, 0.15}, {0.12, 0.2}, {0.16, 0.25}}) {
    const std::string after = std::to_string(std::max(at_least, fraction * uninterrupted.seconds));
    brachio::testing::Args killed = {"-s", "KILL", after};
    killed.insert(killed.end(), resumable.begin(), resumable.end());
    kills += brachio::testing::RunProgram("timeout", work_, capture_, killed).exit_code == 137;
  }
  EXPECT_GT(kills, 0) << "no run was killed part-way; the test proves nothing";
  const std::string partial = brachio::testing::ReadText(work_ / "r.txt");
  EXPECT_EQ(partial.rfind("# brachio verify results ", 0), 0u);
  const long complete = static_cast<long>(std::count(partial.begin(), partial.end(), '\n')) - 1;
  const auto finished = brachio::testing::RunProgram(resumable[0], work_, capture_, {resumable.begin() + 1, resumable.end()});
  ASSERT_EQ(finished.exit_code, 0) << finished;
  const auto j = nlohmann::json::parse(finished.out);
  EXPECT_EQ(j["resumed"].get<long>(), std::max(0L, complete));  // a line cut short by the kill is run again
  EXPECT_EQ(brachio::testing::ReadText(work_ / "resumed.csv"), brachio::testing::ReadText(work_ / "whole.csv"));
  EXPECT_EQ(j["successes"], nlohmann::json::parse(uninterrupted.out)["successes"]);
  // Another sample count is another verification: refused, naming the file.
  brachio::testing::ExpectBadInputResult(
      Run({"verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "301", "--results", "r.txt"}),
      {"r.txt", "results of other work"});
}

// The capture map across two MPI ranks: the same CSV, byte for byte, as one process's.
TEST_F(VerifyCli, CaptureMapOnTwoMpiRanksIsTheSingleProcessMap) {
  const brachio::testing::Args map = {"map", "swingup", "--spacing", "0.6", "--model", "swingup-tuned", "--ke", "0.01:1.5:12",
                                      "--energy-ratio", "0.9:1.3:9"};
  brachio::testing::Args one = map;
  for (const char* a : {"-j", "2", "-o", "one.csv"}) one.push_back(a);
  ASSERT_EQ(Run(one).exit_code, 0);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  brachio::testing::Args two = {"--oversubscribe", "-np", "2", BRACHIO_CLI};
  two.insert(two.end(), map.begin(), map.end());
  for (const char* a : {"-j", "1", "-o", "two.csv", "--json"}) two.push_back(a);
  const auto r = brachio::testing::RunProgram("mpirun", work_, capture_, two);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(nlohmann::json::parse(r.out)["ranks"], 2);
  const std::string csv = brachio::testing::ReadText(work_ / "one.csv");
  EXPECT_GT(csv.size(), 1000u);
  EXPECT_EQ(csv, brachio::testing::ReadText(work_ / "two.csv"));
}

// A capture map killed with SIGKILL part-way and started again with --results ends with the
// same CSV, byte for byte, as an uninterrupted run.
TEST_F(VerifyCli, CaptureMapKilledAndResumedEndsIdentical) {
  const brachio::testing::Args map = {BRACHIO_CLI, "map", "swingup", "--spacing", "0.6", "--model", "swingup-tuned",
                                      "--ke", "0.01:1.5:60", "--energy-ratio", "0.9:1.3:40", "-j", "1"};
  brachio::testing::Args whole(map.begin() + 1, map.end());
  for (const char* a : {"-o", "whole.csv"}) whole.push_back(a);
  ASSERT_EQ(Run(whole).exit_code, 0);
  brachio::testing::Args resumable = map;
  for (const char* a : {"--results", "r.txt", "-o", "resumed.csv", "--json"}) resumable.push_back(a);
  int kills = 0;
  for (const char* after : {"0.1", "0.2", "0.3"}) {
    brachio::testing::Args killed = {"-s", "KILL", after};
    killed.insert(killed.end(), resumable.begin(), resumable.end());
    kills += brachio::testing::RunProgram("timeout", work_, capture_, killed).exit_code == 137;
  }
  EXPECT_GT(kills, 0) << "no run was killed part-way; the test proves nothing";
  const std::string partial = brachio::testing::ReadText(work_ / "r.txt");
  const long complete = static_cast<long>(std::count(partial.begin(), partial.end(), '\n')) - 1;
  const auto finished = brachio::testing::RunProgram(resumable[0], work_, capture_, {resumable.begin() + 1, resumable.end()});
  ASSERT_EQ(finished.exit_code, 0) << finished;
  EXPECT_EQ(nlohmann::json::parse(finished.out)["resumed"].get<long>(), std::max(0L, complete));
  EXPECT_EQ(brachio::testing::ReadText(work_ / "resumed.csv"), brachio::testing::ReadText(work_ / "whole.csv"));
}

TEST_F(VerifyCli, BadInputIsOneLineAndWritesNothing) {
  ASSERT_EQ(Run({"design", "ladder", "--spacing", "0.6", "-o", "ladder.yaml"}).exit_code, 0);
  brachio::testing::WriteText(work_ / "u.yaml", "uncertainty: t\nplant:\n  m9: {fixed: 1 kg}\n");
  brachio::testing::ExpectBadInputResult(Run({"verify", "ladder.yaml", "--uncertainty", "u.yaml", "-o", "s.csv"}),
                                         {"u.yaml", "plant.m9"});
  brachio::testing::ExpectBadInputResult(
      Run({"verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "0", "-o", "s.csv"}), {"--samples"});
  brachio::testing::ExpectBadInputResult(Run({"verify", "ladder.yaml", "--uncertainty", "missing.yaml"}), {"missing.yaml"});
  EXPECT_FALSE(std::filesystem::exists(work_ / "s.csv"));
}

}  // namespace
