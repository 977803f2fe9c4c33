// `brachio design swingup`, `brachio map swingup` and the swing-up capture-map study end to end:
// each test runs the built binary (BRACHIO_CLI) in a fresh directory and checks its exit code,
// stdout, stderr and the files it leaves. Numbers the binary prints are checked against
// independent in-process simulations (brachio::sim::Simulate with the law built directly).
//
// Project standard for bad input: exactly one stderr line `error: <file or flag>: ...`, exit
// code 2, and no output file (not even a temporary) left behind. "Not capture-consistent" is a
// result, exit 1.
#include <gtest/gtest.h>

#include "cli_harness.h"

#include <memory>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/design/swingup.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"

namespace {

namespace fs = std::filesystem;
using brachio::testing::Args;
using brachio::testing::Data;
using brachio::testing::Quote;
using brachio::testing::ReadText;
using brachio::testing::WriteText;
using RunResult = brachio::testing::CliResult;
using Result = brachio::testing::CliResult;
using brachio::model::State;
using brachio::model::Vector2;

// ω of the ladder design for swingup-tuned at 0.6 m (brachio design ladder), 3.3353577 rad/s.
constexpr double kLadderOmega = 3.3353577;





using Csv = brachio::testing::CsvText;
using brachio::testing::ParseCsv;

// The swing-up run the CLI describes (swingup-tuned, d = 0.6 m, kick θ̇ = 0.5 rad/s, 2 cm,
// 15 s, both bars, rtol 1e-9), simulated independently of the design layer.
struct Rollout {
  bool captured = false;
  double capture_time = 0.0;
  int side = 0;
  double min_miss = 0.0;
  double capture_speed = 0.0;
  double peak_voltage = 0.0;
  double peak_elbow_speed = 0.0;
};

// The kick: the CLI's default ideal impulse to 0.5 rad/s, or (pulse_duration > 0) a voltage
// pulse; a config is designed with a pulse toward the bar ahead only (front_only).
Rollout Independent(double omega, double ke, double ratio, double pulse_voltage = 0.0, double pulse_duration = 0.0,
                    bool front_only = false) {
  static const brachio::model::RobotModel m = brachio::model::LoadModel("swingup-tuned");
  const auto law = std::make_shared<brachio::control::LawVoltage>(brachio::control::TargetDynamicsLaw(
      m.parameters, brachio::control::TargetDynamics::SwingUp(omega, ke, ratio)));
  brachio::sim::SimulationOptions o;
  o.t_final = 15.0;
  o.integrator.rtol = o.integrator.atol = 1e-9;
  o.output_rate = 100.0;
  o.bars = {Vector2(0.6, 0.0)};
  if (!front_only) o.bars.push_back(Vector2(-0.6, 0.0));
  o.capture_tolerance = 0.02;
  o.theta2_limit = m.limits.theta2;
  const bool pulse = pulse_duration > 0.0;
  const State x0 = pulse ? State::Zero() : brachio::sim::ApplyElbowImpulse(m.parameters, State::Zero(), 0.5);
  const brachio::control::PulseThen kicked(pulse_voltage, pulse_duration > 0.0 ? pulse_duration : 1.0, law);
  const brachio::control::VoltageSource& source = pulse ? static_cast<const brachio::control::VoltageSource&>(kicked)
                                                        : static_cast<const brachio::control::VoltageSource&>(*law);
  const brachio::sim::SimulationResult r = brachio::sim::Simulate(m.parameters, source, x0, o);
  EXPECT_TRUE(r.ok()) << r.message;
  Rollout out;
  out.min_miss = *std::min_element(r.closest_approach.begin(), r.closest_approach.end());  // one bar or two
  out.peak_voltage = r.peak_voltage;
  out.peak_elbow_speed = r.peak_elbow_speed;
  if (const brachio::sim::Event* c = r.FirstCapture()) {
    out.captured = true;
    out.capture_time = c->t;
    out.side = c->index == 0 ? 1 : -1;
    out.capture_speed = c->gripper_velocity.norm();
  }
  return out;
}

class SwingUpCli : public brachio::testing::CliTest {
 protected:



