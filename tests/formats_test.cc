// The field descriptions (common/fields.h, src/common/yaml_io.h): one description of a format
// drives its reader, writer, checks, JSON and reference; `brachio formats` is docs/formats.md.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/model/model_io.h"
#include "cli_harness.h"
#include "common/yaml_io.h"

namespace {

namespace fs = std::filesystem;
using brachio::Bounds;
using brachio::InputError;
using brachio::Unit;

// A hypothetical new format, described once: a world of bars.
struct Bar {
  double x = 0.0, y = 0.0;
  template <class Self, class V>
  static void VisitFields(Self& b, V& v) {
    v.Quantity("x", b.x, Unit::kMeter, Bounds::Between(-10.0, 10.0), "along the ladder");
    v.Quantity("y", b.y, Unit::kMeter, Bounds::Between(-10.0, 10.0), "up");
  }
};

struct World {
  std::string name;
  double spacing = 0.6;
  std::vector<Bar> bars;
  template <class Self, class V>
  static void VisitFields(Self& w, V& v) {
    v.Text("name", w.name, "the world's name");
    v.Quantity("spacing", w.spacing, Unit::kMeter, Bounds::Positive().PlausibleUpTo(5.0), "the nominal spacing",
               /*optional=*/true);
    v.List("bars", w.bars, 1, 100, "the handholds in the order taken");
  }
};

World Read(const std::string& text) {
  World w;
  brachio::yaml::ReadFields(brachio::yaml::Parse(text, "w.yaml"), w, "w.yaml", "");
  brachio::yaml::CheckFields(w, "w.yaml", "");
  return w;
}

void ExpectRejected(const std::string& text, const std::string& field, const std::string& words) {
  try {
    Read(text);
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(FieldDescription, OneDescriptionReadsWritesChecksAndDocumentsANewFormat) {
  const World w = Read("name: lab\nbars:\n  - {x: 0 m, y: 0 m}\n  - {x: 0.55 m, y: 0.1 m}\n");
  EXPECT_EQ(w.name, "lab");
  EXPECT_EQ(w.spacing, 0.6);  // the default of an optional field
  ASSERT_EQ(w.bars.size(), 2u);
  EXPECT_EQ(w.bars[1].x, 0.55);
  EXPECT_EQ(w.bars[1].y, 0.1);

  // Written with units and doc lines; read back to the same values.
  const std::string text = brachio::yaml::WriteFields(w, 0);
  EXPECT_EQ(text,
            "name: \"lab\"  # the world's name\n"
            "spacing: 0.6 m  # the nominal spacing\n"
            "bars:  # the handholds in the order taken\n"
            "  - x: 0 m  # along the ladder\n"
            "    y: 0 m  # up\n"
            "  - x: 0.55 m  # along the ladder\n"
            "    y: 0.1 m  # up\n");
  const World back = Read(text);
  ASSERT_EQ(back.bars.size(), 2u);
  EXPECT_EQ(back.bars[1].y, 0.1);

  // JSON in SI units, lists as arrays.
  const nlohmann::json j = brachio::yaml::FieldsToJson(w);
  EXPECT_EQ(j["bars"][1]["x"].get<double>(), 0.55);
  EXPECT_EQ(j["name"], "lab");

  // The reference: one row per field, paths with [] for list elements, defaults of optional fields.
  const std::string rows = brachio::yaml::SelfReference<World>();
  EXPECT_NE(rows.find("| `spacing` | `m` | > 0 m, at most 5 m | `0.6 m` | the nominal spacing |"), std::string::npos)
      << rows;
  EXPECT_NE(rows.find("| `bars` |  | a list of 1 to 100 maps | required |"), std::string::npos) << rows;
  EXPECT_NE(rows.find("| `bars[].y` | `m` | -10 to 10 m | required | up |"), std::string::npos) << rows;

  // Errors name the field, from the same description.
  ExpectRejected("name: lab\nbars:\n  - {x: 0 m, y: 0 m}\n  - {x: 11 m, y: 0 m}\n", "bars[1].x", "out of range");
  ExpectRejected("name: lab\nbars:\n  - {x: 0 m, y: 0 s}\n", "bars[0].y", "unit 's' is wrong");
  ExpectRejected("name: lab\nbars:\n  - {x: 0 m}\n", "bars[0].y", "missing");
  ExpectRejected("name: lab\nbars:\n  - {x: 0 m, y: 0 m, z: 1 m}\n", "bars[0].z", "unknown key");
  ExpectRejected("name: lab\nbars: []\n", "bars", "empty");
  ExpectRejected("name: lab\nbars: 3\n", "bars", "expected a list of {x, y}");
  ExpectRejected("name: lab\n", "bars", "missing (expected a list of {x, y})");
  ExpectRejected("name: lab\nspacing: 50 m\nbars:\n  - {x: 0 m, y: 0 m}\n", "spacing", "implausible");
}

// The model's parameters carry their bounds in the one table; the reference states each.
TEST(FieldDescription, ModelReferenceRowsComeFromTheParameterTable) {
  const std::string table = brachio::model::ModelFormatReference();
  for (const auto& f : brachio::model::ParameterFields()) {
    const std::string row = std::string("| `parameters.") + f.name + "` | `" + std::string(brachio::UnitName(f.unit)) + "` |";
    EXPECT_NE(table.find(row), std::string::npos) << row << "\n" << table;
  }
  // Hand-checked: m1 is > 0 and plausible from 1 mg up to 1000 kg, I1 may also be 0, theta2 up to pi.
  EXPECT_NE(table.find("| `parameters.m1` | `kg` | > 0 kg, at least 1e-06 kg, at most 1000 kg | required |"), std::string::npos)
      << table;
  EXPECT_NE(table.find("| `parameters.I1` | `kg*m^2` | >= 0 kg*m^2, at least 1e-20 kg*m^2 or 0, at most 1000 kg*m^2 |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| `limits.theta2` | `rad` | 0 < x <= pi rad | required |"), std::string::npos) << table;
}

// `config check --json` carries the whole config from the file's description: every field, in SI.
TEST(FormatsCommand, ConfigCheckJsonHasEveryFieldOfTheFile) {
  const fs::path work = fs::temp_directory_path() / ("brachio-config-json-" + std::to_string(::getpid()));
  fs::create_directories(work);
  const brachio::testing::CliResult r =
      brachio::testing::RunBrachio(work, work, {"config", "check", brachio::testing::Data("config_valid.yaml"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const nlohmann::json& c = j["config"];
  // The fixture's values as written there (0.6 m, 3.36 rad/s, 500 Hz, 3.499 kg, 170 deg): a
  // version 1 file, its rung's spacing the ladder's.
  EXPECT_EQ(c["ladder"]["spacing"].get<double>(), 0.6);
  EXPECT_EQ(c["rungs"][0]["omega"].get<double>(), 3.36);
  EXPECT_EQ(c["rungs"][0]["arm"], "either");
  EXPECT_EQ(c["capture"]["max_speed"].get<double>(), 2.0);  // the default: version 1 has none
  EXPECT_EQ(c["timing"]["control_rate"].get<double>(), 500.0);
  EXPECT_EQ(c["model"]["parameters"]["m1"].get<double>(), 3.499);
  EXPECT_NEAR(c["model"]["limits"]["theta2"].get<double>(), 170.0 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(c["law"]["kind"], "ladder");
  // The file's version is 1; the config as brachio holds it (and writes it) is version 2.
  EXPECT_EQ(j["schema_version"].get<int>(), 1);
  EXPECT_EQ(c["schema_version"].get<int>(), 2);
  fs::remove_all(work);
}

// docs/formats.md is `brachio formats`' output, byte for byte: regenerate it with
// `build/brachio formats > docs/formats.md` when a format changes.
TEST(FormatsCommand, DocsFormatsIsItsOutput) {
  const fs::path work = fs::temp_directory_path() / ("brachio-formats-" + std::to_string(::getpid()));
  fs::create_directories(work);
  const brachio::testing::CliResult r = brachio::testing::RunBrachio(work, work, {"formats"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.out, brachio::testing::ReadText(fs::path(BRACHIO_SOURCE_DIR) / "docs/formats.md"))
      << "docs/formats.md is stale: build/brachio formats > docs/formats.md";
  for (const char* heading : {"## Robot model", "## Controller config", "## Design problem", "## Study", "## Uncertainty",
                              "## Column map"}) {
    EXPECT_NE(r.out.find(heading), std::string::npos) << heading;
  }
  fs::remove_all(work);
}

}  // namespace
