// Tests of the controller config artefact (brachio::config), schema version 2: save → load round
// trips exactly (awkward doubles included, bars at different heights), the file states units,
// loading rejects every kind of bad input with an InputError naming the field, an invalid config
// is never written, and version 1 files (rungs with a spacing each) still load and are written
// back as version 2.
//
// The rejection tests mutate hand-written valid files (not ones produced by ConfigToYaml), one
// line at a time: tests/data/config_valid_v2.yaml (a regular 0.6 m ladder), the same with its
// bars listed at different heights (ListedText), and the version 1 tests/data/config_valid.yaml.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/config/controller_config.h"
#include "brachio/model/model_io.h"
#include "brachio/world/ladder.h"

namespace {

namespace fs = std::filesystem;
using brachio::InputError;
using brachio::config::ControllerConfig;
using brachio::config::Rung;
using brachio::config::RungArm;
using brachio::config::SwingUpLawConfig;
using brachio::world::Ladder;
using brachio::world::Point;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string Data(const std::string& name) { return std::string(BRACHIO_SOURCE_DIR) + "/tests/data/" + name; }

// The hand-written version 2 file: a regular ladder of 0.6 m, one rung of 3.36 rad/s.
std::string ValidText() {
  static const std::string text = ReadText(Data("config_valid_v2.yaml"));
  return text;
}
// The hand-written version 1 file: the same config with the spacing in its one rung.
std::string Version1Text() {
  static const std::string text = ReadText(Data("config_valid.yaml"));
  return text;
}

// `text` with the one occurrence of `from` replaced by `to` (fails the test if not exactly one).
std::string Replace(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the fixture";
  if (at == std::string::npos) return text;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "'" << from << "' occurs twice";
  return text.substr(0, at) + to + text.substr(at + from.size());
}

constexpr const char* kRegularLadder = "ladder:\n  spacing: 0.6 m\nrungs:\n  - omega: 3.36 rad/s\n";
// Bar 2 of the listed fixture, the line the bar rejections change.
constexpr const char* kBar2 = "    - {x: 1.2 m, y: 0.08 m}\n";

// The valid file with its four bars listed, at different heights (two rungs).
std::string ListedText() {
  return Replace(ValidText(), kRegularLadder,
                 std::string("ladder:\n  bars:\n    - {x: 0 m, y: 0 m}\n    - {x: 0.55 m, y: 0 m}\n") + kBar2 +
                     "    - {x: 1.75 m, y: -0.04 m}\nrungs:\n  - omega: 3.4 rad/s\n  - omega: 3.3 rad/s\n");
}

// The valid file with its optional sections: the robot description, the link, the validation.
constexpr const char* kOptionalSections =
    "robot:\n  description: \"robots/lab.yaml\"\n  description_sha256: \"5d41402abc4b2a76b9719d911017c592\"\n"
    "link:\n  authentication: shared-key\n  key_id: \"lab-1\"\n"
    "validation:\n  success: 0.97\n  lower: 0.93\n  upper: 0.99\n  samples: 200\n  seed: 1\n"
    "  mode: \"lock-step, sampled uncertainty\"\n  uncertainty: \"problems/uncertainty-paper.yaml\"\n"
    "  uncertainty_sha256: \"8f434346648f6b96df89dda901c5176b\"\n";
std::string WithOptionalSections(const std::string& text) {
  return Replace(text, "provenance:\n", std::string(kOptionalSections) + "provenance:\n");
}

ControllerConfig BaseConfig() {
  ControllerConfig c;
  c.model = brachio::model::LoadModel("table1");
  c.ladder = Ladder::Regular(0.6);
  c.rungs = {Rung{3.3587702432199618}};  // law kind ladder: no swing-up stage
  c.provenance.tool = "brachio 0.1.0";
  c.provenance.git_revision = "7278a663b245";
  c.provenance.created = "2026-12-13T01:57:34Z";
  // Characters YAML cares about: quotes, colon-space, '#', backslash, braces, non-ASCII.
  c.provenance.command = "brachio design ladder --spacing 0.6 -o 'my \"file\": #1 \\ {x}.yaml' (θ₂)";
  c.provenance.solver_status = "converged";
  c.provenance.residual = -2.669637907962343e-09;
  c.provenance.condition = "symmetric";
  return c;
}

// Bars listed at different heights, three rungs, every coordinate an awkward double (not a
// short decimal, one ulp off a short decimal, sums that do not round).
Ladder AwkwardBars() {
  const double x1 = 0.1 + 0.2;
  const double x2 = x1 + 1.0 / 3.0;
  const double x3 = x2 + std::nextafter(0.6, 0.0);
  const double x4 = x3 + 0.55;
  return Ladder::FromBars({{0.0, 0.0}, {x1, 0.0}, {x2, 0.1 * 0.7}, {x3, -1.0 / 30.0}, {x4, 0.12 / 3.0}});
}

// Six configs: a regular ladder; a swing-up with gains; three rungs on listed bars at different
// heights whose numbers are awkward doubles (a subnormal residual too); a spacing list; a regular
// ladder with one rung per arm; and one with the optional robot, link and validation sections.
std::vector<ControllerConfig> Configs() {
  std::vector<ControllerConfig> out;
  out.push_back(BaseConfig());

  ControllerConfig swing = BaseConfig();
  SwingUpLawConfig gains;
  gains.omega = 1.1 * M_PI;
  gains.ke = 0.47;
  gains.energy_ratio = 1.1;
  gains.pumping = brachio::control::EnergyPumping::kPrintedEq10;
  swing.swingup = gains;
  swing.model = brachio::model::LoadModel("swingup-tuned");
  swing.provenance.condition = "";  // optional field, absent from the file
  out.push_back(swing);

  ControllerConfig irregular = BaseConfig();
  irregular.ladder = AwkwardBars();
  irregular.rungs = {Rung{M_PI}, Rung{std::nextafter(3.36, 4.0)}, Rung{10.0 / 3.0}};
  irregular.control_rate = 1000.0 / 3.0;
  irregular.gripper_open_lead = 0.1 + 0.2 - 0.2;
  irregular.capture_tolerance = 0.02 * 1.1;
  irregular.capture_max_speed = 1.0 / 3.0 + 1.0;
  irregular.model.parameters.m1 = std::nextafter(3.499, 0.0);
  irregular.model.parameters.g = 9.80665;
  irregular.model.limits.elbow_speed = 4.0 * M_PI;
  irregular.model.description = "";
  irregular.provenance.residual = 5e-324;
  out.push_back(irregular);

  ControllerConfig spacings = BaseConfig();
  // The bars of this list differ by 0.55, 0.7 and 0.5999999999999999 m: written back as the list.
  spacings.ladder = Ladder::FromSpacings({0.55, 0.7, 0.6});
  spacings.rungs = {Rung{3.41}, Rung{3.2}, Rung{3.6}};
  out.push_back(spacings);

  ControllerConfig per_arm = BaseConfig();
  per_arm.rungs = {Rung{3.3587702432199618, RungArm::kA}, Rung{std::nextafter(3.4, 0.0), RungArm::kB}};
  out.push_back(per_arm);

  ControllerConfig optional = BaseConfig();
  optional.robot = brachio::config::RobotReference{"robots/lab: \"arm\" #2.yaml", "5d41402abc4b2a76b9719d911017c592"};
  optional.link = brachio::config::LinkSettings{brachio::config::LinkAuthentication::kSharedKey, "lab-1"};
  brachio::config::Validation v;
  v.success = 0.97;
  v.lower = 0.9312345678901234;
  v.upper = 0.99;
  v.samples = 200;
  v.seed = 18446744073709549568.0;  // the largest double below 2^64
  v.mode = "lock-step, sampled uncertainty";
  v.uncertainty = "problems/uncertainty-paper.yaml";
  v.uncertainty_sha256 = "8f434346648f6b96df89dda901c5176b";
  optional.validation = v;
  out.push_back(optional);
  return out;
}

std::string Name(const ControllerConfig& c) {
  return std::string(c.LawKind()) + ", " + brachio::world::Describe(c.ladder) + ", " + std::to_string(c.rungs.size()) +
         " rungs" + (c.validation ? ", optional sections" : "");
}

class ConfigFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("brachio_config_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    return names;
  }
  fs::path dir_;
};

