// Robot models from YAML (presets and user files), physical quantities with units, CSV tables
// and atomic file output: everything brachio reads from or writes to the user's disk.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/csv.h"
#include "brachio/model/model_io.h"
#include "brachio/model/parameters.h"

namespace brachio {
namespace {

namespace fs = std::filesystem;
using model::Limits;
using model::LoadModel;
using model::ModelToYaml;
using model::Parameters;
using model::ParseModel;
using model::RobotModel;

constexpr double kDeg = M_PI / 180.0;

// --- helpers -------------------------------------------------------------------------------

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A fresh, empty directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("brachio_model_io_") + info->test_suite_name() + "_" + info->name() + "_" +
                       std::to_string(::getpid());
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    path_ = fs::temp_directory_path() / name;
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }
  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    return names;
  }

 private:
  fs::path path_;
};

// The text of the table1 preset file, the base of most bad-input cases.
std::string Table1Text() {
  const std::string text = ReadText(fs::path(BRACHIO_SOURCE_DIR) / "problems/models/table1.yaml");
  EXPECT_FALSE(text.empty());
  return text;
}

// `text` with the line starting with `prefix` replaced by `replacement` (removed if empty).
std::string WithLine(const std::string& text, const std::string& prefix, const std::string& replacement) {
  std::istringstream in(text);
  std::string out, line;
  bool found = false;
  while (std::getline(in, line)) {
    if (!found && line.rfind(prefix, 0) == 0) {
      found = true;
      if (!replacement.empty()) out += replacement + "\n";
      continue;
    }
    out += line + "\n";
  }
  EXPECT_TRUE(found) << "no line starting with '" << prefix << "'";
  return out;
}

// Runs `f`, expects an InputError whose what() contains every one of `parts`; returns it.
InputError ExpectInputError(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
  } catch (const InputError& e) {
    const std::string what = e.what();
    for (const auto& p : parts) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
    // One line, as the CLI prints it.
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
    return InputError("", "", "");
  }
  ADD_FAILURE() << "expected InputError, nothing thrown";
  return InputError("", "", "");
}

// Parses the table1 text with one line changed; expects an InputError on `field`.
InputError ExpectBadLine(const std::string& prefix, const std::string& replacement, const std::string& field,
                         const std::vector<std::string>& more = {}) {
  const std::string source = "bad-" + field + ".yaml";
  std::vector<std::string> parts = {source, field};
  parts.insert(parts.end(), more.begin(), more.end());
  const std::string text = WithLine(Table1Text(), prefix, replacement);
  InputError e = ExpectInputError([&] { ParseModel(text, source); }, parts);
  EXPECT_EQ(e.source(), source);
  EXPECT_EQ(e.field(), field);
  return e;
}

Parameters Table1Parameters() {
  Parameters p;
  p.m1 = 3.499;
  p.m2 = 1.232;
  p.I1 = 0.090;
  p.I2 = 0.033;
  p.l1 = 0.50;
  p.l2 = 0.50;
  p.lc1 = 0.414;
  p.lc2 = 0.333;
  p.d1 = 0.02;
  p.d2 = 0.14;
  p.c1 = 0.02;
  p.c2 = 0.45;
  p.K = 1.752;
  p.g = 9.81;
  return p;
}

void ExpectParametersEqual(const Parameters& actual, const Parameters& expected) {
  for (const auto& f : model::ParameterFields()) {
    EXPECT_EQ(actual.*f.member, expected.*f.member) << "field " << f.name;
  }
  EXPECT_TRUE(actual == expected);
}

// --- presets -------------------------------------------------------------------------------

TEST(Presets, NamesAreTheFiveDocumentedPresets) {
  const std::vector<std::string> names = model::PresetNames();
  EXPECT_EQ(names, (std::vector<std::string>{"table1", "ladder-tuned", "swingup-tuned", "point-mass", "acromonk"}));
}

TEST(Presets, EveryPresetLoadsAndValidates) {
  for (const std::string& name : model::PresetNames()) {
    SCOPED_TRACE(name);
    RobotModel m;
    ASSERT_NO_THROW(m = LoadModel(name));
    EXPECT_EQ(m.name, name);
    EXPECT_EQ(m.source, "problems/models/" + name + ".yaml");
    EXPECT_FALSE(m.description.empty());
    EXPECT_NO_THROW(model::Validate(m.parameters, name));
    EXPECT_NO_THROW(model::Validate(m.limits, name));
    EXPECT_EQ(m.parameters.l1, m.parameters.l2);
    EXPECT_NE(m.parameters.ControllabilityNumerator(), 0.0);
    EXPECT_GT(m.limits.voltage, 0.0);
    EXPECT_GT(m.limits.elbow_speed, 0.0);
    EXPECT_GT(m.limits.theta2, 0.0);
    EXPECT_LE(m.limits.theta2, M_PI);
  }
}

TEST(Presets, EmbeddedTextMatchesTheFileInProblemsModels) {
  for (const auto& preset : model::internal::EmbeddedPresets()) {
    SCOPED_TRACE(preset.name);
    EXPECT_EQ(std::string(preset.text), ReadText(fs::path(BRACHIO_SOURCE_DIR) / preset.path));
  }
}

TEST(Presets, Table1IsTable1OfThePaper) {
  const RobotModel m = LoadModel("table1");
  ExpectParametersEqual(m.parameters, Table1Parameters());
  EXPECT_EQ(m.parameters.g, 9.81);  // project convention
}

