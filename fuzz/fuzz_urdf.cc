// Fuzz target: the URDF import (interop::ImportUrdfText, `brachio model import`). Accepted
// chains reduce to a valid, finite model that ModelToYaml writes and ParseModel reads back equal.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "brachio/interop/urdf_import.h"
#include "brachio/model/model_io.h"
#include "fuzz_util.h"

namespace {

using namespace brachio;

void Check(const std::string& text, const char* pivot, const char* elbow, const char* tip) {
  interop::UrdfImportOptions o;
  o.pivot_link = pivot;
  o.elbow_joint = elbow;
  o.tip_frame = tip;
  std::optional<interop::UrdfImport> r;
  if (!fuzz::ParsesOrRefuses([&] { r = interop::ImportUrdfText(text, "fuzz.urdf", o); }, "ImportUrdfText")) return;
  const model::RobotModel& m = r->model;
  for (const auto& f : model::ParameterFields()) fuzz::RequireFinite(m.parameters.*f.member, f.name);
  for (const auto& f : model::LimitFields()) fuzz::RequireFinite(m.limits.*f.member, f.name);
  fuzz::RequireFinite(r->theta1_offset, "theta1_offset");
  fuzz::RequireFinite(r->offset_gravity_torque, "offset_gravity_torque");
  fuzz::MustNotThrow([&] { model::Validate(m.parameters, "fuzz.urdf"); }, "Validate(parameters) of an import");
  std::string yaml;
  fuzz::MustNotThrow([&] { yaml = model::ModelToYaml(m); }, "ModelToYaml of an import");
  std::optional<model::RobotModel> again;
  fuzz::MustNotThrow([&] { again = model::ParseModel(yaml, "fuzz.yaml"); }, "ParseModel(ModelToYaml(import))");
  fuzz::Require(again->parameters == m.parameters, "import parameters round trip", yaml);
  fuzz::Require(again->provenance == m.provenance, "import provenance round trip", yaml);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Check(text, "hook_1", "joint_1", "hook_2");      // the AcroMonk seed's names
  Check(text, "link1", "elbow", "gripper");        // brachio model export's
  return 0;
}