// --- round trip ------------------------------------------------------------------------------

// ConfigToYaml → ParseConfig gives back the identical config (operator==, exact doubles): the
// writer must print every double with round-trip precision.
TEST(ControllerConfig, YamlRoundTripIsExact) {
  for (const ControllerConfig& c : Configs()) {
    SCOPED_TRACE(Name(c));
    const std::string yaml = brachio::config::ConfigToYaml(c);
    ControllerConfig back;
    ASSERT_NO_THROW(back = brachio::config::ParseConfig(yaml, "round-trip")) << yaml;
    EXPECT_TRUE(back == c) << yaml;
    // Field by field for the awkward ones, so a failure says which (exact equality intended).
    EXPECT_EQ(back.ladder.regular(), c.ladder.regular());
    EXPECT_EQ(back.ladder.spacing(), c.ladder.spacing());
    ASSERT_EQ(back.ladder.bars().size(), c.ladder.bars().size());
    for (std::size_t i = 0; i < c.ladder.bars().size(); ++i) {
      EXPECT_EQ(back.ladder.bars()[i].x, c.ladder.bars()[i].x) << "bar " << i;
      EXPECT_EQ(back.ladder.bars()[i].y, c.ladder.bars()[i].y) << "bar " << i;
    }
    ASSERT_EQ(back.rungs.size(), c.rungs.size());
    for (std::size_t i = 0; i < c.rungs.size(); ++i) {
      EXPECT_EQ(back.rungs[i].omega, c.rungs[i].omega) << i;
      EXPECT_EQ(back.rungs[i].arm, c.rungs[i].arm) << i;
    }
    EXPECT_EQ(back.control_rate, c.control_rate);
    EXPECT_EQ(back.gripper_open_lead, c.gripper_open_lead);
    EXPECT_EQ(back.capture_tolerance, c.capture_tolerance);
    EXPECT_EQ(back.capture_max_speed, c.capture_max_speed);
    EXPECT_EQ(back.provenance.residual, c.provenance.residual);
    EXPECT_EQ(back.provenance.command, c.provenance.command);
    EXPECT_TRUE(back.model.parameters == c.model.parameters);
    EXPECT_TRUE(back.model.limits == c.model.limits);
    EXPECT_EQ(std::string(back.LawKind()), c.LawKind());
    EXPECT_EQ(back.robot.has_value(), c.robot.has_value());
    EXPECT_EQ(back.link.has_value(), c.link.has_value());
    EXPECT_EQ(back.validation.has_value(), c.validation.has_value());
    if (c.validation) {
      EXPECT_EQ(back.validation->lower, c.validation->lower);
      EXPECT_EQ(back.validation->seed, c.validation->seed);
      EXPECT_EQ(back.robot->description, c.robot->description);
      EXPECT_EQ(back.link->key_id, c.link->key_id);
    } else {
      // Absent sections are not written.
      for (const char* key : {"\nrobot:", "\nlink:", "\nvalidation:"}) EXPECT_EQ(yaml.find(key), std::string::npos) << key;
    }
    if (c.swingup) {
      const auto& expected = std::get<SwingUpLawConfig>(*c.swingup);
      ASSERT_TRUE(back.swingup.has_value());
      const auto& got = std::get<SwingUpLawConfig>(*back.swingup);
      EXPECT_EQ(got.omega, expected.omega);
      EXPECT_EQ(got.ke, expected.ke);
      EXPECT_EQ(got.energy_ratio, expected.energy_ratio);
      EXPECT_EQ(got.pumping, expected.pumping);
      EXPECT_EQ(got.kick.voltage, expected.kick.voltage);
      EXPECT_EQ(got.kick.duration, expected.kick.duration);
    }
  }
}

// The ladder is written in the form it has: one spacing, a spacing list when the bars are one's,
// else the bars as points.
TEST(ControllerConfig, LadderIsWrittenInItsForm) {
  const std::vector<ControllerConfig> c = Configs();
  EXPECT_NE(brachio::config::ConfigToYaml(c[0]).find("ladder:  #"), std::string::npos);
  EXPECT_NE(brachio::config::ConfigToYaml(c[0]).find("\n  spacing: 0.6 m\n"), std::string::npos);
  const std::string bars = brachio::config::ConfigToYaml(c[2]);
  EXPECT_NE(bars.find("\n  bars:"), std::string::npos) << bars;
  EXPECT_NE(bars.find("    - {x: 0.30000000000000004 m, y: 0 m}\n"), std::string::npos) << bars;
  EXPECT_NE(bars.find("y: -0.03333333333333333 m}"), std::string::npos) << bars;
  EXPECT_EQ(bars.find("spacing:"), std::string::npos) << bars;
  const std::string list = brachio::config::ConfigToYaml(c[3]);
  EXPECT_NE(list.find("\n  spacing: [0.55 m, 0.7 m, 0.6 m]"), std::string::npos) << list;
  EXPECT_EQ(list.find("bars:"), std::string::npos) << list;
  // Each rung's arm is written: either for one rung of a regular ladder, A and B per arm.
  EXPECT_NE(brachio::config::ConfigToYaml(c[0]).find("    arm: either"), std::string::npos);
  const std::string per_arm = brachio::config::ConfigToYaml(c[4]);
  EXPECT_NE(per_arm.find("arm: A"), std::string::npos) << per_arm;
  EXPECT_NE(per_arm.find("arm: B"), std::string::npos) << per_arm;
}

// The 3-rung config keeps its rung order; the ladder law of rung i has rung i's ω and the centre
// θc of its bars (midway between the rear bar's and the target's polar angles about the pivot).
TEST(ControllerConfig, ListedLadderKeepsRungOrderAndCentres) {
  const ControllerConfig c = Configs()[2];
  const ControllerConfig back = brachio::config::ParseConfig(brachio::config::ConfigToYaml(c), "irregular");
  ASSERT_EQ(back.rungs.size(), 3u);
  EXPECT_EQ(back.SwingCount(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto law = std::get<brachio::config::LadderLawConfig>(back.RungLaw(i));
    EXPECT_EQ(law.omega, c.rungs[i].omega);
    EXPECT_EQ(back.RungFor(i, 0), i);
    EXPECT_EQ(back.RungFor(i, 1), i);
    // θc by hand from the bars: rear bar i, pivot bar i + 1, target bar i + 2.
    const Point rear = c.ladder.bars()[i] - c.ladder.bars()[i + 1];
    const Point target = c.ladder.bars()[i + 2] - c.ladder.bars()[i + 1];
    const double expected = 0.5 * (std::atan2(rear.x, -rear.y) + std::atan2(target.x, -target.y));
    EXPECT_NEAR(law.center, expected, 1e-15) << i;
    EXPECT_NE(law.center, 0.0) << i;  // the bars are at different heights
    const auto made = brachio::config::MakeLaw(back.RungLaw(i), back.model.parameters);
    EXPECT_EQ(made->parameters()[brachio::control::TargetDynamicsLaw::kOmega], c.rungs[i].omega);
  }
  // Bars at one height: θc = 0 (the symmetric swing).
  const ControllerConfig level = Configs()[3];
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(std::get<brachio::config::LadderLawConfig>(level.RungLaw(i)).center, 0.0) << i;
  }
}

// A regular ladder with one rung per arm: the rung of the pivoting arm drives every swing.
TEST(ControllerConfig, PerArmRungsDriveTheirArm) {
  const ControllerConfig c = brachio::config::ParseConfig(brachio::config::ConfigToYaml(Configs()[4]), "per-arm");
  ASSERT_EQ(c.rungs.size(), 2u);
  EXPECT_EQ(c.SwingCount(), Ladder::kUnbounded);
  for (std::size_t swing : {0u, 1u, 7u}) {
    EXPECT_EQ(std::get<brachio::config::LadderLawConfig>(c.RungLaw(swing, 0)).omega, c.rungs[0].omega) << swing;
    EXPECT_EQ(std::get<brachio::config::LadderLawConfig>(c.RungLaw(swing, 1)).omega, c.rungs[1].omega) << swing;
    EXPECT_EQ(std::get<brachio::config::LadderLawConfig>(c.RungLaw(swing, 1)).center, 0.0) << swing;
  }
  // Written B first, the arms still find theirs.
  const std::string swapped =
      Replace(ValidText(), "rungs:\n  - omega: 3.36 rad/s\n", "rungs:\n  - omega: 3.4 rad/s\n    arm: B\n  - omega: 3.36 rad/s\n    arm: A\n");
  const ControllerConfig b_first = brachio::config::ParseConfig(swapped, "swapped.yaml");
  EXPECT_EQ(std::get<brachio::config::LadderLawConfig>(b_first.RungLaw(0, 0)).omega, 3.36);
  EXPECT_EQ(std::get<brachio::config::LadderLawConfig>(b_first.RungLaw(0, 1)).omega, 3.4);
  const std::string described = brachio::config::Describe(b_first);
  EXPECT_NE(described.find("pivoting on arm A"), std::string::npos) << described;
  EXPECT_NE(described.find("pivoting on arm B"), std::string::npos) << described;
}

