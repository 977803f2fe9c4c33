// Fuzz target: the controller config (config::ParseConfig, what `brachio run` executes).
// Accepted configs validate, every number in them is finite, the law can be built, and the text
// ConfigToYaml writes parses back to an equal config (operator==) and is a fixed point.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "brachio/config/controller_config.h"
#include "brachio/config/law_config.h"
#include "brachio/model/model_io.h"
#include "fuzz_util.h"

namespace {

using namespace brachio;

void RequireFiniteJson(const nlohmann::json& j, const std::string& where) {
  if (j.is_object()) {
    for (const auto& [key, value] : j.items()) RequireFiniteJson(value, where + "." + key);
  } else if (j.is_number()) {
    fuzz::RequireFinite(j.get<double>(), where.c_str());
  }
}

void RequireFiniteConfig(const config::ControllerConfig& c) {
  for (const auto& f : model::ParameterFields()) fuzz::RequireFinite(c.model.parameters.*f.member, f.name);
  for (const auto& f : model::LimitFields()) fuzz::RequireFinite(c.model.limits.*f.member, f.name);
  for (const auto& r : c.rungs) fuzz::RequireFinite(r.omega, "rungs[].omega");
  fuzz::RequireFinite(c.ladder.spacing(), "ladder.spacing");
  for (const auto& b : c.ladder.bars()) {
    fuzz::RequireFinite(b.x, "ladder.bars[].x");
    fuzz::RequireFinite(b.y, "ladder.bars[].y");
  }
  fuzz::RequireFinite(c.capture_max_speed, "capture.max_speed");
  fuzz::RequireFinite(c.control_rate, "timing.control_rate");
  fuzz::RequireFinite(c.gripper_open_lead, "timing.gripper_open_lead");
  fuzz::RequireFinite(c.watchdog, "timing.watchdog");
  fuzz::RequireFinite(c.capture_tolerance, "capture.tolerance");
  fuzz::RequireFinite(c.provenance.residual, "provenance.residual");
  if (c.swingup) RequireFiniteJson(config::LawFieldsJson(*c.swingup), "law");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz-config.yaml";
  std::optional<config::ControllerConfig> parsed;
  if (!fuzz::ParsesOrRefuses([&] { parsed = config::ParseConfig(text, source); }, "ParseConfig")) return 0;
  const config::ControllerConfig& c = *parsed;

  fuzz::Require(!c.rungs.empty() && c.rungs.size() <= config::kMaxRungs, "an accepted config has 1 to kMaxRungs rungs");
  RequireFiniteConfig(c);
  fuzz::MustNotThrow([&] { config::Validate(c, source); }, "Validate of an accepted config");
  fuzz::MustNotThrow(
      [&] {
        (void)config::Describe(c);
        if (c.swingup) (void)config::MakeLaw(*c.swingup, c.model.parameters);
        (void)config::MakeLaw(c.RungLaw(0), c.model.parameters);
      },
      "Describe and MakeLaw of an accepted config");

  std::string yaml;
  fuzz::MustNotThrow([&] { yaml = config::ConfigToYaml(c); }, "ConfigToYaml of an accepted config");
  std::optional<config::ControllerConfig> again;
  fuzz::MustNotThrow([&] { again = config::ParseConfig(yaml, source); }, "ParseConfig(ConfigToYaml(config))");
  // A version 1 file is written back as version 2; everything else is the same.
  config::ControllerConfig expected = c;
  expected.schema_version = config::kSchemaVersion;
  fuzz::Require(*again == expected, "config round trip: ParseConfig(ConfigToYaml(c)) == c", yaml);
  fuzz::Require(config::ConfigToYaml(*again) == yaml, "ConfigToYaml is a fixed point", yaml);
  return 0;
}
