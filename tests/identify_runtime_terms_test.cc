// The optional terms of a real robot (docs/model.md) recovered from `brachio run` logs: lock-step
// runs of the runtime against a simulated robot that has the term (sensor noise, encoder
// quantisation, gyro drift), identified with `brachio identify`; and the loop a user runs
// (examples/identify-and-redesign.sh), whose redesign completes where the book's design misses.
//
// The stated σ are those of the fit's own noise model, which leaves out the estimator's gyro
// drift and the encoder's quantisation: on these logs the lag's and the encoder offset's σ are
// 2 to 5 times too small (measured below, each line marked [measured]), so those are asserted
// by their relative error and their z stated; the armature and offset are within 2 σ.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "brachio/model/model_io.h"
#include "cli_harness.h"

namespace {

using brachio::testing::ReadText;
using brachio::testing::WriteText;

// Table 1 with extra lines at the end of its parameters (after g), named `name`.
std::string Table1With(const std::string& name, const std::string& lines) {
  std::string model = ReadText(std::string(BRACHIO_SOURCE_DIR) + "/problems/models/table1.yaml");
  model = std::regex_replace(model, std::regex("model: [^\n]+"), "model: " + name, std::regex_constants::format_first_only);
  return std::regex_replace(model, std::regex("\n  g: [^\n]+"), "$&\n" + lines, std::regex_constants::format_first_only);
}

class IdentifyRuntimeTerms : public brachio::testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    ASSERT_EQ(Run({"design", "ladder", "--model", "table1", "--spacing", "0.6", "-o", "nominal.yaml"}).exit_code, 0);
  }
  nlohmann::json Json(const brachio::testing::CliResult& r) {
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r;
    return nlohmann::json::parse(r.out, nullptr, false);
  }
  // The fitted value and σ of `name` in an identify --json output.
  static std::pair<double, double> Estimate(const nlohmann::json& fit, const std::string& name) {
    for (const auto& p : fit["parameters"]) {
      if (p["name"] == name) return {p["value"].get<double>(), p["sigma"].is_number() ? p["sigma"].get<double>() : NAN};
    }
    ADD_FAILURE() << name << " not in the fit: " << fit.dump();
    return {NAN, NAN};
  }
  // Runs the nominal design on `plant` for `rungs` rungs with `seed`, logging to `log`.
  nlohmann::json RunLogged(const std::string& config, const std::string& plant, int rungs, int seed, const std::string& log) {
    return Json(Run({"run", config, "--robot", "sim", "--model", plant, "--rungs", std::to_string(rungs), "--seed",
                     std::to_string(seed), "--log", log, "--json"}));
  }
  nlohmann::json Identify(const std::string& log, const std::string& base, const std::string& fit) {
    const nlohmann::json j = Json(Run({"identify", log, "--model", base, "--fit", fit, "--json"}));
    EXPECT_EQ(j["status"], "converged") << j.dump(2);
    return j;
  }
};

// An armature of 18 % of m22 and link 2's centre of mass 3 cm off its axis: the book's design
// misses the first bar (4 of 4 seeds); fitted from each failed swing's log, the armature and the
// offset are within 2 % and 2 σ of the truth (measured: 8 of 8 within 2 σ, |z| at most 1.97;
// 1.1 % at most).
TEST_F(IdentifyRuntimeTerms, ArmatureAndOffsetAreRecoveredFromTheFailedSwing) {
  const std::string plant = std::string(BRACHIO_SOURCE_DIR) + "/examples/my-robot.yaml";
  int within2 = 0, estimates = 0;
  for (int seed = 1; seed <= 4; ++seed) {
    const std::string log = "run" + std::to_string(seed) + ".csv";
    const nlohmann::json run = RunLogged("nominal.yaml", plant, 3, seed, log);
    EXPECT_EQ(run["rungs_completed"].get<int>(), 0) << run.dump();
    const nlohmann::json fit = Identify(log, "table1", "Ia,e2");
    for (const auto& [name, truth] : {std::pair{"Ia", 0.03}, std::pair{"e2", 0.03}}) {
      const auto [value, sigma] = Estimate(fit, name);
      const double z = (value - truth) / sigma;
      std::cout << "[measured] seed " << seed << " " << name << " = " << value << " +- " << sigma << " (z " << z << ")\n";
      ++estimates;
      within2 += std::abs(z) <= 2.0;
      EXPECT_LE(std::abs(z), 3.0) << name;
      EXPECT_NEAR(value, truth, 0.02 * truth) << name;
    }
  }
  EXPECT_GE(within2, estimates - 1) << within2 << " of " << estimates << " within 2 sigma";
}