TEST(Presets, Table1Limits) {
  const Limits l = LoadModel("table1").limits;
  EXPECT_EQ(l.voltage, 10.0);
  EXPECT_DOUBLE_EQ(l.elbow_speed, 720.0 * kDeg);  // 2 x 360 deg/s
  EXPECT_NEAR(l.elbow_speed, 4.0 * M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(l.theta2, 170.0 * kDeg);
}

TEST(Presets, LadderTunedChangesM1M2C2D2) {
  Parameters expected = Table1Parameters();
  expected.m1 = 3.39;
  expected.m2 = 1.30;
  expected.c2 = 0.73;
  expected.d2 = 0.33;
  const RobotModel m = LoadModel("ladder-tuned");
  ExpectParametersEqual(m.parameters, expected);
  EXPECT_TRUE(m.limits == LoadModel("table1").limits);
}

TEST(Presets, SwingupTunedChangesM1M2) {
  Parameters expected = Table1Parameters();
  expected.m1 = 3.39;
  expected.m2 = 1.30;
  const RobotModel m = LoadModel("swingup-tuned");
  ExpectParametersEqual(m.parameters, expected);
  EXPECT_TRUE(m.limits == LoadModel("table1").limits);
}

TEST(Presets, PointMassIsTheSimplifiedModel) {
  const Parameters p = LoadModel("point-mass").parameters;
  EXPECT_DOUBLE_EQ(p.m1 / p.m2, 3.0);
  EXPECT_DOUBLE_EQ(p.m1 + p.m2, 4.8);
  EXPECT_EQ(p.lc1, p.l1);
  EXPECT_EQ(p.lc2, p.l2);
  EXPECT_EQ(p.l1, p.l2);
  EXPECT_EQ(p.I1, 0.0);
  EXPECT_EQ(p.I2, 0.0);
  EXPECT_EQ(p.d1, 0.0);
  EXPECT_EQ(p.d2, 0.0);
  EXPECT_EQ(p.c1, 0.0);
  EXPECT_EQ(p.c2, 0.0);
  EXPECT_GT(p.K, 0.0);
  EXPECT_EQ(p.g, 9.81);
}

// A model written in other units of the same dimensions reads as the same doubles (the prefix is
// applied to the decimal text); what brachio writes back stays in the canonical SI units.
TEST(ModelUnits, PrefixedUnitsReadAsTheirSiValue) {
  std::string text = Table1Text();
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{{"m1: 3.499 kg", "m1: 3499 g"},
                                                                                {"I1: 0.090 kg*m^2", "I1: 900 kg*cm^2"},
                                                                                {"l1: 0.50 m", "l1: 50 cm"},
                                                                                {"lc1: 0.414 m", "lc1: 414 mm"},
                                                                                {"lc2: 0.333 m", "lc2: 33.3cm"},
                                                                                {"c2: 0.45 N*m", "c2: 450 mN*m"},
                                                                                {"voltage: 10 V", "voltage: 10000 mV"},
                                                                                {"elbow_speed: 720 deg/s", "elbow_speed: 120 rpm"}}) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  const RobotModel si = ParseModel(Table1Text(), "table1.yaml");
  const RobotModel prefixed = ParseModel(text, "prefixed.yaml");
  for (const auto& f : model::ParameterFields()) {
    EXPECT_EQ(prefixed.parameters.*f.member, si.parameters.*f.member) << f.name;
  }
  EXPECT_EQ(prefixed.parameters.lc2, 0.333);
  EXPECT_EQ(prefixed.limits.voltage, 10.0);
  EXPECT_DOUBLE_EQ(prefixed.limits.elbow_speed, si.limits.elbow_speed);  // 120 rpm = 720 deg/s = 4π rad/s
  const std::string written = ModelToYaml(prefixed);
  EXPECT_NE(written.find("l1: 0.5 m"), std::string::npos) << written;
  EXPECT_EQ(written.find(" cm"), std::string::npos) << written;
}

// --- round trip ----------------------------------------------------------------------------

void ExpectRoundTrip(const RobotModel& m) {
  const std::string yaml = ModelToYaml(m);
  RobotModel back;
  ASSERT_NO_THROW(back = ParseModel(yaml, "round-trip.yaml")) << yaml;
  for (const auto& f : model::ParameterFields()) {
    EXPECT_EQ(back.parameters.*f.member, m.parameters.*f.member) << "parameter " << f.name << "\n" << yaml;
  }
  for (const auto& f : model::LimitFields()) {
    EXPECT_EQ(back.limits.*f.member, m.limits.*f.member) << "limit " << f.name << "\n" << yaml;
  }
  EXPECT_TRUE(back.parameters == m.parameters);
  EXPECT_EQ(back.pivot_b.has_value(), m.pivot_b.has_value());
  if (m.pivot_b) EXPECT_TRUE(*back.pivot_b == *m.pivot_b);
  EXPECT_TRUE(back.limits == m.limits);
  EXPECT_EQ(back.name, m.name);
  EXPECT_EQ(back.description, m.description);
  EXPECT_EQ(back.source, "round-trip.yaml");
}

TEST(RoundTrip, EveryPreset) {
  for (const std::string& name : model::PresetNames()) {
    SCOPED_TRACE(name);
    ExpectRoundTrip(LoadModel(name));
  }
}

RobotModel AwkwardModel() {
  RobotModel m;
  m.name = "awkward";
  m.description = "values without a short decimal form: 0.1 + 0.2, 1e-17, pi/3; and a # and \"quotes\"";
  Parameters& p = m.parameters;
  p = Table1Parameters();
  p.m1 = 0.1 + 0.2;  // 0.30000000000000004
  p.m2 = 1.0 / 3.0;
  p.I1 = 1e-17;
  p.I2 = std::nextafter(0.033, 1.0);
  p.l1 = p.l2 = 0.1 * 3.0;  // 0.30000000000000004 as well
  p.lc1 = p.l1;             // lc = l is allowed
  p.lc2 = 2.0 / 7.0;
  p.d1 = 1e-17;
  p.d2 = 123.456789123456789;  // many digits, within the plausible 1000 N*m*s/rad
  p.c1 = 0.0;
  p.c2 = std::numeric_limits<double>::min();  // smallest normal, 2.2250738585072014e-308
  p.K = 1.0 + std::numeric_limits<double>::epsilon();
  p.g = 9.80665;
  m.limits.voltage = std::nextafter(1000.0, 0.0);  // the largest double under the plausible 1000 V
  m.limits.elbow_speed = 720.0 * kDeg;
  m.limits.theta2 = M_PI;  // the largest allowed
  EXPECT_NO_THROW(model::Validate(m.parameters, "awkward"));
  EXPECT_NO_THROW(model::Validate(m.limits, "awkward"));
  return m;
}

TEST(RoundTrip, AwkwardValuesAreExact) { ExpectRoundTrip(AwkwardModel()); }

