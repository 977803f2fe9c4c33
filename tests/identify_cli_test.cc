// brachio identify end to end: logs made by `brachio run` (sensor noise, encoder quantisation,
// drive limits) from a perturbed plant, the fit's coverage over seeds, the redesign on the
// identified model, the report, and the shipped AcroMonk model.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "cli_harness.h"

namespace {

namespace fs = std::filesystem;
using brachio::testing::ReadText;
using brachio::testing::WriteText;

// Table 1 with m2 +8 %, lc2 −5 %, c2 = 0.62 N·m, d1 = 0.03 N·m·s/rad: the robot the user has,
// not the one in the book.
struct Truth {
  double m2 = 1.232 * 1.08, lc2 = 0.333 * 0.95, I1 = 0.09, I2 = 0.033, d1 = 0.03, d2 = 0.14, c1 = 0.02, c2 = 0.62;
  double Of(const std::string& n) const {
    if (n == "m2") return m2;
    if (n == "lc2") return lc2;
    if (n == "I1") return I1;
    if (n == "I2") return I2;
    if (n == "d1") return d1;
    if (n == "d2") return d2;
    if (n == "c1") return c1;
    return c2;
  }
};

std::string Replace(std::string text, const std::string& field, const std::string& value) {
  const std::regex line("\n  " + field + ": [^ ]+");
  return std::regex_replace(text, line, "\n  " + field + ": " + value, std::regex_constants::format_first_only);
}

class IdentifyCli : public brachio::testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    std::string model = ReadText(std::string(BRACHIO_SOURCE_DIR) + "/problems/models/table1.yaml");
    model = std::regex_replace(model, std::regex("model: [^\n]+"), "model: perturbed", std::regex_constants::format_first_only);
    model = Replace(model, "m2", "1.33056");
    model = Replace(model, "lc2", "0.31635");
    model = Replace(model, "c2", "0.62");
    model = Replace(model, "d1", "0.03");
    WriteText(work_ / "perturbed.yaml", model);
    ASSERT_EQ(Run({"design", "ladder", "--model", "table1", "--spacing", "0.6", "-o", "ladder.yaml"}).exit_code, 0);
  }
  // The JSON a command printed; exit 1 (a task that did not complete) is an outcome, not an error.
  nlohmann::json Json(const brachio::testing::CliResult& r) {
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r;
    return nlohmann::json::parse(r.out, nullptr, false);
  }
};