TEST_F(ConfigFiles, SaveLoadRoundTripAndUnits) {
  int n = 0;
  const std::vector<ControllerConfig> configs = Configs();
  for (const ControllerConfig& c : configs) {
    SCOPED_TRACE(Name(c));
    const fs::path path = dir_ / ("config" + std::to_string(n++) + ".yaml");
    ASSERT_NO_THROW(brachio::config::SaveConfig(path.string(), c));
    const ControllerConfig back = brachio::config::LoadConfig(path.string());
    EXPECT_TRUE(back == c) << ReadText(path);
    const std::string text = ReadText(path);
    // Every number carries its unit: ω in rad/s, spacing, bars and tolerance in m, rate in Hz,
    // lead in s, the capture speed in m/s.
    EXPECT_NE(text.find(" rad/s\n"), std::string::npos) << text;
    EXPECT_NE(text.find(" m\n"), std::string::npos) << text;
    EXPECT_NE(text.find(" Hz\n"), std::string::npos) << text;
    EXPECT_NE(text.find(" s  #"), std::string::npos) << text;  // gripper_open_lead: 0.08 s  # ...
    EXPECT_NE(text.find(" m/s  #"), std::string::npos) << text;  // max_speed: 2 m/s  # ...
    EXPECT_NE(text.find("schema: brachio.controller-config"), std::string::npos);
    EXPECT_NE(text.find("schema_version: 2\n"), std::string::npos);
  }
  const std::string ladder = ReadText(dir_ / "config0.yaml");
  EXPECT_NE(ladder.find("\n  spacing: 0.6 m\n"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("omega: 3.3587702432199618 rad/s"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("control_rate: 500 Hz"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("gripper_open_lead: 0.08 s"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("tolerance: 0.02 m"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("max_speed: 2 m/s"), std::string::npos) << ladder;
  const std::string bars = ReadText(dir_ / "config2.yaml");
  EXPECT_NE(bars.find("{x: 0 m, y: 0 m}"), std::string::npos) << bars;
  // Nothing but the configs is left in the folder (no temporaries).
  EXPECT_EQ(Files().size(), configs.size());
}

// The hand-written fixture itself is valid and reads as written (unit conversion of the
// limits: 720 deg/s = 4π rad/s and 170 deg = 17π/18 rad, to 1 ulp-scale rounding, 1e-12).
TEST(ControllerConfig, HandWrittenFixtureLoads) {
  const ControllerConfig c = brachio::config::LoadConfig(Data("config_valid_v2.yaml"));
  EXPECT_EQ(c.schema_version, 2);
  EXPECT_TRUE(c.ladder == Ladder::Regular(0.6));
  EXPECT_EQ(c.ladder.spacing(), 0.6);
  ASSERT_EQ(c.rungs.size(), 1u);
  EXPECT_EQ(c.rungs[0].omega, 3.36);
  EXPECT_EQ(c.rungs[0].arm, RungArm::kEither);
  EXPECT_FALSE(c.swingup.has_value());  // law kind ladder
  EXPECT_EQ(std::string(c.LawKind()), "ladder");
  EXPECT_EQ(c.control_rate, 500.0);
  EXPECT_EQ(c.gripper_open_lead, 0.08);
  EXPECT_EQ(c.capture_tolerance, 0.02);
  EXPECT_EQ(c.capture_max_speed, 2.0);
  EXPECT_EQ(c.model.name, "table1");
  EXPECT_EQ(c.model.parameters.m1, 3.499);
  EXPECT_EQ(c.model.parameters.K, 1.752);
  EXPECT_NEAR(c.model.limits.elbow_speed, 4.0 * M_PI, 1e-12);
  EXPECT_NEAR(c.model.limits.theta2, 17.0 * M_PI / 18.0, 1e-12);
  EXPECT_EQ(c.provenance.tool, "brachio 0.1.0");
  EXPECT_EQ(c.provenance.residual, 1e-10);
  EXPECT_FALSE(c.robot || c.link || c.validation);
  // capture.max_speed is optional: without it, the default derived from the gripper (2 m/s).
  const ControllerConfig without = brachio::config::ParseConfig(Replace(ValidText(), "  max_speed: 2 m/s\n", ""), "w.yaml");
  EXPECT_EQ(without.capture_max_speed, brachio::config::kDefaultCaptureMaxSpeed);
  const ControllerConfig slower = brachio::config::ParseConfig(Replace(ValidText(), "max_speed: 2 m/s", "max_speed: 150 cm/s"), "s.yaml");
  EXPECT_EQ(slower.capture_max_speed, 1.5);
}

// The listed fixture: four bars as written (in mm too), two rungs, and the optional sections.
TEST(ControllerConfig, ListedBarsAndOptionalSectionsLoad) {
  const ControllerConfig c = brachio::config::ParseConfig(WithOptionalSections(ListedText()), "listed.yaml");
  ASSERT_FALSE(c.ladder.regular());
  ASSERT_EQ(c.ladder.bars().size(), 4u);
  EXPECT_EQ(c.ladder.bars()[2], (Point{1.2, 0.08}));
  EXPECT_EQ(c.ladder.bars()[3], (Point{1.75, -0.04}));
  EXPECT_EQ(c.SwingCount(), 2u);
  ASSERT_EQ(c.rungs.size(), 2u);
  EXPECT_EQ(c.rungs[1].omega, 3.3);
  ASSERT_TRUE(c.robot && c.link && c.validation);
  EXPECT_EQ(c.robot->description, "robots/lab.yaml");
  EXPECT_EQ(c.link->authentication, brachio::config::LinkAuthentication::kSharedKey);
  EXPECT_EQ(c.link->key_id, "lab-1");
  EXPECT_EQ(c.validation->success, 0.97);
  EXPECT_EQ(c.validation->samples, 200.0);
  EXPECT_EQ(c.validation->mode, "lock-step, sampled uncertainty");
  // Saved and read back: the same config.
  EXPECT_TRUE(brachio::config::ParseConfig(brachio::config::ConfigToYaml(c), "again.yaml") == c);
  const ControllerConfig mm =
      brachio::config::ParseConfig(Replace(ListedText(), kBar2, "    - {x: 1200 mm, y: 8 cm}\n"), "mm.yaml");
  EXPECT_EQ(mm.ladder.bars()[2], (Point{1.2, 0.08}));
  // What config check says: the bars and each rung's target and centre.
  const std::string described = brachio::config::Describe(c);
  EXPECT_NE(described.find("ladder: 4 bars, 0.55, 0.6549, 0.5629 m apart, heights -0.04 to 0.08 m"), std::string::npos)
      << described;
  EXPECT_NE(described.find("rung 1: to a bar 0.65 m ahead, +0.08 m up; omega 3.4 rad/s"), std::string::npos) << described;
  EXPECT_NE(described.find("rung 2: to a bar 0.55 m ahead, -0.12 m up; omega 3.3 rad/s"), std::string::npos) << described;
  EXPECT_NE(described.find("validated: p = 0.97"), std::string::npos) << described;
  EXPECT_NE(described.find("link: authentication shared-key, key lab-1"), std::string::npos) << described;
  // The JSON has the bars in SI units.
  const nlohmann::json j = brachio::config::ConfigToJson(c);
  EXPECT_EQ(j["schema_version"].get<int>(), 2);
  ASSERT_EQ(j["ladder"]["bars"].size(), 4u);
  EXPECT_EQ(j["ladder"]["bars"][3]["y"].get<double>(), -0.04);
  EXPECT_EQ(j["validation"]["upper"].get<double>(), 0.99);
  EXPECT_EQ(j["link"]["authentication"].get<std::string>(), "shared-key");
}

// --- version 1 files ---------------------------------------------------------------------------

// A version 1 file (rungs {spacing, omega}, no ladder) loads: one rung's spacing is the regular
// ladder, several rungs' spacings the spacing list (world::Ladder::FromSpacings); saved, it is
// written as version 2 and loads back to the same ladder and ω.
TEST_F(ConfigFiles, Version1FilesLoadAndAreWrittenAsVersion2) {
  const ControllerConfig one = brachio::config::LoadConfig(Data("config_valid.yaml"));
  EXPECT_EQ(one.schema_version, 1);
  EXPECT_TRUE(one.ladder == Ladder::Regular(0.6));
  ASSERT_EQ(one.rungs.size(), 1u);
  EXPECT_EQ(one.rungs[0].omega, 3.36);
  EXPECT_EQ(one.rungs[0].arm, RungArm::kEither);
  EXPECT_EQ(one.capture_max_speed, brachio::config::kDefaultCaptureMaxSpeed);  // version 1 has none
  // Everything else as the version 2 fixture has it.
  ControllerConfig v2 = brachio::config::LoadConfig(Data("config_valid_v2.yaml"));
  v2.schema_version = 1;
  EXPECT_TRUE(v2 == one);

  const std::string three_rungs =
      Replace(Version1Text(), "rungs:\n  - spacing: 0.6 m\n    omega: 3.36 rad/s\n",
              "rungs:\n  - spacing: 0.55 m\n    omega: 3.41 rad/s\n  - spacing: 70 cm\n    omega: 3.2 rad/s\n"
              "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n");
  const ControllerConfig three = brachio::config::ParseConfig(three_rungs, "three.yaml");
  EXPECT_TRUE(three.ladder == Ladder::FromSpacings({0.55, 0.7, 0.6}));
  // The bars, by hand: the start pair 0.55 m apart, then each rung's spacing ahead.
  ASSERT_EQ(three.ladder.bars().size(), 5u);
  const std::vector<double> x = {0.0, 0.55, 0.55 + 0.55, 0.55 + 0.55 + 0.7, 0.55 + 0.55 + 0.7 + 0.6};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(three.ladder.bars()[i].x, x[i]) << i;
    EXPECT_EQ(three.ladder.bars()[i].y, 0.0) << i;
  }
  EXPECT_EQ(three.SwingCount(), 3u);
  ASSERT_EQ(three.rungs.size(), 3u);
  EXPECT_EQ(three.rungs[1].omega, 3.2);

  for (const ControllerConfig* c : {&one, &three}) {
    const fs::path path = dir_ / "saved.yaml";
    brachio::config::SaveConfig(path.string(), *c);
    const std::string text = ReadText(path);
    EXPECT_NE(text.find("schema_version: 2\n"), std::string::npos) << text;
    EXPECT_EQ(text.find("schema_version: 1"), std::string::npos) << text;
    EXPECT_NE(text.find("\nladder:"), std::string::npos) << text;
    const ControllerConfig back = brachio::config::LoadConfig(path.string());
    EXPECT_EQ(back.schema_version, 2);
    EXPECT_TRUE(back.ladder == c->ladder) << text;
    ASSERT_EQ(back.rungs.size(), c->rungs.size());
    for (std::size_t i = 0; i < c->rungs.size(); ++i) EXPECT_EQ(back.rungs[i].omega, c->rungs[i].omega) << i;
    ControllerConfig expected = *c;
    expected.schema_version = 2;
    EXPECT_TRUE(back == expected) << text;
  }
  EXPECT_NE(ReadText(dir_ / "saved.yaml").find("spacing: [0.55 m, 0.7 m, 0.6 m]"), std::string::npos)
      << ReadText(dir_ / "saved.yaml");
}

// --- rejections --------------------------------------------------------------------------------

struct BadCase {
  const char* what;
  std::string text;
  std::string field;    // InputError::field() must contain this
  std::string message;  // and the message this (may be empty)
};

void ExpectRejected(const BadCase& c) {
  SCOPED_TRACE(c.what);
  try {
    brachio::config::ParseConfig(c.text, "bad.yaml");
    ADD_FAILURE() << "accepted:\n" << c.text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "bad.yaml") << e.what();
    EXPECT_NE(e.field().find(c.field), std::string::npos) << "field '" << e.field() << "', expected '" << c.field
                                                          << "': " << e.what();
    EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    if (!c.message.empty()) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
  }
}

TEST(ControllerConfig, RejectsUnknownKeys) {
  const std::string v = ValidText();
  ExpectRejected({"top level", Replace(v, "law:\n", "extra: 1\nlaw:\n"), "extra", "unknown key"});
  ExpectRejected({"in timing", Replace(v, "  control_rate: 500 Hz\n", "  control_rate: 500 Hz\n  rate: 500 Hz\n"),
                  "timing.rate", "unknown key"});
  ExpectRejected({"in a rung", Replace(v, "  - omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n    height: 0 m\n"),
                  "rungs[0].height", "unknown key"});
  ExpectRejected({"in the ladder", Replace(v, "  spacing: 0.6 m\n", "  spacing: 0.6 m\n  height: 0 m\n"), "ladder.height",
                  "unknown key"});
  ExpectRejected({"in a bar", Replace(ListedText(), kBar2, "    - {x: 1.2 m, y: 0.08 m, z: 0 m}\n"), "ladder.bars[2].z",
                  "unknown key"});
  ExpectRejected({"in model.parameters", Replace(v, "    m2: 1.232 kg\n", "    m2: 1.232 kg\n    m3: 1 kg\n"),
                  "model.parameters.m3", "unknown key"});
  ExpectRejected({"in provenance", Replace(v, "  tool: \"brachio 0.1.0\"\n", "  tool: \"brachio 0.1.0\"\n  user: x\n"),
                  "provenance.user", "unknown key"});
  ExpectRejected({"in validation", Replace(WithOptionalSections(v), "  seed: 1\n", "  seed: 1\n  seeds: 2\n"),
                  "validation.seeds", "unknown key"});
  ExpectRejected({"the key itself in link", Replace(WithOptionalSections(v), "  key_id: \"lab-1\"\n", "  key: \"secret\"\n"),
                  "link.key", "unknown key"});
  // A rung of version 2 has no spacing: the bars are in the ladder.
  ExpectRejected({"a spacing in a version 2 rung", Replace(v, "  - omega: 3.36 rad/s\n", "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n"),
                  "rungs[0].spacing", "unknown key"});
}

TEST(ControllerConfig, RejectsMissingFields) {
  const std::string v = ValidText();
  ExpectRejected({"rungs", Replace(v, "rungs:\n  - omega: 3.36 rad/s\n", ""), "rungs", "missing"});
  ExpectRejected({"empty rungs", Replace(v, "rungs:\n  - omega: 3.36 rad/s\n", "rungs: []\n"), "rungs", ""});
  ExpectRejected({"rung omega", Replace(v, "  - omega: 3.36 rad/s\n", "  - arm: either\n"), "rungs[0].omega", "missing"});
  ExpectRejected({"ladder", Replace(v, "ladder:\n  spacing: 0.6 m\n", ""), "ladder", "missing"});
  ExpectRejected({"ladder without spacing or bars", Replace(v, "ladder:\n  spacing: 0.6 m\n", "ladder: {}\n"), "ladder.spacing",
                  "missing"});
  ExpectRejected({"ladder not a map", Replace(v, "ladder:\n  spacing: 0.6 m\n", "ladder: 0.6 m\n"), "ladder", "expected a map"});
  ExpectRejected({"bar y", Replace(ListedText(), kBar2, "    - {x: 1.2 m}\n"), "ladder.bars[2].y", "missing"});
  ExpectRejected({"one bar", Replace(ValidText(), "  spacing: 0.6 m\n", "  bars:\n    - {x: 0 m, y: 0 m}\n"), "ladder.bars",
                  "2 to"});
  ExpectRejected({"timing.control_rate", Replace(v, "  control_rate: 500 Hz\n", ""), "timing.control_rate", "missing"});
  ExpectRejected({"model.parameters.m1", Replace(v, "    m1: 3.499 kg\n", ""), "model.parameters.m1", "missing"});
  ExpectRejected({"provenance.tool", Replace(v, "  tool: \"brachio 0.1.0\"\n", ""), "provenance.tool", "missing"});
  ExpectRejected({"law.kind", Replace(v, "law:\n  kind: ladder\n", "law: {}\n"), "law.kind", "missing"});
  ExpectRejected({"law", Replace(v, "law:\n  kind: ladder\n", ""), "law", "missing"});
  ExpectRejected({"capture", Replace(v, "capture:\n  tolerance: 0.02 m\n  max_speed: 2 m/s\n", ""), "capture", "missing"});
  ExpectRejected({"robot's SHA-256", Replace(WithOptionalSections(v), "  description_sha256: \"5d41402abc4b2a76b9719d911017c592\"\n", ""),
                  "robot.description_sha256", "missing"});
  ExpectRejected({"validation.upper", Replace(WithOptionalSections(v), "  upper: 0.99\n", ""), "validation.upper", "missing"});
}

TEST(ControllerConfig, RejectsWrongUnits) {
  const std::string v = ValidText();
  ExpectRejected({"omega in Hz", Replace(v, "omega: 3.36 rad/s", "omega: 3.36 Hz"), "rungs[0].omega", "Hz"});
  ExpectRejected({"omega in deg", Replace(v, "omega: 3.36 rad/s", "omega: 3.36 deg"), "rungs[0].omega", "deg"});
  ExpectRejected({"omega without unit", Replace(v, "omega: 3.36 rad/s", "omega: 3.36"), "rungs[0].omega", "no unit"});
  ExpectRejected({"spacing in rad", Replace(v, "spacing: 0.6 m", "spacing: 0.6 rad"), "ladder.spacing", "rad"});
  ExpectRejected({"bar x in deg", Replace(ListedText(), kBar2, "    - {x: 1.2 deg, y: 0.08 m}\n"), "ladder.bars[2].x", "deg"});
  ExpectRejected({"bar y without unit", Replace(ListedText(), kBar2, "    - {x: 1.2 m, y: 0.08}\n"), "ladder.bars[2].y", "no unit"});
  ExpectRejected({"control rate in s", Replace(v, "control_rate: 500 Hz", "control_rate: 500 s"),
                  "timing.control_rate", ""});
  ExpectRejected({"m1 in m", Replace(v, "m1: 3.499 kg", "m1: 3.499 m"), "model.parameters.m1", "a mass"});
  ExpectRejected({"max_speed in m", Replace(v, "max_speed: 2 m/s", "max_speed: 2 m"), "capture.max_speed", "unit 'm' is wrong"});
  ExpectRejected({"max_speed in rad/s", Replace(v, "max_speed: 2 m/s", "max_speed: 2 rad/s"), "capture.max_speed", "rad/s"});
  ExpectRejected({"max_speed without unit", Replace(v, "max_speed: 2 m/s", "max_speed: 2"), "capture.max_speed", "no unit"});
}

// Units of the field's dimension other than the canonical one are converted, to the same double.
TEST(ControllerConfig, ReadsPrefixedUnitsAsTheirSiValue) {
  const std::string v = ValidText();
  const auto si = brachio::config::ParseConfig(v, "si.yaml");
  const auto prefixed = brachio::config::ParseConfig(
      Replace(Replace(Replace(v, "m1: 3.499 kg", "m1: 3499 g"), "spacing: 0.6 m", "spacing: 60 cm"),
              "tolerance: 0.02 m", "tolerance: 20 mm"),
      "prefixed.yaml");
  EXPECT_EQ(prefixed.model.parameters.m1, 3.499);
  EXPECT_EQ(prefixed.model.parameters.m1, si.model.parameters.m1);
  EXPECT_TRUE(prefixed.ladder == si.ladder);
  EXPECT_EQ(prefixed.ladder.spacing(), 0.6);
  EXPECT_EQ(prefixed.capture_tolerance, si.capture_tolerance);
  EXPECT_EQ(prefixed.capture_tolerance, 0.02);
  // And in a version 1 rung.
  const auto v1 = brachio::config::ParseConfig(Replace(Version1Text(), "spacing: 0.6 m", "spacing: 600 mm"), "v1.yaml");
  EXPECT_EQ(v1.ladder.spacing(), 0.6);
}

TEST(ControllerConfig, RejectsOutOfRange) {
  const std::string v = ValidText();
  ExpectRejected({"omega 0", Replace(v, "omega: 3.36 rad/s", "omega: 0 rad/s"), "rungs[0].omega", "out of range"});
  ExpectRejected({"omega < 0", Replace(v, "omega: 3.36 rad/s", "omega: -3.36 rad/s"), "rungs[0].omega", "out of range"});
  ExpectRejected({"control rate 0", Replace(v, "control_rate: 500 Hz", "control_rate: 0 Hz"), "timing.control_rate",
                  "out of range"});
  ExpectRejected({"spacing = l1 + l2", Replace(v, "spacing: 0.6 m", "spacing: 1 m"), "ladder.spacing", "out of reach"});
  ExpectRejected({"spacing > l1 + l2", Replace(v, "spacing: 0.6 m", "spacing: 1.2 m"), "ladder.spacing", "out of reach"});
  ExpectRejected({"spacing 0", Replace(v, "spacing: 0.6 m", "spacing: 0 m"), "ladder.spacing", "out of range"});
  ExpectRejected({"spacing nan", Replace(v, "spacing: 0.6 m", "spacing: nan m"), "ladder.spacing", "not finite"});
  ExpectRejected({"a list spacing 0", Replace(v, "spacing: 0.6 m", "spacing: [0.6 m, 0 m]"), "ladder.bars[3]", "same point"});
  ExpectRejected({"negative tolerance", Replace(v, "tolerance: 0.02 m", "tolerance: -0.01 m"), "capture.tolerance",
                  "out of range"});
  ExpectRejected({"negative lead", Replace(v, "gripper_open_lead: 0.08 s", "gripper_open_lead: -0.08 s"),
                  "timing.gripper_open_lead", "out of range"});
  ExpectRejected({"negative mass", Replace(v, "m2: 1.232 kg", "m2: -1.232 kg"), "model.parameters.m2", ""});
  ExpectRejected({"infinite omega", Replace(v, "omega: 3.36 rad/s", "omega: inf rad/s"), "rungs[0].omega", ""});
  ExpectRejected({"max_speed 0", Replace(v, "max_speed: 2 m/s", "max_speed: 0 m/s"), "capture.max_speed", "out of range"});
  ExpectRejected({"max_speed negative", Replace(v, "max_speed: 2 m/s", "max_speed: -2 m/s"), "capture.max_speed", "out of range"});
  ExpectRejected({"max_speed 25 m/s", Replace(v, "max_speed: 2 m/s", "max_speed: 25 m/s"), "capture.max_speed", "out of range"});
  ExpectRejected({"max_speed .inf", Replace(v, "max_speed: 2 m/s", "max_speed: .inf m/s"), "capture.max_speed", "not finite"});
  ExpectRejected({"validation.success over 1", Replace(WithOptionalSections(v), "success: 0.97", "success: 1.5"),
                  "validation.success", "out of range"});
  ExpectRejected({"validation.samples 0", Replace(WithOptionalSections(v), "samples: 200", "samples: 0"), "validation.samples",
                  "out of range"});
}

// --- the ladder: bars as points ------------------------------------------------------------------

// The bar rejections (world::Validate through the config): each names the bar and its field.
TEST(ControllerConfig, RejectsBarsThatCannotBeALadder) {
  const std::string v = ListedText();
  ExpectRejected({"bars not in the order of travel", Replace(v, kBar2, "    - {x: 0.5 m, y: 0.08 m}\n"), "ladder.bars[2].x",
                  "not ahead of bar 1"});
  ExpectRejected({"a bar straight above the one before", Replace(v, kBar2, "    - {x: 0.55 m, y: 0.3 m}\n"), "ladder.bars[2].x",
                  "x increasing"});
  ExpectRejected({"two bars at one point", Replace(v, kBar2, "    - {x: 0.55 m, y: 0 m}\n"), "ladder.bars[2]",
                  "at the same point as bar 1"});
  ExpectRejected({"two bars 0.1 mm apart", Replace(v, kBar2, "    - {x: 0.5501 m, y: 0 m}\n"), "ladder.bars[2]", "same point"});
  // Bar 1 is at (0.55, 0): 1.55 m is 1 m ahead (l1 + l2 = 1 m for table1), and (1.5, 0.4) is
  // sqrt(0.95^2 + 0.4^2) = 1.031 m away.
  ExpectRejected({"a bar at l1 + l2", Replace(v, kBar2, "    - {x: 1.55 m, y: 0 m}\n"), "ladder.bars[2]", "out of reach"});
  ExpectRejected({"a bar beyond l1 + l2", Replace(v, kBar2, "    - {x: 1.5 m, y: 0.4 m}\n"), "ladder.bars[2]",
                  "1.031 m from bar 1: out of reach"});
  ExpectRejected({"x nan", Replace(v, kBar2, "    - {x: nan m, y: 0.08 m}\n"), "ladder.bars[2].x", "not finite"});
  ExpectRejected({"y .inf", Replace(v, kBar2, "    - {x: 1.2 m, y: .inf m}\n"), "ladder.bars[2].y", "not finite"});
  ExpectRejected({"y -.Inf", Replace(v, kBar2, "    - {x: 1.2 m, y: -.Inf m}\n"), "ladder.bars[2].y", "not finite"});
  ExpectRejected({"x .NaN", Replace(v, kBar2, "    - {x: .NaN m, y: 0.08 m}\n"), "ladder.bars[2].x", "not finite"});
  ExpectRejected({"x inf", Replace(v, kBar2, "    - {x: inf m, y: 0.08 m}\n"), "ladder.bars[2].x", "not finite"});
  ExpectRejected({"a bar not a point", Replace(v, kBar2, "    - 1.2 m\n"), "ladder.bars[2]", "expected a point"});
  ExpectRejected({"both spacing and bars", Replace(v, "ladder:\n", "ladder:\n  spacing: 0.6 m\n"), "ladder.bars", "not both"});
  ExpectRejected({"lines (reserved)", Replace(v, "ladder:\n", "ladder:\n  lines: []\n"), "ladder.lines", "not read"});
  ExpectRejected({"lines beside a spacing", Replace(ValidText(), "  spacing: 0.6 m\n", "  spacing: 0.6 m\n  lines:\n    - {}\n"),
                  "ladder.lines", "a line (a rope)"});
}

// A listed ladder has one rung per swing (its bars less two); a regular one a single rung, or
// one for arm A and one for arm B.
TEST(ControllerConfig, RejectsRungsThatDoNotFitTheLadder) {
  const std::string listed = ListedText();
  ExpectRejected({"one rung for four bars", Replace(listed, "  - omega: 3.3 rad/s\n", ""), "rungs",
                  "1 rungs for 4 bars: expected one per ladder swing (2"});
  ExpectRejected({"three rungs for four bars", Replace(listed, "  - omega: 3.3 rad/s\n", "  - omega: 3.3 rad/s\n  - omega: 3.2 rad/s\n"),
                  "rungs", "3 rungs for 4 bars"});
  ExpectRejected({"a spacing list of three, two rungs",
                  Replace(ValidText(), kRegularLadder, "ladder:\n  spacing: [0.55 m, 0.7 m, 0.6 m]\nrungs:\n  - omega: 3.4 rad/s\n  - omega: 3.3 rad/s\n"),
                  "rungs", "2 rungs for 5 bars"});
  const std::string v = ValidText();
  ExpectRejected({"two rungs without arms", Replace(v, "  - omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n  - omega: 3.4 rad/s\n"),
                  "rungs", "2 rungs on a regular ladder: expected one, or two with arm A and arm B"});
  ExpectRejected({"two rungs for arm A", Replace(v, "  - omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n    arm: A\n  - omega: 3.4 rad/s\n    arm: A\n"),
                  "rungs", "arm A and arm B"});
  ExpectRejected({"three rungs on a regular ladder",
                  Replace(v, "  - omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n    arm: A\n  - omega: 3.4 rad/s\n    arm: B\n  - omega: 3.5 rad/s\n"),
                  "rungs", "3 rungs on a regular ladder"});
  ExpectRejected({"a single rung for one arm", Replace(v, "  - omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n    arm: B\n"),
                  "rungs[0].arm", "serves both arms"});
  ExpectRejected({"an unknown arm", Replace(v, "  - omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n    arm: C\n"), "rungs[0].arm",
                  "'C'"});
}

// The success probability lies in its own interval.
TEST(ControllerConfig, RejectsAValidationOutsideItsInterval) {
  const std::string v = WithOptionalSections(ValidText());
  ExpectRejected({"success above upper", Replace(v, "success: 0.97", "success: 0.995"), "validation.success",
                  "0.995 is outside its interval [0.93, 0.99]"});
  ExpectRejected({"success below lower", Replace(v, "success: 0.97", "success: 0.9"), "validation.success",
                  "outside its interval"});
  ExpectRejected({"lower above upper", Replace(v, "lower: 0.93", "lower: 0.995"), "validation.success", "outside its interval"});
  // On the interval's ends: valid.
  EXPECT_NO_THROW(brachio::config::ParseConfig(Replace(v, "success: 0.97", "success: 0.99"), "end.yaml"));
  EXPECT_NO_THROW(brachio::config::ParseConfig(Replace(v, "success: 0.97", "success: 0.93"), "lower-end.yaml"));
}

TEST(ControllerConfig, RejectsSchemaProblems) {
  const std::string v = ValidText();
  ExpectRejected({"newer version", Replace(v, "schema_version: 2", "schema_version: 3"), "schema_version", "upgrade"});
  ExpectRejected({"version 0", Replace(v, "schema_version: 2", "schema_version: 0"), "schema_version", ""});
  ExpectRejected({"version not an integer", Replace(v, "schema_version: 2", "schema_version: two"), "schema_version", ""});
  ExpectRejected({"wrong schema", Replace(v, "schema: brachio.controller-config", "schema: brachio.model"), "schema",
                  "not a controller config"});
  ExpectRejected({"no schema", Replace(v, "schema: brachio.controller-config\n", ""), "schema", "missing"});
  // A newer file is reported as newer even when it also has keys this version does not know.
  ExpectRejected({"newer version with new keys",
                  Replace(Replace(v, "schema_version: 2", "schema_version: 3"), "law:\n", "gains: {}\nlaw:\n"),
                  "schema_version", "3 is newer than this brachio reads (2); upgrade"});
  ExpectRejected({"newer fixture", ReadText(Data("config_schema_v3.yaml")), "schema_version", "upgrade"});
  ExpectRejected({"unknown law", Replace(v, "kind: ladder", "kind: rope"), "law.kind", "rope"});
}

// What version 1 did not have is refused in a version 1 file, naming the version; its rungs'
// spacings are checked as the fields the file has.
TEST(ControllerConfig, RejectsVersion2FieldsInAVersion1File) {
  const std::string v1 = Version1Text();
  ExpectRejected({"ladder in version 1", Replace(v1, "rungs:\n", "ladder:\n  spacing: 0.6 m\nrungs:\n"), "ladder",
                  "only in version 2 files (this file is schema_version 1)"});
  ExpectRejected({"capture.max_speed in version 1", Replace(v1, "  tolerance: 0.02 m\n", "  tolerance: 0.02 m\n  max_speed: 2 m/s\n"),
                  "capture.max_speed", "only in version 2"});
  ExpectRejected({"validation in version 1", WithOptionalSections(v1), "robot", "only in version 2"});
  ExpectRejected({"a version 1 rung without spacing", Replace(v1, "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n"),
                  "rungs[0].spacing", "missing"});
  ExpectRejected({"a version 1 spacing in rad", Replace(v1, "spacing: 0.6 m", "spacing: 0.6 rad"), "rungs[0].spacing", "rad"});
  ExpectRejected({"a version 1 spacing = l1 + l2", Replace(v1, "spacing: 0.6 m", "spacing: 1 m"), "rungs[0].spacing", "out of reach"});
  ExpectRejected({"a version 1 spacing 0", Replace(v1, "spacing: 0.6 m", "spacing: 0 m"), "rungs[0].spacing", "out of range"});
  const std::string two = Replace(v1, "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n",
                                  "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n  - spacing: 1.2 m\n    omega: 3.3 rad/s\n");
  ExpectRejected({"a version 1 second spacing beyond l1 + l2", two, "rungs[1].spacing", "out of reach"});
  ExpectRejected({"a version 1 unknown key in a rung", Replace(v1, "    omega: 3.36 rad/s\n", "    omega: 3.36 rad/s\n    height: 0 m\n"),
                  "rungs[0].height", "unknown key"});
}

// Text that is not UTF-8 is refused, naming the field: ConfigToYaml could not write it back
// (yaml-cpp's writer puts U+FFFD for such bytes and for noncharacters). fuzz_config found it
// (a git_revision with the bytes 0xD1 0xCE); fuzz/corpus/config/regress-*.
TEST(ControllerConfig, RejectsTextThatIsNotUtf8) {
  const std::string v = ValidText();
  ExpectRejected({"bad bytes", Replace(v, "git_revision: \"0123456789ab\"", "git_revision: \"\xd1\xce" "23456789ab\""),
                  "provenance.git_revision", "not UTF-8"});
  ExpectRejected({"a noncharacter", Replace(v, "name: \"table1\"", "name: \"table1 \\uFFFE\""), "model.name", "not UTF-8"});
  ExpectRejected({"a continuation byte alone", Replace(v, "name: \"table1\"", "name: table\x80"), "model.name", "not UTF-8"});
  ExpectRejected({"in the robot description", Replace(WithOptionalSections(v), "\"robots/lab.yaml\"", "\"robots/\xd1\xce.yaml\""),
                  "robot.description", "not UTF-8"});
  // UTF-8 text round-trips.
  const ControllerConfig c = brachio::config::ParseConfig(Replace(v, "name: \"table1\"", "name: \"θ₂ – 機械\""), "utf8.yaml");
  EXPECT_EQ(c.model.name, "θ₂ – 機械");
  EXPECT_TRUE(brachio::config::ParseConfig(brachio::config::ConfigToYaml(c), "again.yaml") == c);
}

TEST(ControllerConfig, RejectsDuplicateKeys) {
  const std::string v = ValidText();
  ExpectRejected({"duplicate top-level", Replace(v, "capture:\n  tolerance: 0.02 m\n",
                                                 "capture:\n  tolerance: 0.02 m\ncapture:\n  tolerance: 0.03 m\n"),
                  "capture", "twice"});
  ExpectRejected({"duplicate in a rung", Replace(v, "  - omega: 3.36 rad/s\n", "  - omega: 3.36 rad/s\n    omega: 3.4 rad/s\n"),
                  "rungs[0].omega", "twice"});
  ExpectRejected({"duplicate parameter", Replace(v, "    m1: 3.499 kg\n", "    m1: 3.499 kg\n    m1: 3.39 kg\n"),
                  "model.parameters.m1", "twice"});
  ExpectRejected({"duplicate ladder", Replace(v, "ladder:\n  spacing: 0.6 m\n", "ladder:\n  spacing: 0.6 m\nladder:\n  spacing: 0.5 m\n"),
                  "ladder", "twice"});
  ExpectRejected({"duplicate bar coordinate", Replace(ListedText(), kBar2, "    - {x: 1.2 m, y: 0.08 m, y: 0.1 m}\n"),
                  "ladder.bars[2].y", "twice"});
}

// A YAML syntax error is reported with its line (1-based, as an editor shows it).
TEST(ControllerConfig, RejectsYamlSyntaxErrorWithLine) {
  const std::string v = ValidText();
  // The fixture's line 13 is "  control_rate: 500 Hz"; an unclosed flow sequence there.
  std::vector<std::string> lines;
  {
    std::size_t begin = 0;
    while (begin < v.size()) {
      const std::size_t end = v.find('\n', begin);
      lines.push_back(v.substr(begin, end - begin));
      begin = end + 1;
    }
  }
  ASSERT_GE(lines.size(), 13u);
  ASSERT_EQ(lines[12], "  control_rate: 500 Hz");
  const std::string bad = Replace(v, "  control_rate: 500 Hz\n", "  control_rate: [500 Hz\n");
  try {
    brachio::config::ParseConfig(bad, "bad.yaml");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("YAML syntax error"), std::string::npos) << e.what();
    // yaml-cpp notices the unclosed '[' at or after the line it opens on.
    const auto at = e.field().find("line ");
    ASSERT_NE(at, std::string::npos) << e.what();
    const int line = std::stoi(e.field().substr(at + 5));
    EXPECT_GE(line, 13) << e.what();
    EXPECT_LE(line, 15) << e.what();
  }
  // A tab in the indentation: YAML forbids it.
  try {
    brachio::config::ParseConfig(Replace(v, "  kind: ladder\n", "\tkind: ladder\n"), "bad.yaml");
    ADD_FAILURE() << "accepted a tab";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line"), std::string::npos) << e.what();
  }
}

TEST(ControllerConfig, LoadMissingFileIsInputError) {
  const std::string path = Data("no_such_config.yaml");
  try {
    brachio::config::LoadConfig(path);
    ADD_FAILURE() << "loaded a missing file";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path);
  }
}

// --- saving an invalid config --------------------------------------------------------------------

TEST_F(ConfigFiles, SaveOfInvalidConfigWritesNothing) {
  std::vector<ControllerConfig> bad;
  ControllerConfig no_rungs = BaseConfig();
  no_rungs.rungs.clear();
  bad.push_back(no_rungs);
  ControllerConfig zero_omega = BaseConfig();
  zero_omega.rungs[0].omega = 0.0;
  bad.push_back(zero_omega);
  ControllerConfig far = BaseConfig();  // bar 2 is 1.5 m from bar 1
  far.ladder = Ladder::FromBars({{0.0, 0.0}, {0.6, 0.0}, {2.1, 0.0}});
  bad.push_back(far);
  ControllerConfig backwards = BaseConfig();
  backwards.ladder = Ladder::FromBars({{0.0, 0.0}, {0.6, 0.0}, {0.3, 0.1}});
  bad.push_back(backwards);
  ControllerConfig nan_bar = BaseConfig();
  nan_bar.ladder = Ladder::FromBars({{0.0, 0.0}, {0.6, std::numeric_limits<double>::quiet_NaN()}, {1.2, 0.0}});
  bad.push_back(nan_bar);
  ControllerConfig rung_count = BaseConfig();  // one rung for two swings
  rung_count.ladder = Ladder::FromSpacings({0.6, 0.55});
  bad.push_back(rung_count);
  ControllerConfig two_rungs = BaseConfig();  // two rungs, no arms, on a regular ladder
  two_rungs.rungs.push_back(Rung{3.0});
  bad.push_back(two_rungs);
  ControllerConfig spacing = BaseConfig();
  spacing.ladder = Ladder::Regular(std::numeric_limits<double>::infinity());
  bad.push_back(spacing);
  ControllerConfig validation = Configs()[5];
  validation.validation->success = 0.5;  // below its interval
  bad.push_back(validation);
  ControllerConfig speed = BaseConfig();
  speed.capture_max_speed = 0.0;
  bad.push_back(speed);
  ControllerConfig rate = BaseConfig();
  rate.control_rate = 0.0;
  bad.push_back(rate);
  ControllerConfig nan_tolerance = BaseConfig();
  nan_tolerance.capture_tolerance = std::numeric_limits<double>::quiet_NaN();
  bad.push_back(nan_tolerance);
  ControllerConfig mass = BaseConfig();
  mass.model.parameters.m1 = -1.0;
  bad.push_back(mass);
  ControllerConfig swing = BaseConfig();
  swing.swingup = SwingUpLawConfig{};  // gains left at zero
  bad.push_back(swing);
  for (std::size_t i = 0; i < bad.size(); ++i) {
    SCOPED_TRACE(i);
    const fs::path path = dir_ / "c.yaml";
    EXPECT_THROW(brachio::config::SaveConfig(path.string(), bad[i]), InputError);
    EXPECT_FALSE(fs::exists(path));
    EXPECT_TRUE(Files().empty()) << "left behind: " << (Files().empty() ? "" : Files()[0]);
  }
  // An existing file is not touched by a failed save.
  const fs::path path = dir_ / "c.yaml";
  brachio::config::SaveConfig(path.string(), BaseConfig());
  const std::string before = ReadText(path);
  EXPECT_THROW(brachio::config::SaveConfig(path.string(), zero_omega), InputError);
  EXPECT_EQ(ReadText(path), before);
  EXPECT_EQ(Files().size(), 1u);
}

}  // namespace