// The optional terms of a real robot and the other arm's pivot: read back exactly, and a model
// without them writes none of their keys (files written before they existed stay as they were).
TEST(RoundTrip, OptionalTermsAndTheOtherPivot) {
  RobotModel m = LoadModel("table1");
  const std::string plain = model::ModelToYaml(m);
  for (const char* key : {"Ia:", "e1:", "e2:", "Td:", "o1:", "o2:", "pivot_b:", "no_load_speed:"}) {
    EXPECT_EQ(plain.find(key), std::string::npos) << key << " written for a model without it:\n" << plain;
  }
  m.parameters.Ia = 0.0123;
  m.parameters.e1 = -0.004;
  m.parameters.e2 = 0.0088;
  m.parameters.Td = 0.005;
  m.parameters.o1 = 0.01;
  m.parameters.o2 = -0.02;
  m.limits.no_load_speed = 30.0;
  m.pivot_b = model::Flipped(m.parameters);
  ExpectRoundTrip(m);
  const std::string yaml = model::ModelToYaml(m);
  EXPECT_NE(yaml.find("pivot_b:"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("  Ia: 0.0123 kg*m^2"), std::string::npos) << yaml;
  EXPECT_EQ(LoadModel("table1").ForPivot(1), LoadModel("table1").parameters);  // no pivot_b: one model
  EXPECT_EQ(m.ForPivot(1), *m.pivot_b);
  EXPECT_FALSE(m.SharesOnePivotModel());
}

// A pivot_b that cannot be the same robot held by its other arm is refused by its field.
TEST(BadModel, OtherPivotOfAnotherRobot) {
  RobotModel m = LoadModel("table1");
  m.pivot_b = model::Flipped(m.parameters);
  m.pivot_b->l1 = 0.45;
  try {
    model::ParseModel(model::ModelToYaml(m), "two.yaml");
    ADD_FAILURE() << "a pivot_b with another length accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "pivot_b.l1") << e.what();
    EXPECT_NE(std::string(e.what()).find("other arm"), std::string::npos) << e.what();
  }
  m.pivot_b = model::Flipped(m.parameters);
  m.pivot_b->K = 2.0;
  try {
    model::ParseModel(model::ModelToYaml(m), "two.yaml");
    ADD_FAILURE() << "a pivot_b with another drive accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "pivot_b.K") << e.what();
  }
}

// A name is any YAML string; ModelToYaml must quote it when YAML needs quotes.
TEST(RoundTrip, NameNeedingQuotes) {
  for (const char* name : {"robot: v2", "robot #2", "'quoted'", "- dash", "123", "true"}) {
    SCOPED_TRACE(name);
    RobotModel m = LoadModel("table1");
    m.name = name;
    ExpectRoundTrip(m);
  }
}

TEST(RoundTrip, ModelWithoutDescription) {
  RobotModel m = LoadModel("point-mass");
  m.description.clear();
  ExpectRoundTrip(m);
}

TEST(RoundTrip, FileWrittenAndLoadedBack) {
  TempDir dir;
  const RobotModel m = AwkwardModel();
  const std::string path = (dir / "awkward.yaml").string();
  io::WriteFileAtomically(path, ModelToYaml(m));
  const RobotModel back = LoadModel(path);
  EXPECT_TRUE(back.parameters == m.parameters);
  EXPECT_TRUE(back.limits == m.limits);
  EXPECT_EQ(back.source, path);
}

// --- loading files -------------------------------------------------------------------------

TEST(LoadModel, FromAFilePath) {
  TempDir dir;
  const std::string path = (dir / "robot.yaml").string();
  WriteText(path, WithLine(Table1Text(), "model:", "model: my-robot"));
  const RobotModel m = LoadModel(path);
  EXPECT_EQ(m.name, "my-robot");
  EXPECT_EQ(m.source, path);
  ExpectParametersEqual(m.parameters, Table1Parameters());
  EXPECT_TRUE(m.limits == LoadModel("table1").limits);
}

TEST(LoadModel, FixtureWithUnitSpellingVariants) {
  const std::string path = std::string(BRACHIO_SOURCE_DIR) + "/tests/data/model_valid.yaml";
  const RobotModel m = LoadModel(path);
  EXPECT_EQ(m.name, "my-robot");
  EXPECT_EQ(m.description, "Table 1 copy: a user file with comments, 'quotes' and a colon: here");
  ExpectParametersEqual(m.parameters, Table1Parameters());
}

TEST(LoadModel, RelativePathInTheCurrentDirectory) {
  TempDir dir;
  const fs::path old = fs::current_path();
  WriteText(dir / "robot.yaml", Table1Text());
  fs::current_path(dir.path());
  RobotModel m;
  EXPECT_NO_THROW(m = LoadModel("robot.yaml"));
  fs::current_path(old);
  EXPECT_EQ(m.name, "table1");
  EXPECT_EQ(m.source, "robot.yaml");
}

// --- bad input -----------------------------------------------------------------------------

TEST(BadModel, UnknownPreset) {
  const InputError e = ExpectInputError([] { LoadModel("nosuch"); }, {"nosuch", "unknown preset", "table1"});
  EXPECT_EQ(e.source(), "nosuch");
}

TEST(BadModel, MissingFile) {
  const InputError e = ExpectInputError([] { LoadModel("/nonexistent/robot.yaml"); },
                                        {"/nonexistent/robot.yaml", "cannot open"});
  EXPECT_EQ(e.source(), "/nonexistent/robot.yaml");
}

TEST(BadModel, YamlSyntaxErrorNamesTheLine) {
  // An unclosed flow sequence in the m1 line.
  const std::string text = WithLine(Table1Text(), "  m1:", "  m1: [3.499 kg");
  const InputError e = ExpectInputError([&] { ParseModel(text, "syntax.yaml"); }, {"syntax.yaml", "line ", "YAML"});
  EXPECT_EQ(e.source(), "syntax.yaml");
  EXPECT_EQ(e.field().rfind("line ", 0), 0u) << e.field();
}

TEST(BadModel, YamlSyntaxErrorLineNumberIsRight) {
  const std::string text = "model: x\nparameters:\n  m1: 3 kg\n   m2: 1 kg\n  : : :\n";
  const InputError e = ExpectInputError([&] { ParseModel(text, "syntax.yaml"); }, {"syntax.yaml", "line 4"});
  (void)e;
}

TEST(BadModel, YamlSyntaxErrorFromFile) {
  const std::string path = std::string(BRACHIO_SOURCE_DIR) + "/tests/data/model_syntax_error.yaml";
  ExpectInputError([&] { LoadModel(path); }, {path, "line ", "YAML syntax error"});
}

TEST(BadModel, MissingField) {
  ExpectBadLine("  m1:", "", "parameters.m1", {"missing", "kg"});
}

TEST(BadModel, MissingG) {
  ExpectBadLine("  g:", "", "parameters.g", {"missing", "m/s^2"});
}

TEST(BadModel, MissingLimit) {
  ExpectBadLine("  theta2:", "", "limits.theta2", {"missing", "rad"});
}

TEST(BadModel, MissingSections) {
  const std::string text = "model: x\n";
  ExpectInputError([&] { ParseModel(text, "empty.yaml"); }, {"empty.yaml", "parameters", "missing"});
  ExpectInputError([&] { ParseModel("", "blank.yaml"); }, {"blank.yaml"});
  ExpectInputError([&] { ParseModel("- 1\n- 2\n", "list.yaml"); }, {"list.yaml", "map"});
  ExpectBadLine("model:", "", "model", {"missing"});
}

TEST(BadModel, NegativeMass) {
  ExpectBadLine("  m1:", "  m1: -3.499 kg", "parameters.m1", {"> 0", "-3.499"});
  ExpectBadLine("  m2:", "  m2: 0 kg", "parameters.m2", {"> 0"});
}

TEST(BadModel, NegativeInertia) { ExpectBadLine("  I1:", "  I1: -0.09 kg*m^2", "parameters.I1", {">= 0"}); }

TEST(BadModel, CentreOfMassBeyondTheLink) {
  ExpectBadLine("  lc1:", "  lc1: 0.51 m", "parameters.lc1", {"0.51", "l1", "0.5"});
  ExpectBadLine("  lc2:", "  lc2: 0.6 m", "parameters.lc2", {"0.6", "l2"});
}

// Unequal links are a physical robot (identification fits them); the target-dynamics laws refuse
// them where a law is designed or configured, naming the same field.
TEST(BadModel, UnequalLinkLengthsLoadButNoLawUsesThem) {
  RobotModel m = LoadModel("table1");
  m.parameters.l2 = 0.6;
  const RobotModel loaded = ParseModel(ModelToYaml(m), "unequal.yaml");
  EXPECT_EQ(loaded.parameters.l2, 0.6);
  const InputError e = ExpectInputError([&] { model::ValidateForTargetDynamics(loaded.parameters, "unequal.yaml"); },
                                        {"unequal.yaml", "0.6", "l1", "0.5"});
  EXPECT_EQ(e.field(), "parameters.l2");
  EXPECT_NE(model::TargetDynamicsProblem(loaded.parameters).find("l2: l2 = 0.6 m differs"), std::string::npos);
  EXPECT_EQ(model::TargetDynamicsProblem(LoadModel("table1").parameters), "");
}

// A name or description that is not UTF-8 text is refused: ModelToYaml could not write it back
// (yaml-cpp's writer puts U+FFFD for such bytes and for noncharacters), nor could --json print
// it. fuzz_model found it (bytes 0xFF in the description); fuzz/corpus/model/regress-*.
TEST(BadModel, TextThatIsNotUtf8) {
  ExpectBadLine("description:", "description: \"Table 1 \xff\xff\"", "description", {"not UTF-8"});
  ExpectBadLine("model:", "model: tabl\xe5" "1", "model", {"not UTF-8"});
  ExpectBadLine("model:", "model: \"bad \\uFFFF\"", "model", {"not UTF-8"});      // a noncharacter, escaped
  ExpectBadLine("model:", "model: cut\xe2\x82", "model", {"not UTF-8"});            // a sequence cut short
  ExpectBadLine("model:", "model: over\xc0\xaflong", "model", {"not UTF-8"});     // an overlong '/'
  // Non-ASCII UTF-8 is text like any other.
  const RobotModel m = ParseModel(WithLine(Table1Text(), "model:", "model: \"θ₂ robot ✓ \U0001F916\""), "utf8.yaml");
  EXPECT_EQ(m.name, "θ₂ robot ✓ \U0001F916");
  EXPECT_EQ(ParseModel(ModelToYaml(m), "again.yaml").name, m.name);
}

TEST(BadModel, UnknownKey) {
  ExpectBadLine("  m1:", "  m1: 3.499 kg\n  m3: 1 kg", "parameters.m3", {"unknown key", "m1"});
  ExpectBadLine("limits:", "limits:\n  torque: 3 N*m", "limits.torque", {"unknown key"});
  ExpectBadLine("model:", "model: table1\nmass: 3 kg", "mass", {"unknown key"});
}

// YAML requires unique keys; taking one of two values silently would misread the file.
// (yaml-cpp itself does not reject duplicates; today the first m1 wins without a word.)
TEST(BadModel, DuplicateKey) {
  ExpectBadLine("  m2:", "  m2: 1.232 kg\n  m1: 5 kg", "parameters.m1");
}

TEST(BadModel, WrongUnit) {
  const InputError e = ExpectBadLine("  m1:", "  m1: 3.499 m", "parameters.m1", {"'m'", "kg"});
  EXPECT_NE(e.message().find("expected"), std::string::npos);
  ExpectBadLine("  theta2:", "  theta2: 170 deg/s", "limits.theta2", {"rad"});
  ExpectBadLine("  elbow_speed:", "  elbow_speed: 720 deg", "limits.elbow_speed", {"rad/s"});
  ExpectBadLine("  I1:", "  I1: 0.090 kg*m", "parameters.I1", {"kg*m^2"});
  ExpectBadLine("  K:", "  K: 1.752 N*m", "parameters.K", {"N*m/V"});
}

TEST(BadModel, MissingUnit) {
  ExpectBadLine("  m1:", "  m1: 3.499", "parameters.m1", {"no unit", "kg"});
}

TEST(BadModel, NotANumber) {
  ExpectBadLine("  m1:", "  m1: heavy kg", "parameters.m1", {"not a quantity", "kg"});
  ExpectBadLine("  m1:", "  m1: nan kg", "parameters.m1", {"finite"});
  ExpectBadLine("  m1:", "  m1: inf kg", "parameters.m1", {"finite"});
  ExpectBadLine("  m1:", "  m1: [3.499 kg]", "parameters.m1", {"kg"});
  ExpectBadLine("  m1:", "  m1:", "parameters.m1", {"kg"});
  ExpectBadLine("  m1:", "  m1: 1e999 kg", "parameters.m1", {"kg"});
}

TEST(BadModel, NegativeFriction) {
  ExpectBadLine("  d1:", "  d1: -0.02 N*m*s/rad", "parameters.d1", {">= 0"});
  ExpectBadLine("  c2:", "  c2: -0.45 N*m", "parameters.c2", {">= 0"});
}

TEST(BadModel, TorqueConstantMustBePositive) {
  ExpectBadLine("  K:", "  K: 0 N*m/V", "parameters.K", {"> 0"});
  ExpectBadLine("  K:", "  K: -1.752 N*m/V", "parameters.K", {"> 0", "-1.752"});
}

TEST(BadModel, BadLimits) {
  ExpectBadLine("  voltage:", "  voltage: 0 V", "limits.voltage", {"> 0"});
  ExpectBadLine("  theta2:", "  theta2: 190 deg", "limits.theta2", {"pi"});
}

// m1 lc1² + I1 + m2 l1² = m2 lc2² + I2 exactly: the elbow cannot drive θ (eq. 6).
Parameters UncontrollableParameters() {
  Parameters p = Table1Parameters();
  p.m1 = 2.0;
  p.lc1 = 0.25;
  p.I1 = 0.125;  // m1 lc1² + I1 = 0.25
  p.m2 = 1.0;
  p.l1 = p.l2 = 0.5;
  p.lc2 = 0.5;   // m2 l1² = m2 lc2² = 0.25
  p.I2 = 0.25;   // = m1 lc1² + I1
  return p;
}

TEST(BadModel, ControllabilityConditionValidate) {
  const Parameters p = UncontrollableParameters();
  ASSERT_EQ(p.ControllabilityNumerator(), 0.0);
  EXPECT_NO_THROW(model::Validate(p, "uncontrollable"));  // physical; no law can drive it
  const InputError e = ExpectInputError([&] { model::ValidateForTargetDynamics(p, "uncontrollable", ""); },
                                        {"uncontrollable", "controllability"});
  EXPECT_EQ(e.field(), "controllability");
}

TEST(BadModel, ControllabilityConditionInAFile) {
  RobotModel m = LoadModel("table1");
  m.name = "uncontrollable";
  m.parameters = UncontrollableParameters();
  const std::string yaml = ModelToYaml(m);
  const RobotModel loaded = ParseModel(yaml, "uncontrollable.yaml");
  const InputError e = ExpectInputError([&] { model::ValidateForTargetDynamics(loaded.parameters, loaded.source); },
                                        {"uncontrollable.yaml", "controllability"});
  EXPECT_EQ(e.field(), "parameters.controllability");
}

TEST(BadModel, ControllabilityAlmostZeroIsRejectedToo) {
  Parameters p = UncontrollableParameters();
  p.I2 = std::nextafter(p.I2, 1.0);
  EXPECT_NE(p.ControllabilityNumerator(), 0.0);
  ExpectInputError([&] { model::ValidateForTargetDynamics(p, "nearly"); }, {"nearly", "controllability"});
  p.I2 = 0.2;  // clearly controllable
  EXPECT_NO_THROW(model::ValidateForTargetDynamics(p, "fine"));
}

TEST(BadModel, ValidateNamesTheFieldWithoutPrefix) {
  Parameters p = Table1Parameters();
  p.m2 = -1.0;
  EXPECT_EQ(ExpectInputError([&] { model::Validate(p, "src"); }, {"src", "m2"}).field(), "m2");
  p = Table1Parameters();
  p.g = 0.0;
  EXPECT_EQ(ExpectInputError([&] { model::Validate(p, "src"); }, {"g"}).field(), "g");
  p = Table1Parameters();
  p.lc1 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ExpectInputError([&] { model::Validate(p, "src"); }, {"lc1", "finite"}).field(), "lc1");
}