TEST_F(IdentifyCli, RecoversAPerturbedPlantFromRunLogsAndTheRedesignCompletes) {
  const Truth truth;
  int within2 = 0, within3 = 0, estimates = 0;
  std::vector<std::string> logs;
  for (int seed = 1; seed <= 6; ++seed) {
    const std::string log = "run" + std::to_string(seed) + ".csv";
    // The Table 1 design on the perturbed robot: it misses the first bar (the run ends there).
    const nlohmann::json run = Json(Run({"run", "ladder.yaml", "--robot", "sim", "--model", "perturbed.yaml", "--rungs", "10",
                                         "--seed", std::to_string(seed), "--log", log, "--json"}));
    EXPECT_LT(run["rungs_completed"].get<int>(), 10) << run.dump();
    logs.push_back(log);
    const nlohmann::json fit = Json(Run({"identify", log, "--model", "table1", "--fit", "m2,lc2,I1,I2,d1,d2,c1,c2", "--json"}));
    // "at bound" when a friction the logs hardly see ends on 0 (c1 for seed 2): the row says which.
    ASSERT_TRUE(fit["status"] == "converged" || fit["status"] == "at bound") << fit.dump(2);
    if (fit["status"] == "at bound") {
      int flagged = 0;
      for (const auto& p : fit["parameters"]) flagged += p["at_bound"].get<bool>() || p["implausible"].get<bool>();
      EXPECT_GE(flagged, 1) << fit.dump(2);
    }
    for (const auto& p : fit["parameters"]) {
      if (!p["determined"].get<bool>()) continue;
      const std::string name = p["name"];
      const double z = (p["value"].get<double>() - truth.Of(name)) / p["sigma"].get<double>();
      ++estimates;
      within2 += std::abs(z) <= 2.0;
      within3 += std::abs(z) <= 3.0;
      // The elbow's parameters, which the ladder design depends on most, within 3 σ every time.
      if (name == "m2" || name == "lc2" || name == "I2" || name == "d2" || name == "c2") {
        EXPECT_LE(std::abs(z), 3.0) << "seed " << seed << " " << name << " = " << p["value"] << " ± " << p["sigma"];
      }
    }
  }
  // Coverage over these six seeds: 35 of 44 determined estimates within 2 σ, 44 within 3 σ (37
  // and 44 with the two stages' former separate solvers)
  // (a Gaussian gives 95 and 99.7 %; over ten seeds 79 and 96 %: the pivot's I1, d1 and c1 are
  // biased by the estimator's gyro drift).
  ASSERT_GE(estimates, 36);
  EXPECT_GE(within2, 0.75 * estimates) << within2 << " of " << estimates;
  EXPECT_GE(within3, 0.90 * estimates) << within3 << " of " << estimates;

  // Identified from all six logs, redesigned, and run on the perturbed robot: it completes.
  brachio::testing::Args args = {"identify"};
  args.insert(args.end(), logs.begin(), logs.end());
  for (const char* a : {"--model", "table1", "--fit", "m2,lc2,I1,I2,d1,d2,c1,c2", "-o", "identified.yaml", "--report", "report"})
    args.push_back(a);
  const brachio::testing::CliResult identified = Run(args);
  ASSERT_EQ(identified.exit_code, 0) << identified;
  for (const char* f : {"identified.yaml", "report/parameters.csv", "report/correlation.csv", "report/fit-1.csv"})
    EXPECT_TRUE(fs::exists(work_ / f)) << f;
  const std::string model = ReadText(work_ / "identified.yaml");
  EXPECT_NE(model.find("log 1 sha256"), std::string::npos);
  ASSERT_EQ(Run({"design", "ladder", "--model", "identified.yaml", "--spacing", "0.6", "-o", "redesigned.yaml"}).exit_code, 0);
  for (int seed = 21; seed <= 23; ++seed) {
    const nlohmann::json before = Json(Run({"run", "ladder.yaml", "--robot", "sim", "--model", "perturbed.yaml", "--rungs", "3",
                                            "--seed", std::to_string(seed), "--json"}));
    const nlohmann::json after = Json(Run({"run", "redesigned.yaml", "--robot", "sim", "--model", "perturbed.yaml", "--rungs",
                                           "3", "--seed", std::to_string(seed), "--json"}));
    EXPECT_NE(before["outcome"], "completed") << before.dump();
    EXPECT_EQ(after["outcome"], "completed") << after.dump();
  }
}

TEST_F(IdentifyCli, ReportsWhatTheLogsCannotDetermine) {
  ASSERT_EQ(Run({"run", "ladder.yaml", "--robot", "sim", "--model", "perturbed.yaml", "--log", "run.csv"}).exit_code, 1);
  // m1 and lc1 enter only as m1·lc1 and m1·lc1² + I1, and with K fitted and no joint-1 torque
  // the whole model only up to scale: `all` must say so, not return numbers for them.
  const nlohmann::json fit = Json(Run({"identify", "run.csv", "--model", "table1", "--fit", "all", "--no-refine", "--json"}));
  ASSERT_GE(fit["undetermined"].size(), 2u) << fit.dump(2);
  std::string all;
  for (const auto& u : fit["undetermined"]) all += u.get<std::string>() + "\n";
  EXPECT_NE(all.find("cannot separate"), std::string::npos) << all;
  for (const auto& p : fit["parameters"]) {
    if (p["name"] == "m1" || p["name"] == "lc1" || p["name"] == "K") {
      EXPECT_FALSE(p["determined"].get<bool>()) << p.dump();
    }
  }
}