namespace {

// The sensor watchdog: optional in a file (files from before it existed keep the 0.05 s
// default), read with its unit when present, and bounded from two control periods to 1 s.
TEST(ControllerConfig, WatchdogIsOptionalReadAndBounded) {
  const std::string v = ValidText();
  EXPECT_EQ(brachio::config::ParseConfig(v, "v.yaml").watchdog, 0.05);  // the fixture has none: the default
  const std::string with = Replace(v, "  control_rate: 500 Hz\n", "  control_rate: 500 Hz\n  watchdog: 0.1 s\n");
  EXPECT_EQ(brachio::config::ParseConfig(with, "w.yaml").watchdog, 0.1);
  ExpectRejected({"watchdog in Hz", Replace(v, "  control_rate: 500 Hz\n", "  control_rate: 500 Hz\n  watchdog: 10 Hz\n"),
                  "timing.watchdog", "unit"});
  ExpectRejected({"watchdog under two ticks", Replace(v, "  control_rate: 500 Hz\n", "  control_rate: 500 Hz\n  watchdog: 0.001 s\n"),
                  "timing.watchdog", "out of range"});
  ExpectRejected({"watchdog over 1 s", Replace(v, "  control_rate: 500 Hz\n", "  control_rate: 500 Hz\n  watchdog: 2 s\n"),
                  "timing.watchdog", "out of range"});
}

}  // namespace