// The drive's torque lag (20 ms): the design still completes its rung; the lag is recovered to
// 2 % from each rung's log (measured: 0.01982 to 0.02032 s over 4 seeds, |z| 1.8 to 2.9: the σ
// is optimistic on run logs, see the file's comment).
TEST_F(IdentifyRuntimeTerms, TheDrivesLagIsRecoveredFromARungsLog) {
  WriteText(work_ / "lag.yaml", Table1With("lag", "  Td: 0.02 s"));
  for (int seed = 1; seed <= 4; ++seed) {
    const std::string log = "lag" + std::to_string(seed) + ".csv";
    const nlohmann::json run = RunLogged("nominal.yaml", "lag.yaml", 1, seed, log);
    EXPECT_EQ(run["outcome"], "completed") << run.dump();
    const auto [value, sigma] = Estimate(Identify(log, "table1", "Td"), "Td");
    std::cout << "[measured] seed " << seed << " Td = " << value << " +- " << sigma << " (z " << (value - 0.02) / sigma
              << ")\n";
    EXPECT_NEAR(value, 0.02, 0.02 * 0.02);
  }
}

// The elbow encoder's zero 0.05 rad off, unknown to the controller: its estimate of θ2 carries
// the offset and it misses the first bar. The offset is recovered to 5 % from the failed swing
// (measured: 0.0480 to 0.0508 rad over 4 seeds; |z| up to 4.9, the σ is optimistic), and the
// ladder redesigned on the identified model (which knows the offset, so its estimator takes it
// off) completes.
TEST_F(IdentifyRuntimeTerms, AnEncoderOffsetIsRecoveredAndTheRedesignCompletes) {
  WriteText(work_ / "enc.yaml", Table1With("encoder-offset", "  o2: 0.05 rad"));
  for (int seed = 1; seed <= 4; ++seed) {
    const std::string log = "enc" + std::to_string(seed) + ".csv";
    const nlohmann::json run = RunLogged("nominal.yaml", "enc.yaml", 1, seed, log);
    EXPECT_NE(run["outcome"], "completed") << run.dump();
    const auto [value, sigma] = Estimate(Identify(log, "table1", "o2"), "o2");
    std::cout << "[measured] seed " << seed << " o2 = " << value << " +- " << sigma << " (z " << (value - 0.05) / sigma
              << ")\n";
    EXPECT_NEAR(value, 0.05, 0.05 * 0.05);
  }
  const brachio::testing::CliResult identified =
      Run({"identify", "enc1.csv", "--model", "table1", "--fit", "o2", "-o", "identified.yaml"});
  ASSERT_EQ(identified.exit_code, 0) << identified;
  ASSERT_EQ(Run({"design", "ladder", "--model", "identified.yaml", "--spacing", "0.6", "-o", "redesigned.yaml"}).exit_code, 0);
  for (int seed = 11; seed <= 13; ++seed) {
    const nlohmann::json after = RunLogged("redesigned.yaml", "enc.yaml", 3, seed, "after.csv");
    EXPECT_EQ(after["outcome"], "completed") << after.dump();
  }
}