  nlohmann::json Json(const RunResult& r) {
    try {
      return nlohmann::json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << r;
      return {};
    }
  }

  // A run that must be rejected as bad input: exit 2, one `error:` line naming `flag`, nothing
  // on stdout, and the work directory still empty (no output file, no temporary).
  void ExpectBadInput(const Args& args, const std::string& flag) {
    const RunResult r = Run(args);
    brachio::testing::ExpectBadInputResult(r, {flag});
    EXPECT_TRUE(WorkFiles().empty()) << "files left behind, first: " << WorkFiles().front() << "\n" << r;
    std::error_code ignored;
    for (const auto& name : WorkFiles()) fs::remove_all(work_ / name, ignored);
  }

};

const Args kDesign = {"design", "swingup", "--model", "swingup-tuned"};
const Args kMap = {"map", "swingup", "--model", "swingup-tuned"};

Args With(Args base, const Args& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

// --- design swingup: one design -------------------------------------------------------------

// K_e = 0.03 with the default R = 1.1: the exit code follows the capture-consistent flag (0
// if it is, 1 if not; never 0 without a capture), the JSON has every documented key, and the
// numbers agree with an independent simulation (1e-9: same settings, same events).
TEST_F(SwingUpCli, DesignOneEvaluationJson) {
  const RunResult r = Run(With(kDesign, {"--ke", "0.03", "--json"}));
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r;
  const nlohmann::json j = Json(r);
  for (const char* key : {"ke", "energy_ratio", "omega", "captured", "capture_time", "side", "swings", "min_miss",
                          "capture_speed", "peak_voltage", "peak_elbow_speed", "status", "solve_seconds"}) {
    EXPECT_TRUE(j.contains(key)) << key << "\n" << r;
  }
  ASSERT_TRUE(j["captured"].is_boolean());
  EXPECT_EQ(r.exit_code == 0, j["capture_consistent"].get<bool>()) << r;
  if (!j["captured"].get<bool>()) {
    EXPECT_EQ(r.exit_code, 1) << r;
    EXPECT_TRUE(j["capture_time"].is_null());
    EXPECT_TRUE(j["capture_speed"].is_null());
    EXPECT_EQ(j["side"], "none");
  }
  EXPECT_EQ(j["status"], r.exit_code == 0 ? "converged" : "no_solution");
  EXPECT_EQ(j["ke"].get<double>(), 0.03);
  EXPECT_EQ(j["energy_ratio"].get<double>(), 1.1);  // the documented default R
  EXPECT_NEAR(j["omega"].get<double>(), kLadderOmega, 1e-6);
  EXPECT_GE(j["solve_seconds"].get<double>(), 0.0);
  EXPECT_TRUE(r.err.empty()) << r;
  EXPECT_TRUE(WorkFiles().empty());  // no -o: nothing written

  const Rollout ind = Independent(j["omega"].get<double>(), 0.03, 1.1);
  EXPECT_EQ(j["captured"].get<bool>(), ind.captured);
  EXPECT_NEAR(j["min_miss"].get<double>(), ind.min_miss, 1e-9);
  EXPECT_NEAR(j["peak_voltage"].get<double>(), ind.peak_voltage, 1e-9);
  EXPECT_NEAR(j["peak_elbow_speed"].get<double>(), ind.peak_elbow_speed, 1e-9);
  std::printf("[measured] --ke 0.03: exit %d, captured %d, min_miss %.6f m (independent %.6f m)\n", r.exit_code,
              j["captured"].get<bool>() ? 1 : 0, j["min_miss"].get<double>(), ind.min_miss);
}

// A capturing design: exit 0, capture time, side and speed match the independent run. These gains
// (the time search's with the whole drive) peak at 12.565 of 12.566 rad/s, so they are
// capture-consistent only with --limit-margin 1 (the default 0.9 refuses them: exit 1).
TEST_F(SwingUpCli, DesignCapturingEvaluationMatchesAnIndependentRun) {
  const RunResult refused = Run(With(kDesign, {"--ke", "0.2374", "--energy-ratio", "1.0569", "--json"}));
  EXPECT_EQ(refused.exit_code, 1) << refused;
  EXPECT_FALSE(Json(refused)["capture_consistent"].get<bool>());
  const RunResult r = Run(With(kDesign, {"--ke", "0.2374", "--energy-ratio", "1.0569", "--limit-margin", "1", "--json"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json j = Json(r);
  const Rollout ind = Independent(j["omega"].get<double>(), 0.2374, 1.0569);
  ASSERT_TRUE(ind.captured);
  EXPECT_TRUE(j["captured"].get<bool>());
  EXPECT_NEAR(j["capture_time"].get<double>(), ind.capture_time, 1e-9);
  EXPECT_NEAR(j["capture_speed"].get<double>(), ind.capture_speed, 1e-7);
  EXPECT_EQ(j["side"], ind.side > 0 ? "front" : "rear");
}

// What is designed is what runs: a config needs the voltage-pulse kick the runtime applies, so
// a design kicked by the ideal impulse writes none (bad input, nothing left behind).
TEST_F(SwingUpCli, ImpulseKickedDesignWritesNoConfig) {
  const RunResult r = Run(With(kDesign, {"--ke", "0.2374", "--energy-ratio", "1.0569", "-o", "e.yaml"}));
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_EQ(r.err.rfind("error: --output: ", 0), 0u) << r;
  EXPECT_FALSE(fs::exists(work_ / "e.yaml")) << r;
  EXPECT_TRUE(WorkFiles().empty()) << r;
}

// A design that does not capture: exit 1 and no config written even with -o.
TEST_F(SwingUpCli, DesignNotCapturingWritesNothing) {
  const RunResult r = Run(With(kDesign, {"--ke", "0.03", "--kick-voltage", "1", "--kick-duration", "0.05", "-o", "c.yaml"}));
  const Rollout ind = Independent(kLadderOmega, 0.03, 1.1, 1.0, 0.05, true);
  ASSERT_FALSE(ind.captured) << "precondition: K_e 0.03 must not capture (independent run)";
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_FALSE(fs::exists(work_ / "c.yaml")) << r;
  EXPECT_TRUE(WorkFiles().empty()) << r;
}

// --- design swingup --search ----------------------------------------------------------------

// The time search (about 1.5 s): exit 0, a config with law kind swingup that `config check`
// accepts, holding the gains the JSON reports; the design captures in an independent run.
TEST_F(SwingUpCli, SearchWritesACheckedConfig) {
  const RunResult r = Run(With(kDesign, {"--search", "--kick-voltage", "3", "--kick-duration", "0.1", "-o", "c.yaml", "--json"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json j = Json(r);
  EXPECT_EQ(j["status"], "converged");
  EXPECT_EQ(j["objective"], "time");
  EXPECT_TRUE(j["captured"].get<bool>());
  EXPECT_TRUE(j["capture_consistent"].get<bool>());
  for (const char* key : {"refined", "exact_capture_time", "exact_capture_error", "global", "screen", "local", "refinement",
                          "rollouts"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["screen"]["cells"], brachio::design::kScreenKe * brachio::design::kScreenRatio);
  EXPECT_EQ(j["local"]["starts"], 4);  // the global pass's point and the screen's 3 cells
  const double ke = j["ke"].get<double>(), ratio = j["energy_ratio"].get<double>();
  EXPECT_GE(ke, 0.01);  // the default search box
  EXPECT_LE(ke, 1.5);
  EXPECT_GE(ratio, 0.9);
  EXPECT_LE(ratio, 1.3);
  if (j["refined"].get<bool>()) {
    EXPECT_LE(j["exact_capture_error"].get<double>(), 1e-6);
  } else {
    EXPECT_TRUE(j["exact_capture_error"].is_null());
  }

  const std::string text = ReadText(work_ / "c.yaml");
  ASSERT_FALSE(text.empty()) << r;
  EXPECT_NE(text.find("kind: swingup"), std::string::npos) << text;
  const RunResult check = Run({"config", "check", "c.yaml"});
  EXPECT_EQ(check.exit_code, 0) << check;
  EXPECT_NE(check.out.find("swing-up"), std::string::npos) << check;
  const brachio::config::ControllerConfig c = brachio::config::LoadConfig((work_ / "c.yaml").string());
  ASSERT_TRUE(c.swingup.has_value());
  EXPECT_EQ(std::string(c.LawKind()), "swingup");
  const auto& gains = std::get<brachio::config::SwingUpLawConfig>(*c.swingup);
  EXPECT_EQ(gains.ke, ke);  // full precision round trip
  EXPECT_EQ(gains.energy_ratio, ratio);
  EXPECT_NEAR(gains.omega, kLadderOmega, 1e-6);
  ASSERT_EQ(c.rungs.size(), 1u);
  EXPECT_EQ(c.ladder.spacing(), 0.6);

  EXPECT_EQ(gains.kick.voltage, 3.0);  // the kick the design used travels with the gains
  EXPECT_EQ(gains.kick.duration, 0.1);
  const Rollout ind = Independent(gains.omega, ke, ratio, 3.0, 0.1, true);
  ASSERT_TRUE(ind.captured);
  EXPECT_NEAR(j["capture_time"].get<double>(), ind.capture_time, 1e-9);
  EXPECT_LE(ind.peak_voltage, c.model.limits.voltage);
  EXPECT_LE(ind.peak_elbow_speed, c.model.limits.elbow_speed);
  std::printf("[measured] search: K_e %.6g R %.6g t_c %.4f s in %.2f s, refined %s; %s\n", ke, ratio,
              ind.capture_time, r.seconds, j["refined"].dump().c_str(), j["message"].get<std::string>().c_str());
}

// --- map swingup ----------------------------------------------------------------------------

// A 10 x 6 grid: the CSV has the documented columns and 60 rows in K_e-major order on the
// linspace grid; every row agrees with an independent simulation of that design (1e-9).
TEST_F(SwingUpCli, MapWritesTheGrid) {
  const RunResult r = Run(With(kMap, {"--ke", "0.01:1.5:10", "--energy-ratio", "0.9:1.3:6", "-o", "m.csv", "--json"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json j = Json(r);
  EXPECT_EQ(j["rollouts"].get<int>(), 60);
  ASSERT_TRUE(j.contains("wall_seconds"));
  EXPECT_GE(j["wall_seconds"].get<double>(), 0.0);
  const double omega = j["omega"].get<double>();
  EXPECT_NEAR(omega, kLadderOmega, 1e-6);

  // Cells with no value (no capture: no capture time or speed) are empty, never "nan".
  const Csv csv = ParseCsv(ReadText(work_ / "m.csv"), /*numeric=*/false);
  const std::vector<std::string> first = {"ke", "energy_ratio", "captured", "capture_time", "min_miss",
                                          "capture_speed", "swings"};
  ASSERT_GE(csv.header.size(), first.size());
  EXPECT_TRUE(std::equal(first.begin(), first.end(), csv.header.begin()));
  ASSERT_EQ(csv.rows.size(), 60u);
  const int c_ke = csv.Column("ke"), c_r = csv.Column("energy_ratio"), c_cap = csv.Column("captured"),
            c_t = csv.Column("capture_time"), c_miss = csv.Column("min_miss"), c_speed = csv.Column("capture_speed"),
            c_sw = csv.Column("swings");
  int captured = 0;
  double worst_t = 0.0, worst_miss = 0.0;
  for (int i = 0; i < 10; ++i) {
    for (int k = 0; k < 6; ++k) {
      const auto& row = csv.rows[static_cast<std::size_t>(i * 6 + k)];
      const double ke = 0.01 + (1.5 - 0.01) * i / 9.0, ratio = 0.9 + (1.3 - 0.9) * k / 5.0;
      EXPECT_NEAR(row[static_cast<std::size_t>(c_ke)], ke, 1e-12);
      EXPECT_NEAR(row[static_cast<std::size_t>(c_r)], ratio, 1e-12);
      const Rollout ind = Independent(omega, row[static_cast<std::size_t>(c_ke)], row[static_cast<std::size_t>(c_r)]);
      SCOPED_TRACE("row " + std::to_string(i * 6 + k));
      EXPECT_EQ(row[static_cast<std::size_t>(c_cap)], ind.captured ? 1.0 : 0.0);
      EXPECT_NEAR(row[static_cast<std::size_t>(c_miss)], ind.min_miss, 1e-9);
      worst_miss = std::max(worst_miss, std::abs(row[static_cast<std::size_t>(c_miss)] - ind.min_miss));
      EXPECT_GE(row[static_cast<std::size_t>(c_sw)], 0.0);
      if (ind.captured) {
        ++captured;
        EXPECT_NEAR(row[static_cast<std::size_t>(c_t)], ind.capture_time, 1e-9);
        EXPECT_NEAR(row[static_cast<std::size_t>(c_speed)], ind.capture_speed, 1e-7);
        EXPECT_GE(row[static_cast<std::size_t>(c_sw)], 1.0);  // at least the catching swing
        worst_t = std::max(worst_t, std::abs(row[static_cast<std::size_t>(c_t)] - ind.capture_time));
      } else {
        const auto& cells = csv.cells[static_cast<std::size_t>(i * 6 + k)];
        EXPECT_EQ(cells[static_cast<std::size_t>(c_t)], "");
        EXPECT_EQ(cells[static_cast<std::size_t>(c_speed)], "");
      }
    }
  }
  EXPECT_EQ(j["captured"].get<int>(), captured);
  std::printf("[measured] map 10x6: %d captured; CSV vs independent: worst |dt_c| %.2e s, worst |dmiss| %.2e m\n",
              captured, worst_t, worst_miss);
}

// --- bad input ------------------------------------------------------------------------------

TEST_F(SwingUpCli, BadDesignInput) {
  ExpectBadInput(With(kDesign, {"--ke", "0", "-o", "c.yaml"}), "--ke");
  ExpectBadInput(With(kDesign, {"--ke", "-1", "-o", "c.yaml"}), "--ke");
  ExpectBadInput(With(kDesign, {"--ke", "abc", "-o", "c.yaml"}), "--ke");
  ExpectBadInput(With(kDesign, {"--ke", "nan", "-o", "c.yaml"}), "--ke");
  ExpectBadInput(With(kDesign, {"--ke", "0.2", "--energy-ratio", "0", "-o", "c.yaml"}), "--energy-ratio");
  ExpectBadInput(With(kDesign, {"--ke", "0.2", "--spacing", "1.5", "-o", "c.yaml"}), "--spacing");
  ExpectBadInput(With(kDesign, {"--ke", "0.2", "--spacing", "0", "-o", "c.yaml"}), "--spacing");
  ExpectBadInput(With(kDesign, {"--ke", "0.2", "--kick-speed", "0", "-o", "c.yaml"}), "--kick-speed");
  ExpectBadInput(With(kDesign, {"--search", "--objective", "foo", "-o", "c.yaml"}), "--objective");
  ExpectBadInput(With(kDesign, {"--search", "--ke", "0.2", "-o", "c.yaml"}), "--search");
  ExpectBadInput(With(kDesign, {"-o", "c.yaml"}), "--ke");  // neither --ke nor --search
  ExpectBadInput(With(kDesign, {"--search", "--ke-range", "1:0.5", "-o", "c.yaml"}), "--ke-range");
  ExpectBadInput(With(kDesign, {"--ke", "0.2", "--side", "left", "-o", "c.yaml"}), "--side");
  ExpectBadInput(With(kDesign, {"--ke", "0.2", "--tolerance", "0", "-o", "c.yaml"}), "--tolerance");
  ExpectBadInput(With(kDesign, {"--ke", "0.2374", "--energy-ratio", "1.0569", "-o", "nodir/c.yaml"}), "--output");
}

TEST_F(SwingUpCli, BadMapInput) {
  const Args grid = {"--energy-ratio", "0.9:1.3:3", "-o", "m.csv"};
  ExpectBadInput(With(kMap, With({"--ke", "1:0.5:5"}, grid)), "--ke");
  ExpectBadInput(With(kMap, With({"--ke", "abc"}, grid)), "--ke");
  ExpectBadInput(With(kMap, With({"--ke", "0.1:1:1"}, grid)), "--ke");    // N < 2
  ExpectBadInput(With(kMap, With({"--ke", "0.1:1:2.5"}, grid)), "--ke");  // N not an integer
  ExpectBadInput(With(kMap, With({"--ke", "0:1:5"}, grid)), "--ke");      // K_e must be > 0
  ExpectBadInput(With(kMap, With({"--ke", "0.1:1:3", "-j", "0"}, grid)), "-j");
  ExpectBadInput(With(kMap, With({"--ke", "0.1:1:3", "--spacing", "1.5"}, grid)), "--spacing");
  ExpectBadInput(With(kMap, With({"--ke", "0.1:1:3", "--kick-speed", "0"}, grid)), "--kick-speed");
  ExpectBadInput(With(kMap, {"--ke", "0.1:1:3", "--energy-ratio", "0:1.3:3", "-o", "m.csv"}), "--energy-ratio");
  ExpectBadInput(With(kMap, {"--ke", "0.1:1:3", "--energy-ratio", "0.9:1.3:3", "-o", "nodir/m.csv"}), "--output");
  ExpectBadInput(With(kMap, With({"--ke", "0.1:1:3", "--plot", "m.txt"}, grid)), "--plot");
}

// --- the study ------------------------------------------------------------------------------

// studies/swingup-capture-map.yaml (60 x 41 designs, about 4 s here): exit 0, the CSV with
// 2460 rows over the 60 x 41 grid, and a manifest recording them.
TEST_F(SwingUpCli, CaptureMapStudy) {
  const std::string study = std::string(BRACHIO_SOURCE_DIR) + "/studies/swingup-capture-map.yaml";
  const RunResult r = Run({"study", study, "-o", "out"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const Csv csv = ParseCsv(ReadText(work_ / "out" / "swingup-capture-map.csv"), /*numeric=*/false);  // no capture: empty cells
  ASSERT_EQ(csv.rows.size(), 60u * 41u);
  std::set<double> ke, ratio;
  for (const auto& row : csv.rows) {
    ke.insert(row[static_cast<std::size_t>(csv.Column("ke"))]);
    ratio.insert(row[static_cast<std::size_t>(csv.Column("energy_ratio"))]);
  }
  EXPECT_EQ(ke.size(), 60u);
  EXPECT_EQ(ratio.size(), 41u);
  EXPECT_NEAR(*ke.begin(), 0.01, 1e-12);
  EXPECT_NEAR(*ke.rbegin(), 1.5, 1e-12);
  EXPECT_NEAR(*ratio.begin(), 0.9, 1e-12);
  EXPECT_NEAR(*ratio.rbegin(), 1.3, 1e-12);
  ASSERT_TRUE(fs::exists(work_ / "out" / "manifest.json")) << r;
  const nlohmann::json m = nlohmann::json::parse(ReadText(work_ / "out" / "manifest.json"));
  EXPECT_EQ(m["study"], "swingup-capture-map");
  EXPECT_EQ(m["command_kind"], "map-swingup");
  EXPECT_EQ(m["points"].get<int>(), 2460);
  const auto outputs = m["outputs"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(outputs.begin(), outputs.end(), "swingup-capture-map.csv"), outputs.end());
  EXPECT_NEAR(m["series"][0]["omega"].get<double>(), kLadderOmega, 1e-6);
  std::printf("[measured] study: %.2f s wall, %d capture-consistent of 2460\n", r.seconds,
              m["series"][0]["capture_consistent"].get<int>());
}

}  // namespace