// A run log with the default --fit: the model's overall scale is undetermined (K fitted, no
// joint-1 torque), and every σ it leaves undetermined is said in words in every output (text,
// JSON with a reason, the report's CSV, the model's provenance), never as "nan".
TEST_F(IdentifyCli, AnUndeterminedSigmaIsSaidInWords) {
  ASSERT_EQ(Run({"run", "ladder.yaml", "--robot", "sim", "--log", "run.csv"}).exit_code, 0);
  const brachio::testing::CliResult text =
      Run({"identify", "run.csv", "--model", "table1", "--report", "report", "-o", "identified.yaml"});
  ASSERT_EQ(text.exit_code, 0) << text;
  const brachio::testing::CliResult json = Run({"identify", "run.csv", "--model", "table1", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json;
  const std::string csv = ReadText(work_ / "report/parameters.csv"), yaml = ReadText(work_ / "identified.yaml"),
                    summary = ReadText(work_ / "report/summary.json");
  for (const auto& [what, output] : std::vector<std::pair<std::string, std::string>>{
           {"text", text.out}, {"json", json.out}, {"parameters.csv", csv}, {"identified.yaml", yaml}, {"summary.json", summary}}) {
    std::smatch found;
    EXPECT_FALSE(std::regex_search(output, found, std::regex("\\b-?(nan|inf)\\b", std::regex::icase)))
        << what << ": '" << found.str() << "' at " << found.position() << ":\n" << output;
    EXPECT_NE(output.find("undetermined"), std::string::npos) << what << ":\n" << output;
  }
  EXPECT_NE(text.out.find("the model's overall scale"), std::string::npos) << text;
  const nlohmann::json j = Json(json);
  int undetermined = 0;
  for (const char* table : {"parameters", "base_parameters"}) {
    for (const auto& p : j[table]) {
      if (p["determined"].get<bool>()) {
        EXPECT_TRUE(p["sigma"].is_number()) << p.dump();
        continue;
      }
      ++undetermined;
      EXPECT_TRUE(p["sigma"].is_null()) << p.dump();
      EXPECT_NE(p.value("sigma_reason", "").find("undetermined"), std::string::npos) << p.dump();
    }
  }
  // m2, I2 and lc2 carry the scale (and the base parameters they enter with m2 alone).
  EXPECT_GE(undetermined, 3) << j.dump(2);
  EXPECT_NE(csv.find("m2,1.232,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",undetermined,0,\n"), std::string::npos) << csv;
}

// A priors file and the same priors as flags give the same fit: the prior's parameter flagged,
// the fixed ones held exactly and named in the text, the JSON and the model's provenance.
TEST_F(IdentifyCli, APriorsFileIsTheFlagsInAFile) {
  ASSERT_EQ(Run({"run", "ladder.yaml", "--robot", "sim", "--model", "perturbed.yaml", "--log", "run.csv"}).exit_code, 1);
  WriteText(work_ / "priors.yaml", "priors:\n  m2: {value: 1330 g, sigma: 10 g}\nfixed:\n  d1: 0.03 N*m*s/rad\n");
  const brachio::testing::Args fit = {"identify", "run.csv", "--model", "table1", "--fit", "m2,lc2,I2,d1,d2,c2", "--json"};
  brachio::testing::Args with_file = fit, with_flags = fit;
  for (const char* a : {"--priors", "priors.yaml", "-o", "identified.yaml"}) with_file.push_back(a);
  for (const char* a : {"--prior", "m2=1.33kg±0.01kg", "--fix", "d1=0.03"}) with_flags.push_back(a);
  const nlohmann::json a = Json(Run(with_file)), b = Json(Run(with_flags));
  ASSERT_TRUE(a.is_object() && b.is_object());
  EXPECT_EQ(a["parameters"], b["parameters"]);
  for (const auto& p : a["parameters"]) {
    EXPECT_EQ(p["fixed"].get<bool>(), p["name"] == "d1") << p.dump();
    EXPECT_EQ(p["prior"].get<bool>(), p["name"] == "m2") << p.dump();
    if (p["name"] == "d1") EXPECT_EQ(p["value"].get<double>(), 0.03);
    if (p["name"] == "m2") EXPECT_LE(p["sigma"].get<double>(), 0.01);
  }
  const std::string model = ReadText(work_ / "identified.yaml");
  EXPECT_NE(model.find("\"fixed d1\": \"0.03 (base 0.02)\""), std::string::npos) << model;
  EXPECT_NE(model.find("\"prior m2\": \"1.33 +/- 0.01 (SI)\""), std::string::npos) << model;
}

TEST_F(IdentifyCli, TheShippedAcroMonkModelIsReproducedByItsCommand) {
  const fs::path data = fs::path(BRACHIO_SOURCE_DIR) / "../shared/data/acromonk/ZB_pd_1x.csv";
  if (!fs::exists(data)) GTEST_SKIP() << "the AcroMonk recordings are not at ../shared/data";
  const brachio::testing::CliResult r = brachio::testing::RunProgram(
      "/usr/bin/env", BRACHIO_SOURCE_DIR, capture_,
      {std::string("BRACHIO=") + BRACHIO_CLI, std::string(BRACHIO_SOURCE_DIR) + "/scripts/identify-acromonk", work_.string(),
       (work_ / "report").string()});
  ASSERT_EQ(r.exit_code, 0) << r;
  const auto parameters = [](const std::string& text) { return text.substr(text.find("\nparameters:")); };
  EXPECT_EQ(parameters(ReadText(work_ / "acromonk-identified.yaml")),
            parameters(ReadText(fs::path(BRACHIO_SOURCE_DIR) / "problems/models/acromonk-identified.yaml")));
  EXPECT_TRUE(fs::exists(work_ / "report/fit-1.csv"));
  // The added terms, each with the held-out errors with and without it: every second window held
  // out, both the armature and link 2's offset lower them (measured: θ2 0.047 vs 0.053 and 0.048
  // rad, elbow torque 0.181 vs 0.189 and 0.184 N*m).
  const nlohmann::json summary = nlohmann::json::parse(ReadText(work_ / "report/summary.json"));
  const nlohmann::json& terms = summary["term_support"]["terms"];
  ASSERT_EQ(terms.size(), 2u) << summary["term_support"].dump(2);
  EXPECT_EQ(terms[0]["term"], "Ia");
  EXPECT_EQ(terms[1]["term"], "e2");
  for (const nlohmann::json& t : terms) {
    EXPECT_LT(t["theta2_rms_with"].get<double>(), t["theta2_rms_without"].get<double>()) << t.dump();
    EXPECT_LT(t["elbow_torque_rms_with"].get<double>(), t["elbow_torque_rms_without"].get<double>()) << t.dump();
    EXPECT_TRUE(t["supported"].get<bool>()) << t.dump();
  }
  // d1 ends on its bound 0: the file says so, and does not say "converged".
  const std::string shipped = ReadText(fs::path(BRACHIO_SOURCE_DIR) / "problems/models/acromonk-identified.yaml");
  EXPECT_NE(shipped.find("\"status\": \"at bound\""), std::string::npos);
  EXPECT_NE(shipped.find("at bound: d1 = 0 N*m*s/rad is on its lower bound"), std::string::npos);
  EXPECT_EQ(summary["status"], "at bound");
  for (const auto& p : summary["parameters"])
    EXPECT_EQ(p["at_bound"].get<bool>(), p["name"] == "d1") << p.dump();
}

}  // namespace