TEST(BadModel, ErrorsInAFileNameThePath) {
  const std::string dir = std::string(BRACHIO_SOURCE_DIR) + "/tests/data/";
  ExpectInputError([&] { LoadModel(dir + "model_missing_m1.yaml"); }, {dir + "model_missing_m1.yaml", "parameters.m1"});
  ExpectInputError([&] { LoadModel(dir + "model_negative_mass.yaml"); },
                   {dir + "model_negative_mass.yaml", "parameters.m2"});
  ExpectInputError([&] { LoadModel(dir + "model_lc_exceeds_l.yaml"); },
                   {dir + "model_lc_exceeds_l.yaml", "parameters.lc2"});
}

// --- quantities ----------------------------------------------------------------------------

double Q(const std::string& text, Unit unit) { return ParseQuantity(text, unit, "test", "field"); }

TEST(ParseQuantity, SiUnits) {
  EXPECT_EQ(Q("3.499 kg", Unit::kKilogram), 3.499);
  EXPECT_EQ(Q("3.499kg", Unit::kKilogram), 3.499);
  EXPECT_EQ(Q("  3.499   kg  ", Unit::kKilogram), 3.499);
  EXPECT_EQ(Q("0.5 m", Unit::kMeter), 0.5);
  EXPECT_EQ(Q("-2.5e-3 V", Unit::kVolt), -2.5e-3);
  EXPECT_EQ(Q("9.81 m/s^2", Unit::kMeterPerSecond2), 9.81);
  EXPECT_EQ(Q("1.752 N*m/V", Unit::kNewtonMeterPerVolt), 1.752);
  EXPECT_EQ(Q("0.45 N*m", Unit::kNewtonMeter), 0.45);
  EXPECT_EQ(Q("0.14 N*m*s/rad", Unit::kNewtonMeterSecond), 0.14);
  EXPECT_EQ(Q("0.14 N*m*s", Unit::kNewtonMeterSecond), 0.14);
  EXPECT_EQ(Q("2 s", Unit::kSecond), 2.0);
  EXPECT_EQ(Q("0.5 Hz", Unit::kHertz), 0.5);
  EXPECT_EQ(Q("1.5 rad", Unit::kRadian), 1.5);
  EXPECT_EQ(Q("3.36 rad/s", Unit::kRadianPerSecond), 3.36);
  EXPECT_EQ(Q("1.1", Unit::kDimensionless), 1.1);
}

