// Fuzz target: the model YAML (model::ParseModel, problems/models/*.yaml and user model files).
// Accepted models are valid, finite, and written by ModelToYaml parse back to the same model.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "brachio/model/model_io.h"
#include "brachio/model/parameters.h"
#include "fuzz_util.h"

namespace {

using namespace brachio;

void RequireFiniteModel(const model::RobotModel& m) {
  for (const auto& f : model::ParameterFields()) fuzz::RequireFinite(m.parameters.*f.member, f.name);
  for (const auto& f : model::LimitFields()) fuzz::RequireFinite(m.limits.*f.member, f.name);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.yaml";
  std::optional<model::RobotModel> parsed;
  if (!fuzz::ParsesOrRefuses([&] { parsed = model::ParseModel(text, source); }, "ParseModel")) return 0;
  const model::RobotModel& m = *parsed;

  fuzz::Require(!m.name.empty(), "an accepted model has a name");
  RequireFiniteModel(m);
  fuzz::MustNotThrow([&] { model::Validate(m.parameters, source); }, "Validate(parameters) of an accepted model");
  fuzz::MustNotThrow([&] { model::Validate(m.limits, source); }, "Validate(limits) of an accepted model");

  // Written back, it parses to the same model (and the writing is a fixed point).
  std::string yaml;
  fuzz::MustNotThrow([&] { yaml = model::ModelToYaml(m); }, "ModelToYaml of an accepted model");
  std::optional<model::RobotModel> again;
  fuzz::MustNotThrow([&] { again = model::ParseModel(yaml, source); }, "ParseModel(ModelToYaml(model))");
  fuzz::Require(again->name == m.name, "model name round trip", m.name + " -> " + again->name);
  fuzz::Require(again->description == m.description, "model description round trip");
  fuzz::Require(again->provenance == m.provenance, "model provenance round trip", yaml);
  fuzz::Require(again->parameters == m.parameters, "model parameters round trip", yaml);
  fuzz::Require(again->limits == m.limits, "model limits round trip", yaml);
  fuzz::Require(model::ModelToYaml(*again) == yaml, "ModelToYaml is a fixed point", yaml);
  return 0;
}