namespace {

// --- the laws a config names (config/law_config.h) -------------------------------------------------

// The swing-up section as a config writes it, parsed back field by field: what a law config's
// one description of its fields gives the parser, the writer and the checker.
std::string SwingUpText() { return brachio::config::ConfigToYaml(Configs()[1]); }

TEST(LawConfig, SwingUpSectionIsDescribedOnceForReadingWritingAndChecking) {
  const std::string text = SwingUpText();
  EXPECT_NE(text.find("law:\n  kind: swingup\n  swingup:"), std::string::npos) << text;
  for (const char* line : {"    omega: ", "    ke: ", "    energy_ratio: ", "    pumping: printed-eq10", "    kick:",
                           "      voltage: 3 V", "      duration: 0.1 s"}) {
    EXPECT_NE(text.find(line), std::string::npos) << line << "\n" << text;
  }
  ExpectRejected({"ke missing", Replace(text, text.substr(text.find("    ke: "), text.find('\n', text.find("    ke: ")) - text.find("    ke: ") + 1), ""),
                  "law.swingup.ke", "missing"});
  ExpectRejected({"ke 0", Replace(text, "    ke: 0.47 s/rad^2", "    ke: 0 s/rad^2"), "law.swingup.ke", "out of range"});
  ExpectRejected({"ke in s", Replace(text, "    ke: 0.47 s/rad^2", "    ke: 0.47 s"), "law.swingup.ke", ""});
  ExpectRejected({"unknown pumping", Replace(text, "pumping: printed-eq10", "pumping: theta"), "law.swingup.pumping", "theta"});
  ExpectRejected({"unknown key", Replace(text, "    kick:", "    gain: 1\n    kick:"), "law.swingup.gain", "unknown key"});
  ExpectRejected({"kick over the limit", Replace(text, "voltage: 3 V", "voltage: 50 V"), "law.swingup.kick.voltage",
                  "voltage limit"});
  ExpectRejected({"kick of 0 V", Replace(text, "voltage: 3 V", "voltage: 0 V"), "law.swingup.kick.voltage", "out of range"});
  ExpectRejected({"kick of 10 s", Replace(text, "duration: 0.1 s", "duration: 10 s"), "law.swingup.kick.duration",
                  "out of range"});
  ExpectRejected({"no section", Replace(text, "  swingup:", "  swingup_old:"), "law.swingup_old", "unknown key"});
}

// MakeLaw builds the law a config names with the config's numbers: its parameter vector is
// (ω, K_e, Ē* = R·½ω²(π/2)²), and the ladder law of rung i has that rung's ω and no pumping.
TEST(LawConfig, MakeLawBuildsTheNamedLawWithItsParameters) {
  const ControllerConfig c = Configs()[1];
  const auto& gains = std::get<SwingUpLawConfig>(*c.swingup);
  const auto swingup = brachio::config::MakeLaw(*c.swingup, c.model.parameters);
  using brachio::control::TargetDynamicsLaw;
  EXPECT_EQ(swingup->parameters()[TargetDynamicsLaw::kOmega], gains.omega);
  EXPECT_EQ(swingup->parameters()[TargetDynamicsLaw::kKe], gains.ke);
  EXPECT_NEAR(swingup->parameters()[TargetDynamicsLaw::kEnergyTarget],
              gains.energy_ratio * 0.5 * gains.omega * gains.omega * M_PI * M_PI / 4.0, 1e-12);
  EXPECT_EQ(swingup->ParameterIndex("ke"), TargetDynamicsLaw::kKe);
  EXPECT_EQ(swingup->ParameterIndex("nothing"), -1);
  EXPECT_TRUE(swingup->controller_model() == c.model.parameters);
  const auto ladder = brachio::config::MakeLaw(c.RungLaw(0), c.model.parameters);
  EXPECT_EQ(ladder->parameters()[TargetDynamicsLaw::kOmega], c.rungs[0].omega);
  EXPECT_EQ(ladder->parameters()[TargetDynamicsLaw::kKe], 0.0);
  EXPECT_EQ(brachio::config::RoleOf(*c.swingup), brachio::config::LawRole::kSwingUp);
  EXPECT_EQ(brachio::config::RoleOf(c.RungLaw(0)), brachio::config::LawRole::kRung);
  ASSERT_NE(brachio::config::KickOf(*c.swingup), nullptr);
  EXPECT_EQ(brachio::config::KickOf(c.RungLaw(0)), nullptr);
  // The summary and the JSON name every field.
  const std::string summary = brachio::config::DescribeLaw(*c.swingup);
  for (const char* field : {"omega", "ke", "energy_ratio", "pumping printed-eq10", "kick.voltage 3 V", "kick.duration 0.1 s"}) {
    EXPECT_NE(summary.find(field), std::string::npos) << field << ": " << summary;
  }
  const nlohmann::json j = brachio::config::LawFieldsJson(*c.swingup);
  EXPECT_EQ(j.at("ke").get<double>(), gains.ke);
  EXPECT_EQ(j.at("pumping").get<std::string>(), "printed-eq10");
  EXPECT_EQ(j.at("kick").at("duration").get<double>(), 0.1);
}

// A rung law is not a swing-up stage.
TEST(LawConfig, ARungLawCannotBeTheSwingUpStage) {
  ControllerConfig c = BaseConfig();
  c.swingup = brachio::config::LadderLawConfig{3.0};
  EXPECT_THROW(brachio::config::Validate(c, "c.yaml"), InputError);
}

// A config listing more rungs than a task may run is refused when it is read, not later.
TEST(ControllerConfig, RejectsMoreThanTenThousandRungs) {
  std::string rungs, version1;
  for (int i = 0; i < 10001; ++i) {
    rungs += "  - omega: 3.36 rad/s\n";
    version1 += "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n";
  }
  ExpectRejected({"10001 rungs", Replace(ValidText(), "rungs:\n  - omega: 3.36 rad/s\n", "rungs:\n" + rungs), "rungs",
                  "at most 10000"});
  ExpectRejected({"10001 version 1 rungs",
                  Replace(Version1Text(), "rungs:\n  - spacing: 0.6 m\n    omega: 3.36 rad/s\n", "rungs:\n" + version1), "rungs",
                  "at most 10000"});
}

}  // namespace