TEST(ParseQuantity, DegreesBecomeRadians) {
  EXPECT_DOUBLE_EQ(Q("170 deg", Unit::kRadian), 170.0 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(Q("180 deg", Unit::kRadian), M_PI);
  EXPECT_DOUBLE_EQ(Q("-90 deg", Unit::kRadian), -M_PI / 2.0);
  EXPECT_DOUBLE_EQ(Q("720 deg/s", Unit::kRadianPerSecond), 4.0 * M_PI);
  EXPECT_DOUBLE_EQ(Q("360 deg/s", Unit::kRadianPerSecond), 2.0 * M_PI);
}

TEST(ParseQuantity, ProductSpellings) {
  for (const char* text : {"0.09 kg*m^2", "0.09 kg m^2", "0.09 kg·m²", "0.09 kg·m^2", "0.09 kg m²",
                           "0.09 kg * m^2", "0.09 kg*m²"}) {
    SCOPED_TRACE(text);
    double v = 0.0;
    EXPECT_NO_THROW(v = Q(text, Unit::kKilogramMeter2));
    EXPECT_EQ(v, 0.09);
  }
  EXPECT_EQ(Q("0.02 N m s/rad", Unit::kNewtonMeterSecond), 0.02);
  EXPECT_EQ(Q("0.02 N·m·s/rad", Unit::kNewtonMeterSecond), 0.02);
  EXPECT_EQ(Q("0.45 N m", Unit::kNewtonMeter), 0.45);
  EXPECT_EQ(Q("0.45 N·m", Unit::kNewtonMeter), 0.45);
  EXPECT_EQ(Q("1.752 N m/V", Unit::kNewtonMeterPerVolt), 1.752);
  EXPECT_EQ(Q("1.752 N·m/V", Unit::kNewtonMeterPerVolt), 1.752);
}

TEST(ParseQuantity, RejectsWrongUnits) {
  struct Case {
    const char* text;
    Unit unit;
  };
  for (const Case& c : std::vector<Case>{{"3.499 m", Unit::kKilogram},
                                         {"3.499 KG", Unit::kKilogram},
                                         {"0.09 kg*m", Unit::kKilogramMeter2},
                                         {"0.09 kg^2*m", Unit::kKilogramMeter2},
                                         {"170 deg/s", Unit::kRadian},
                                         {"170 degrees", Unit::kRadian},
                                         {"720 deg", Unit::kRadianPerSecond},
                                         {"9.81 m/s", Unit::kMeterPerSecond2},
                                         {"1.752 N*m", Unit::kNewtonMeterPerVolt},
                                         {"1.1 kg", Unit::kDimensionless},
                                         {"3.499 kg kg", Unit::kKilogram},
                                         {"3 s", Unit::kMeter},
                                         {"600 g", Unit::kMeter},
                                         {"90 deg", Unit::kSecond},
                                         {"500 ms", Unit::kHertz},
                                         {"2 Mm", Unit::kMeter},
                                         {"1 cs", Unit::kSecond},
                                         {"1 M", Unit::kMeter}}) {
    SCOPED_TRACE(c.text);
    const InputError e = ExpectInputError([&] { Q(c.text, c.unit); }, {"test", "field", "unit"});
    EXPECT_EQ(e.source(), "test");
    EXPECT_EQ(e.field(), "field");
  }
}

TEST(ParseQuantity, RejectsMissingUnitAndNonNumbers) {
  ExpectInputError([] { Q("3.499", Unit::kKilogram); }, {"no unit", "kg"});
  ExpectInputError([] { Q("kg", Unit::kKilogram); }, {"not a quantity"});
  ExpectInputError([] { Q("", Unit::kKilogram); }, {"not a quantity"});
  ExpectInputError([] { Q("three kg", Unit::kKilogram); }, {"not a quantity"});
  ExpectInputError([] { Q("nan kg", Unit::kKilogram); }, {"finite"});
  ExpectInputError([] { Q("inf m", Unit::kMeter); }, {"finite"});
  ExpectInputError([] { Q("1e999 m", Unit::kMeter); }, {"m"});
}

// A decimal prefix moves the decimal exponent of the number as written: the value is the double
// nearest the exact product, the same double as the SI spelling of the same number reads as.
TEST(ParseQuantity, PrefixesAreCorrectlyRounded) {
  struct Case {
    const char* prefixed;
    const char* si;
    Unit unit;
  };
  for (const Case& c : std::vector<Case>{{"60 cm", "0.6 m", Unit::kMeter},
                                         {"35 cm", "0.35 m", Unit::kMeter},
                                         {"0.3 km", "300 m", Unit::kMeter},
                                         {"350 mm", "0.35 m", Unit::kMeter},
                                         {"7 um", "7e-6 m", Unit::kMeter},
                                         {"7 µm", "7e-6 m", Unit::kMeter},
                                         {"7 μm", "7e-6 m", Unit::kMeter},
                                         {"600 g", "0.6 kg", Unit::kKilogram},
                                         {"3499 g", "3.499 kg", Unit::kKilogram},
                                         {"12 mg", "1.2e-5 kg", Unit::kKilogram},
                                         {"500 ms", "0.5 s", Unit::kSecond},
                                         {"300 us", "3e-4 s", Unit::kSecond},
                                         {"300 µs", "3e-4 s", Unit::kSecond},
                                         {"2.5 kHz", "2500 Hz", Unit::kHertz},
                                         {"300 mV", "0.3 V", Unit::kVolt},
                                         {"450 mN*m", "0.45 N*m", Unit::kNewtonMeter},
                                         {"450 mN m", "0.45 N*m", Unit::kNewtonMeter},
                                         {"450 Nm", "450 N*m", Unit::kNewtonMeter},
                                         {"20 mN*m*s/rad", "0.02 N*m*s/rad", Unit::kNewtonMeterSecond},
                                         {"1752 mN*m/V", "1.752 N*m/V", Unit::kNewtonMeterPerVolt},
                                         {"900 g*cm^2", "9e-5 kg*m^2", Unit::kKilogramMeter2},
                                         {"900 kg*cm^2", "0.09 kg*m^2", Unit::kKilogramMeter2},
                                         {"981 cm/s^2", "9.81 m/s^2", Unit::kMeterPerSecond2},
                                         {"15 mrad", "0.015 rad", Unit::kRadian},
                                         {"15 mrad/s", "0.015 rad/s", Unit::kRadianPerSecond},
                                         {"6e1 cm", "0.6 m", Unit::kMeter},
                                         {"6E+1cm", "0.6 m", Unit::kMeter},
                                         {"0.006e2 m", "0.6 m", Unit::kMeter},
                                         {"-60 cm", "-0.6 m", Unit::kMeter},
                                         {"1e-290 km", "1e-287 m", Unit::kMeter}}) {
    SCOPED_TRACE(c.prefixed);
    EXPECT_EQ(Q(c.prefixed, c.unit), Q(c.si, c.unit));
  }
  EXPECT_EQ(Q("60 cm", Unit::kMeter), 0.6);
  EXPECT_EQ(Q("35cm", Unit::kMeter), 0.35);  // where multiplying by 0.01 would not be:
  EXPECT_NE(35 * 0.01, 0.35);                // 0.35000000000000003
  ExpectInputError([] { Q("1e308 km", Unit::kMeter); }, {"out of range", "km"});
}

TEST(ParseQuantity, FactorsOfDegreesMinutesAndRpm) {
  EXPECT_EQ(Q("90 deg", Unit::kRadian), 90 * (M_PI / 180.0));
  EXPECT_EQ(Q("90°", Unit::kRadian), Q("90 deg", Unit::kRadian));
  EXPECT_EQ(Q("90 °", Unit::kRadian), Q("90 deg", Unit::kRadian));
  EXPECT_DOUBLE_EQ(Q("60 rpm", Unit::kRadianPerSecond), 2 * M_PI);
  EXPECT_EQ(Q("2 min", Unit::kSecond), 120.0);
}

// Flags take a bare number in their unit; files never do (a bare number there is refused).
TEST(ParseQuantity, BareNumbersOnlyWhereAllowed) {
  const auto flag = [](const char* text, Unit unit) {
    return ParseQuantity(text, unit, "--spacing", "", BareNumber::kAllowed);
  };
  for (const char* text : {"0.6", "0.6m", "0.6 m", "60 cm", "60cm", " 600 mm ", "0.0006 km", "6e-1"}) {
    SCOPED_TRACE(text);
    EXPECT_EQ(flag(text, Unit::kMeter), 0.6);
  }
  EXPECT_EQ(flag("90", Unit::kRadian), 90.0);  // the flag's unit is rad: a bare 90 is 90 rad
  EXPECT_EQ(flag("90 deg", Unit::kRadian), 90 * (M_PI / 180.0));
  EXPECT_EQ(flag("1.1", Unit::kDimensionless), 1.1);
  const InputError e = ExpectInputError([&] { flag("3 s", Unit::kMeter); }, {"unit 's' is wrong", "a length", "cm"});
  EXPECT_EQ(e.source(), "--spacing");
  ExpectInputError([&] { flag("abc", Unit::kMeter); }, {"'abc' is not a quantity", "a length: m"});
  ExpectInputError([&] { flag("", Unit::kMeter); }, {"not a quantity"});
  ExpectInputError([&] { flag("nan", Unit::kMeter); }, {"finite"});
  ExpectInputError([] { Q("0.6", Unit::kMeter); }, {"has no unit", "a length: m"});
}

TEST(UnitScale, OneTableOfSpellings) {
  EXPECT_EQ(UnitScale("ms", Unit::kSecond), 1e-3);
  EXPECT_EQ(UnitScale("deg", Unit::kRadian), M_PI / 180.0);
  EXPECT_EQ(UnitScale("deg/s", Unit::kRadianPerSecond), M_PI / 180.0);
  EXPECT_EQ(UnitScale("N m", Unit::kNewtonMeter), 1.0);
  EXPECT_EQ(UnitScale("N·m", Unit::kNewtonMeter), 1.0);
  EXPECT_EQ(UnitScale("mV", Unit::kVolt), 1e-3);
  EXPECT_EQ(UnitScale("s", Unit::kMeter), 0.0);
  EXPECT_EQ(UnitExpectation(Unit::kMeter), "a length: m, km, cm, mm or um");
}

TEST(FormatQuantity, CanonicalAndRoundTrips) {
  EXPECT_EQ(FormatQuantity(3.499, Unit::kKilogram), "3.499 kg");
  EXPECT_EQ(FormatQuantity(0.09, Unit::kKilogramMeter2), "0.09 kg*m^2");
  EXPECT_EQ(FormatQuantity(1.1, Unit::kDimensionless), "1.1");
  for (const double v : {0.1 + 0.2, 1e-17, 1.0 / 3.0, M_PI, 170.0 * kDeg, 6.02214076e23}) {
    for (const Unit u : {Unit::kKilogram, Unit::kRadian, Unit::kNewtonMeterSecond, Unit::kDimensionless}) {
      EXPECT_EQ(Q(FormatQuantity(v, u), u), v) << FormatQuantity(v, u);
    }
  }
}

// --- CSV -----------------------------------------------------------------------------------

TEST(Csv, WriteReadRoundTripIsExact) {
  TempDir dir;
  io::Table table;
  table.columns = {"t", "theta1", "voltage"};
  table.rows = {{0.0, -0.6435011087932843, 0.658334919614812},
                {0.1 + 0.2, 1e-17, -1.0 / 3.0},
                {1e300, -0.0, std::numeric_limits<double>::min()},
                {0.001, 123456789.123456789, M_PI}};
  const std::string path = (dir / "table.csv").string();
  io::WriteCsv(path, table);
  const io::Table back = io::ReadCsv(path);
  EXPECT_EQ(back.columns, table.columns);
  ASSERT_EQ(back.rows.size(), table.rows.size());
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    ASSERT_EQ(back.rows[r].size(), table.rows[r].size());
    for (std::size_t c = 0; c < table.rows[r].size(); ++c) {
      EXPECT_EQ(back.rows[r][c], table.rows[r][c]) << "row " << r << " column " << c;
    }
  }
  const std::string text = ReadText(path);
  EXPECT_EQ(text.rfind("t,theta1,voltage\n", 0), 0u) << text;
  EXPECT_EQ(dir.Entries(), std::vector<std::string>{"table.csv"});
}