// Two arms: a robot whose arm B is Table 1's link 2 made 8 % heavier, described by both pivots
// (pivot_b = Flipped). Its run log has swings on both pivots; identified with a base model that
// has a pivot_b, the swings with arm B on the pivot are modelled as the same robot held by its
// other arm, and m2 (arm B's mass, link 1 of those swings) is recovered within 3 σ (measured
// below). With a base model without pivot_b (the flipped-over robot) the same log is fitted as
// if both pivots were Table 1's, and the estimate is off by many σ.
TEST_F(IdentifyRuntimeTerms, BothArmsSwingsIdentifyOneRobot) {
  brachio::model::RobotModel truth = brachio::model::LoadModel("table1");
  truth.name = "heavier-arm-b";
  truth.parameters.m2 *= 1.08;
  truth.pivot_b = brachio::model::Flipped(truth.parameters);
  WriteText(work_ / "two.yaml", brachio::model::ModelToYaml(truth));
  const std::string base = std::string(BRACHIO_SOURCE_DIR) + "/problems/models/table1-arms.yaml";
  ASSERT_EQ(Run({"design", "ladder", "--model", base, "--spacing", "0.6", "-o", "arms.yaml"}).exit_code, 0);
  const nlohmann::json run = RunLogged("arms.yaml", "two.yaml", 3, 1, "two.csv");
  ASSERT_GE(run["rungs_completed"].get<int>(), 1) << run.dump();  // the log has a swing with arm B on the pivot
  const nlohmann::json both = Identify("two.csv", base, "m2");
  const auto [value, sigma] = Estimate(both, "m2");
  const double z = (value - truth.parameters.m2) / sigma;
  std::cout << "[measured] m2 = " << value << " +- " << sigma << " (z " << z << "), truth " << truth.parameters.m2 << "\n";
  EXPECT_LE(std::abs(z), 3.0);
  EXPECT_NE(both.dump().find("model::Flipped of the fitted parameters"), std::string::npos) << both.dump(2);
  // The model written keeps a pivot_b that follows the fit: arm B's mass is link 1 with arm B on the pivot.
  ASSERT_EQ(Run({"identify", "two.csv", "--model", base, "--fit", "m2", "-o", "two-identified.yaml"}).exit_code, 0);
  const brachio::model::RobotModel identified = brachio::model::LoadModel((work_ / "two-identified.yaml").string());
  ASSERT_TRUE(identified.pivot_b.has_value());
  EXPECT_NEAR(identified.pivot_b->m1, value, 1e-12 * value);
  EXPECT_EQ(identified.pivot_b->m2, identified.parameters.m1);
  const nlohmann::json one = Identify("two.csv", "table1", "m2");
  const auto [flipped_over, flipped_sigma] = Estimate(one, "m2");
  const double z_one = (flipped_over - truth.parameters.m2) / flipped_sigma;
  std::cout << "[measured] flipped-over base: m2 = " << flipped_over << " +- " << flipped_sigma << " (z " << z_one << ")\n";
  EXPECT_GT(std::abs(z_one), 3.0 * std::max(1.0, std::abs(z)));
}

// The loop of examples/identify-and-redesign.sh, as docs/identify.md walks through it: it ends
// with the redesign completing 3 rungs where the Table 1 design missed (the script checks each
// outcome and exits non-zero with the step that failed).
TEST_F(IdentifyRuntimeTerms, TheDocumentedLoopCompletes) {
  const std::string command = std::string("bash ") + BRACHIO_SOURCE_DIR + "/examples/identify-and-redesign.sh " +
                              BRACHIO_CLI + " " + (work_ / "loop").string() + " > " + (work_ / "loop.txt").string() +
                              " 2>&1";
  const int status = std::system(command.c_str());
  const std::string out = ReadText(work_ / "loop.txt");
  ASSERT_EQ(status, 0) << out;
  EXPECT_NE(out.find("the redesign on the identified model completes 3 rungs where the Table 1 design missed"),
            std::string::npos)
      << out;
}

}  // namespace
