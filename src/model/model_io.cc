#include "brachio/model/model_io.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "brachio/common/error.h"
#include "brachio/common/suggest.h"
#include "common/yaml_io.h"

namespace brachio::model {

namespace {

// The model file, described once: its parser, writer, checks and reference come from here.
template <class Self, class V>
void VisitModelFile(Self& m, V& v) {
  v.Text("model", m.name, ReferenceOnly("the model's name"));
  v.Text("description", m.description, ReferenceOnly("what the model is"), /*optional=*/true);
  v.TextMap("provenance", m.provenance, ReferenceOnly("texts saying what made the model (an import's URDF and its SHA-256, a fit)"));
  VisitParametersAndLimits(m, v);
}

}  // namespace

std::vector<std::string> PresetNames() {
  std::vector<std::string> names;
  for (const auto& preset : internal::EmbeddedPresets()) names.emplace_back(preset.name);
  return names;
}

RobotModel ParseModel(std::string_view yaml_text, const std::string& source) {
  const YAML::Node root = yaml::Parse(yaml_text, source);
  if (!root.IsMap()) throw InputError(source, "", "expected a YAML map with keys model, parameters, limits");
  RobotModel model;
  yaml::ReadFields(root, model, [](auto& m, auto& v) { VisitModelFile(m, v); }, source, "");
  if (model.name.empty()) throw InputError(source, "model", "missing (expected the model's name)");
  model.source = source;
  Validate(model, source, "", /*for_laws=*/false);
  return model;
}

RobotModel LoadModel(const std::string& name_or_path) {
  // A name with a '/' or '.' is a path; so is a plain name that is not a preset but names
  // something on disk (it is then read, or refused, as the file it is).
  std::error_code ec;
  const bool looks_like_path = name_or_path.find('/') != std::string::npos ||
                               name_or_path.find('.') != std::string::npos;
  const bool is_preset = [&] {
    for (const auto& preset : internal::EmbeddedPresets()) {
      if (name_or_path == preset.name) return true;
    }
    return false;
  }();
  if (!looks_like_path && (is_preset || !std::filesystem::exists(name_or_path, ec))) {
    for (const auto& preset : internal::EmbeddedPresets()) {
      if (name_or_path == preset.name) return ParseModel(preset.text, preset.path);
    }
    std::string list;
    for (const auto& n : PresetNames()) list += (list.empty() ? "" : ", ") + n;
    throw InputError(name_or_path, "model",
                     fmt::format("unknown preset{} (expected one of {}, or a path to a .yaml file)",
                                 DidYouMean(name_or_path, PresetNames()), list));
  }
  return ParseModel(yaml::ReadFileText(name_or_path, "model"), name_or_path);
}

std::string ModelToYaml(const RobotModel& model) {
  return yaml::WriteFields(model, [](auto& m, auto& v) { VisitModelFile(m, v); }, 0);
}

std::string QuotedYaml(const std::string& text) { return yaml::Quoted(text); }

std::string ParametersAndLimitsYaml(const RobotModel& model, int indent) {
  return yaml::WriteFields(model, [](auto& m, auto& v) { VisitParametersAndLimits(m, v); }, indent);
}

std::string ModelFormatReference() {
  return yaml::ReferenceTable(yaml::FieldsReference<RobotModel>([](auto& m, auto& v) { VisitModelFile(m, v); }));
}

}  // namespace brachio::model