TEST(Csv, HeaderOnlyAndCrLf) {
  TempDir dir;
  io::Table empty;
  empty.columns = {"a", "b"};
  io::WriteCsv((dir / "empty.csv").string(), empty);
  const io::Table back = io::ReadCsv((dir / "empty.csv").string());
  EXPECT_EQ(back.columns, empty.columns);
  EXPECT_TRUE(back.rows.empty());

  WriteText(dir / "crlf.csv", "a,b\r\n1,2\r\n\r\n3,4\r\n");
  const io::Table crlf = io::ReadCsv((dir / "crlf.csv").string());
  EXPECT_EQ(crlf.columns, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(crlf.rows, (std::vector<std::vector<double>>{{1, 2}, {3, 4}}));
}

TEST(Csv, BadInputNamesFileAndLine) {
  TempDir dir;
  const std::string missing = (dir / "missing.csv").string();
  ExpectInputError([&] { io::ReadCsv(missing); }, {missing, "cannot open"});

  const std::string empty = (dir / "empty.csv").string();
  WriteText(empty, "");
  ExpectInputError([&] { io::ReadCsv(empty); }, {empty, "empty"});

  const std::string ragged = (dir / "ragged.csv").string();
  WriteText(ragged, "a,b\n1,2\n3\n");
  EXPECT_EQ(ExpectInputError([&] { io::ReadCsv(ragged); }, {ragged, "line 3", "2 columns"}).field(), "line 3");

  const std::string word = (dir / "word.csv").string();
  WriteText(word, "a,b\n1,2\n3,four\n");
  ExpectInputError([&] { io::ReadCsv(word); }, {word, "line 3", "b", "'four'"});
}

// --- atomic files --------------------------------------------------------------------------

TEST(AtomicFile, WritesWholeFileAndNoTemporary) {
  TempDir dir;
  const std::string path = (dir / "out.txt").string();
  io::WriteFileAtomically(path, std::string("hello\n"));
  EXPECT_EQ(ReadText(path), "hello\n");
  io::WriteFileAtomically(path, [](std::ostream& out) { out << "replaced\n"; });
  EXPECT_EQ(ReadText(path), "replaced\n");
  EXPECT_EQ(dir.Entries(), std::vector<std::string>{"out.txt"});
}

TEST(AtomicFile, ThrowingWriterLeavesTargetAndNoTemporary) {
  TempDir dir;
  const std::string path = (dir / "out.txt").string();
  WriteText(path, "original\n");
  const auto before = fs::last_write_time(path);
  EXPECT_THROW(io::WriteFileAtomically(path,
                                       [](std::ostream& out) {
                                         out << "partial";
                                         out.flush();
                                         throw std::runtime_error("writer failed");
                                       }),
               std::runtime_error);
  EXPECT_EQ(ReadText(path), "original\n");
  EXPECT_EQ(fs::last_write_time(path), before);
  EXPECT_EQ(dir.Entries(), std::vector<std::string>{"out.txt"});
}

TEST(AtomicFile, ThrowingWriterWithoutTargetLeavesNothing) {
  TempDir dir;
  const std::string path = (dir / "new.txt").string();
  EXPECT_THROW(io::WriteFileAtomically(path, [](std::ostream&) { throw InputError("x", "", "boom"); }), InputError);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(dir.Entries().empty());
}

TEST(AtomicFile, MissingDirectoryIsAnInputError) {
  TempDir dir;
  const std::string path = (dir / "no" / "such" / "out.txt").string();
  ExpectInputError([&] { io::WriteFileAtomically(path, std::string("x")); }, {path, "directory"});
  EXPECT_TRUE(dir.Entries().empty());
}

TEST(AtomicFile, TemporaryPathIsBesideTheTarget) {
  const std::string tmp = io::TemporaryPathFor("/some/dir/run.csv");
  EXPECT_EQ(tmp.rfind("/some/dir/run.csv.tmp-", 0), 0u) << tmp;
  EXPECT_EQ(fs::path(tmp).parent_path(), fs::path("/some/dir"));
}

// Numbers beyond a brachiating robot's plausible range (a typo or a wrong unit) are refused
// with the field and the bound named, before anything is simulated with them.
TEST(BadModel, ImplausibleNumbersAreRefusedWithTheirBound) {
  const std::vector<std::pair<double Parameters::*, const char*>> fields = {
      {&Parameters::m1, "m1"}, {&Parameters::m2, "m2"}, {&Parameters::I1, "I1"}, {&Parameters::I2, "I2"},
      {&Parameters::d1, "d1"}, {&Parameters::d2, "d2"}, {&Parameters::c1, "c1"}, {&Parameters::c2, "c2"},
      {&Parameters::K, "K"},   {&Parameters::g, "g"}};
  for (const auto& [member, name] : fields) {
    Parameters p = Table1Parameters();
    p.*member = 1e300;
    try {
      model::Validate(p, "big.yaml");
      ADD_FAILURE() << name << " = 1e300 accepted";
    } catch (const brachio::InputError& e) {
      EXPECT_EQ(e.field(), name) << e.what();
      EXPECT_NE(e.message().find("implausible"), std::string::npos) << e.what();
    }
  }
  Parameters long_arm = Table1Parameters();
  long_arm.l1 = long_arm.l2 = 1e6;
  EXPECT_THROW(model::Validate(long_arm, "long.yaml"), brachio::InputError);
  model::Limits limits;
  limits.voltage = 1e6;
  limits.elbow_speed = 10.0;
  limits.theta2 = 2.0;
  EXPECT_THROW(model::Validate(limits, "limits.yaml"), brachio::InputError);
  limits.voltage = 10.0;
  limits.elbow_speed = 1e6;
  EXPECT_THROW(model::Validate(limits, "limits.yaml"), brachio::InputError);
}

// A YAML file larger than 64 MiB is refused before it is read, naming the file (a sparse file:
// nothing is written to disk, and reading it would take the whole 65 MiB into memory).
TEST(ModelFile, ALargerThanSixtyFourMebibyteFileIsRefusedBeforeItIsRead) {
  const fs::path path = fs::temp_directory_path() / ("brachio-huge-" + std::to_string(::getpid()) + ".yaml");
  { std::ofstream(path.string()) << "model: huge\n"; }
  fs::resize_file(path, (std::uintmax_t{64} << 20) + 1);
  try {
    (void)model::LoadModel(path.string());
    ADD_FAILURE() << "a 64 MiB + 1 byte file was read";
  } catch (const brachio::InputError& e) {
    EXPECT_EQ(e.source(), path.string());
    EXPECT_NE(e.message().find("67108865 bytes: larger than a model file may be (64 MiB)"), std::string::npos) << e.what();
  }
  fs::remove(path);
}

}  // namespace
}  // namespace brachio
