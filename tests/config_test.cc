// Tests of the controller config artefact (brachio::config): save → load round trips exactly
// (awkward doubles included), the file states units, loading rejects every kind of bad input
// with an InputError naming the field, and an invalid config is never written.
//
// The rejection tests mutate a hand-written valid file, tests/data/config_valid.yaml (not one
// produced by ConfigToYaml), one line at a time.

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

namespace {

namespace fs = std::filesystem;
using brachio::InputError;
using brachio::config::ControllerConfig;
using brachio::config::SwingUpLawConfig;
using brachio::config::Rung;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string Data(const std::string& name) { return std::string(BRACHIO_SOURCE_DIR) + "/tests/data/" + name; }

std::string ValidText() {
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

ControllerConfig BaseConfig() {
  ControllerConfig c;
  c.model = brachio::model::LoadModel("table1");
  c.rungs = {Rung{0.6, 3.3587702432199618}};  // law kind ladder: no swing-up stage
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

// Three configs: a ladder, a swing-up with gains, and an irregular ladder of three rungs whose
// numbers are awkward doubles (not short decimals, one ulp off short decimals, sums that do not
// round, a subnormal residual).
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
  irregular.rungs = {Rung{0.1 + 0.2, M_PI}, Rung{1.0 / 3.0, std::nextafter(3.36, 4.0)},
                     Rung{std::nextafter(0.6, 0.0), 10.0 / 3.0}};
  irregular.control_rate = 1000.0 / 3.0;
  irregular.gripper_open_lead = 0.1 + 0.2 - 0.2;
  irregular.capture_tolerance = 0.02 * 1.1;
  irregular.model.parameters.m1 = std::nextafter(3.499, 0.0);
  irregular.model.parameters.g = 9.80665;
  irregular.model.limits.elbow_speed = 4.0 * M_PI;
  irregular.model.description = "";
  irregular.provenance.residual = 5e-324;
  out.push_back(irregular);
  return out;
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
    SCOPED_TRACE(c.LawKind() + std::string(" with ") + std::to_string(c.rungs.size()) + " rungs");
    const std::string yaml = brachio::config::ConfigToYaml(c);
    ControllerConfig back;
    ASSERT_NO_THROW(back = brachio::config::ParseConfig(yaml, "round-trip")) << yaml;
    EXPECT_TRUE(back == c) << yaml;
    // Field by field for the awkward ones, so a failure says which (exact equality intended).
    ASSERT_EQ(back.rungs.size(), c.rungs.size());
    for (std::size_t i = 0; i < c.rungs.size(); ++i) {
      EXPECT_EQ(back.rungs[i].spacing, c.rungs[i].spacing) << i;
      EXPECT_EQ(back.rungs[i].omega, c.rungs[i].omega) << i;
    }
    EXPECT_EQ(back.control_rate, c.control_rate);
    EXPECT_EQ(back.gripper_open_lead, c.gripper_open_lead);
    EXPECT_EQ(back.capture_tolerance, c.capture_tolerance);
    EXPECT_EQ(back.provenance.residual, c.provenance.residual);
    EXPECT_EQ(back.provenance.command, c.provenance.command);
    EXPECT_TRUE(back.model.parameters == c.model.parameters);
    EXPECT_TRUE(back.model.limits == c.model.limits);
    EXPECT_EQ(std::string(back.LawKind()), c.LawKind());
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

// The 3-rung config keeps its rung order and the ladder target of rung i is rung i's ω.
TEST(ControllerConfig, IrregularLadderKeepsRungOrder) {
  const ControllerConfig c = Configs()[2];
  const ControllerConfig back = brachio::config::ParseConfig(brachio::config::ConfigToYaml(c), "irregular");
  ASSERT_EQ(back.rungs.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(std::get<brachio::config::LadderLawConfig>(back.RungLaw(i)).omega, c.rungs[i].omega);
    const auto law = brachio::config::MakeLaw(back.RungLaw(i), back.model.parameters);
    EXPECT_EQ(law->parameters()[brachio::control::TargetDynamicsLaw::kOmega], c.rungs[i].omega);
  }
  EXPECT_THROW(back.RungLaw(3), std::out_of_range);
}

TEST_F(ConfigFiles, SaveLoadRoundTripAndUnits) {
  int n = 0;
  for (const ControllerConfig& c : Configs()) {
    const fs::path path = dir_ / ("config" + std::to_string(n++) + ".yaml");
    ASSERT_NO_THROW(brachio::config::SaveConfig(path.string(), c));
    const ControllerConfig back = brachio::config::LoadConfig(path.string());
    EXPECT_TRUE(back == c) << ReadText(path);
    const std::string text = ReadText(path);
    // Every number carries its unit: ω in rad/s, spacing and tolerance in m, rate in Hz, lead in s.
    EXPECT_NE(text.find(" rad/s\n"), std::string::npos) << text;
    EXPECT_NE(text.find(" m\n"), std::string::npos) << text;
    EXPECT_NE(text.find(" Hz\n"), std::string::npos) << text;
    EXPECT_NE(text.find(" s  #"), std::string::npos) << text;  // gripper_open_lead: 0.08 s  # ...
    EXPECT_NE(text.find("schema: brachio.controller-config"), std::string::npos);
    EXPECT_NE(text.find("schema_version: 1"), std::string::npos);
  }
  const std::string ladder = ReadText(dir_ / "config0.yaml");
  EXPECT_NE(ladder.find("spacing: 0.6 m\n"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("omega: 3.3587702432199618 rad/s\n"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("control_rate: 500 Hz\n"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("gripper_open_lead: 0.08 s"), std::string::npos) << ladder;
  EXPECT_NE(ladder.find("tolerance: 0.02 m\n"), std::string::npos) << ladder;
  // Nothing but the three configs is left in the folder (no temporaries).
  EXPECT_EQ(Files().size(), 3u);
}

// The hand-written fixture itself is valid and reads as written (unit conversion of the
// limits: 720 deg/s = 4π rad/s and 170 deg = 17π/18 rad, to 1 ulp-scale rounding, 1e-12).
TEST(ControllerConfig, HandWrittenFixtureLoads) {
  const ControllerConfig c = brachio::config::LoadConfig(Data("config_valid.yaml"));
  ASSERT_EQ(c.rungs.size(), 1u);
  EXPECT_EQ(c.rungs[0].spacing, 0.6);
  EXPECT_EQ(c.rungs[0].omega, 3.36);
  EXPECT_FALSE(c.swingup.has_value());  // law kind ladder
  EXPECT_EQ(std::string(c.LawKind()), "ladder");
  EXPECT_EQ(c.control_rate, 500.0);
  EXPECT_EQ(c.gripper_open_lead, 0.08);
  EXPECT_EQ(c.capture_tolerance, 0.02);
  EXPECT_EQ(c.model.name, "table1");
  EXPECT_EQ(c.model.parameters.m1, 3.499);
  EXPECT_EQ(c.model.parameters.K, 1.752);
  EXPECT_NEAR(c.model.limits.elbow_speed, 4.0 * M_PI, 1e-12);
  EXPECT_NEAR(c.model.limits.theta2, 17.0 * M_PI / 18.0, 1e-12);
  EXPECT_EQ(c.provenance.tool, "brachio 0.1.0");
  EXPECT_EQ(c.provenance.residual, 1e-10);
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
  ExpectRejected({"in a rung", Replace(v, "    omega: 3.36 rad/s\n", "    omega: 3.36 rad/s\n    height: 0 m\n"),
                  "rungs[0].height", "unknown key"});
  ExpectRejected({"in model.parameters", Replace(v, "    m2: 1.232 kg\n", "    m2: 1.232 kg\n    m3: 1 kg\n"),
                  "model.parameters.m3", "unknown key"});
  ExpectRejected({"in provenance", Replace(v, "  tool: \"brachio 0.1.0\"\n", "  tool: \"brachio 0.1.0\"\n  user: x\n"),
                  "provenance.user", "unknown key"});
}

TEST(ControllerConfig, RejectsMissingFields) {
  const std::string v = ValidText();
  ExpectRejected({"rungs", Replace(v, "rungs:\n  - spacing: 0.6 m\n    omega: 3.36 rad/s\n", ""), "rungs", "missing"});
  ExpectRejected({"empty rungs", Replace(v, "rungs:\n  - spacing: 0.6 m\n    omega: 3.36 rad/s\n", "rungs: []\n"),
                  "rungs", ""});
  ExpectRejected({"rung omega", Replace(v, "    omega: 3.36 rad/s\n", ""), "rungs[0].omega", "missing"});
  ExpectRejected({"timing.control_rate", Replace(v, "  control_rate: 500 Hz\n", ""), "timing.control_rate", "missing"});
  ExpectRejected({"model.parameters.m1", Replace(v, "    m1: 3.499 kg\n", ""), "model.parameters.m1", "missing"});
  ExpectRejected({"provenance.tool", Replace(v, "  tool: \"brachio 0.1.0\"\n", ""), "provenance.tool", "missing"});
  ExpectRejected({"law.kind", Replace(v, "law:\n  kind: ladder\n", "law: {}\n"), "law.kind", "missing"});
  ExpectRejected({"law", Replace(v, "law:\n  kind: ladder\n", ""), "law", "missing"});
  ExpectRejected({"capture", Replace(v, "capture:\n  tolerance: 0.02 m\n", ""), "capture", "missing"});
}

TEST(ControllerConfig, RejectsWrongUnits) {
  const std::string v = ValidText();
  ExpectRejected({"omega in Hz", Replace(v, "omega: 3.36 rad/s", "omega: 3.36 Hz"), "rungs[0].omega", "Hz"});
  ExpectRejected({"omega in deg", Replace(v, "omega: 3.36 rad/s", "omega: 3.36 deg"), "rungs[0].omega", "deg"});
  ExpectRejected({"omega without unit", Replace(v, "omega: 3.36 rad/s", "omega: 3.36"), "rungs[0].omega", "no unit"});
  ExpectRejected({"spacing in rad", Replace(v, "spacing: 0.6 m", "spacing: 0.6 rad"), "rungs[0].spacing", "rad"});
  ExpectRejected({"control rate in s", Replace(v, "control_rate: 500 Hz", "control_rate: 500 s"),
                  "timing.control_rate", ""});
  ExpectRejected({"m1 in m", Replace(v, "m1: 3.499 kg", "m1: 3.499 m"), "model.parameters.m1", "a mass"});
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
  ASSERT_EQ(prefixed.rungs.size(), si.rungs.size());
  EXPECT_EQ(prefixed.rungs[0].spacing, 0.6);
  EXPECT_EQ(prefixed.capture_tolerance, si.capture_tolerance);
  EXPECT_EQ(prefixed.capture_tolerance, 0.02);
}

TEST(ControllerConfig, RejectsOutOfRange) {
  const std::string v = ValidText();
  ExpectRejected({"omega 0", Replace(v, "omega: 3.36 rad/s", "omega: 0 rad/s"), "rungs[0].omega", "out of range"});
  ExpectRejected({"omega < 0", Replace(v, "omega: 3.36 rad/s", "omega: -3.36 rad/s"), "rungs[0].omega", "out of range"});
  ExpectRejected({"control rate 0", Replace(v, "control_rate: 500 Hz", "control_rate: 0 Hz"), "timing.control_rate",
                  "out of range"});
  ExpectRejected({"spacing = l1 + l2", Replace(v, "spacing: 0.6 m", "spacing: 1 m"), "rungs[0].spacing", "out of range"});
  ExpectRejected({"spacing > l1 + l2", Replace(v, "spacing: 0.6 m", "spacing: 1.2 m"), "rungs[0].spacing",
                  "out of range"});
  ExpectRejected({"spacing 0", Replace(v, "spacing: 0.6 m", "spacing: 0 m"), "rungs[0].spacing", "out of range"});
  ExpectRejected({"negative tolerance", Replace(v, "tolerance: 0.02 m", "tolerance: -0.01 m"), "capture.tolerance",
                  "out of range"});
  ExpectRejected({"negative lead", Replace(v, "gripper_open_lead: 0.08 s", "gripper_open_lead: -0.08 s"),
                  "timing.gripper_open_lead", "out of range"});
  ExpectRejected({"negative mass", Replace(v, "m2: 1.232 kg", "m2: -1.232 kg"), "model.parameters.m2", ""});
  ExpectRejected({"infinite omega", Replace(v, "omega: 3.36 rad/s", "omega: inf rad/s"), "rungs[0].omega", ""});
}

TEST(ControllerConfig, RejectsSchemaProblems) {
  const std::string v = ValidText();
  ExpectRejected({"newer version", Replace(v, "schema_version: 1", "schema_version: 2"), "schema_version", "upgrade"});
  ExpectRejected({"version 0", Replace(v, "schema_version: 1", "schema_version: 0"), "schema_version", ""});
  ExpectRejected({"version not an integer", Replace(v, "schema_version: 1", "schema_version: one"), "schema_version", ""});
  ExpectRejected({"wrong schema", Replace(v, "schema: brachio.controller-config", "schema: brachio.model"), "schema",
                  "not a controller config"});
  ExpectRejected({"no schema", Replace(v, "schema: brachio.controller-config\n", ""), "schema", "missing"});
  // A newer file is reported as newer even when it also has keys this version does not know.
  ExpectRejected({"newer version with new keys",
                  Replace(Replace(v, "schema_version: 1", "schema_version: 2"), "law:\n", "gains: {}\nlaw:\n"),
                  "schema_version", "upgrade"});
  ExpectRejected({"unknown law", Replace(v, "kind: ladder", "kind: rope"), "law.kind", "rope"});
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
  ExpectRejected({"duplicate in a rung", Replace(v, "    omega: 3.36 rad/s\n", "    omega: 3.36 rad/s\n    omega: 3.4 rad/s\n"),
                  "rungs[0].omega", "twice"});
  ExpectRejected({"duplicate parameter", Replace(v, "    m1: 3.499 kg\n", "    m1: 3.499 kg\n    m1: 3.39 kg\n"),
                  "model.parameters.m1", "twice"});
}

// A YAML syntax error is reported with its line (1-based, as an editor shows it).
TEST(ControllerConfig, RejectsYamlSyntaxErrorWithLine) {
  const std::string v = ValidText();
  // The fixture's line 11 is "  control_rate: 500 Hz"; an unclosed flow sequence there.
  std::vector<std::string> lines;
  {
    std::size_t begin = 0;
    while (begin < v.size()) {
      const std::size_t end = v.find('\n', begin);
      lines.push_back(v.substr(begin, end - begin));
      begin = end + 1;
    }
  }
  ASSERT_GE(lines.size(), 11u);
  ASSERT_EQ(lines[10], "  control_rate: 500 Hz");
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
    EXPECT_GE(line, 11) << e.what();
    EXPECT_LE(line, 13) << e.what();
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
  ControllerConfig far = BaseConfig();
  far.rungs.push_back(Rung{1.5, 3.0});
  bad.push_back(far);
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
  std::string rungs;
  for (int i = 0; i < 10001; ++i) rungs += "  - spacing: 0.6 m\n    omega: 3.36 rad/s\n";
  ExpectRejected({"10001 rungs", Replace(ValidText(), "rungs:\n  - spacing: 0.6 m\n    omega: 3.36 rad/s\n", "rungs:\n" + rungs),
                  "rungs", "at most 10000"});
}

}  // namespace
