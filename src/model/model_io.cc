#include "brachio/model/model_io.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "brachio/common/error.h"
#include "common/yaml_io.h"
#include "model/model_yaml.h"

namespace brachio::model {

const std::vector<ParameterField>& ParameterFields() {
  static const std::vector<ParameterField> fields = {
      {"m1", &Parameters::m1, Unit::kKilogram, "mass of link 1 (pivot side, with the elbow motors)"},
      {"m2", &Parameters::m2, Unit::kKilogram, "mass of link 2"},
      {"I1", &Parameters::I1, Unit::kKilogramMeter2, "inertia of link 1 about its centre of mass"},
      {"I2", &Parameters::I2, Unit::kKilogramMeter2, "inertia of link 2 about its centre of mass"},
      {"l1", &Parameters::l1, Unit::kMeter, "length of link 1 (pivot to elbow)"},
      {"l2", &Parameters::l2, Unit::kMeter, "length of link 2 (elbow to free gripper)"},
      {"lc1", &Parameters::lc1, Unit::kMeter, "pivot to centre of mass of link 1"},
      {"lc2", &Parameters::lc2, Unit::kMeter, "elbow to centre of mass of link 2"},
      {"d1", &Parameters::d1, Unit::kNewtonMeterSecond, "viscous friction at the pivot"},
      {"d2", &Parameters::d2, Unit::kNewtonMeterSecond, "viscous friction at the elbow"},
      {"c1", &Parameters::c1, Unit::kNewtonMeter, "Coulomb friction at the pivot"},
      {"c2", &Parameters::c2, Unit::kNewtonMeter, "Coulomb friction at the elbow"},
      {"K", &Parameters::K, Unit::kNewtonMeterPerVolt, "elbow torque constant (tau = K v_r)"},
      {"g", &Parameters::g, Unit::kMeterPerSecond2, "gravitational acceleration"},
  };
  return fields;
}

const std::vector<LimitField>& LimitFields() {
  static const std::vector<LimitField> fields = {
      {"voltage", &Limits::voltage, Unit::kVolt, "largest |v_r| the motor driver accepts"},
      {"elbow_speed", &Limits::elbow_speed, Unit::kRadianPerSecond, "largest |theta2_dot| of the elbow drive"},
      {"theta2", &Limits::theta2, Unit::kRadian, "largest |theta2| before the mechanical stop"},
  };
  return fields;
}

std::vector<std::string> PresetNames() {
  std::vector<std::string> names;
  for (const auto& preset : internal::EmbeddedPresets()) names.emplace_back(preset.name);
  return names;
}

Parameters ParametersFromYaml(const YAML::Node& node, const std::string& source,
                              const std::string& where) {
  const YAML::Node map = yaml::RequireMap(node, "parameters", source, where);
  const std::string inner = where + "parameters.";
  std::vector<std::string> allowed;
  for (const auto& f : ParameterFields()) allowed.emplace_back(f.name);
  yaml::RejectUnknownKeys(map, allowed, source, inner);
  Parameters p;
  for (const auto& f : ParameterFields()) p.*f.member = yaml::ReadQuantity(map, f.name, f.unit, source, inner);
  // Field names in validation errors carry the same prefix as the file's nesting.
  try {
    Validate(p, source);
  } catch (const InputError& e) {
    throw InputError(e.source(), inner + e.field(), e.message());
  }
  return p;
}

Limits LimitsFromYaml(const YAML::Node& node, const std::string& source, const std::string& where) {
  const YAML::Node map = yaml::RequireMap(node, "limits", source, where);
  const std::string inner = where + "limits.";
  std::vector<std::string> allowed;
  for (const auto& f : LimitFields()) allowed.emplace_back(f.name);
  yaml::RejectUnknownKeys(map, allowed, source, inner);
  Limits limits;
  for (const auto& f : LimitFields()) limits.*f.member = yaml::ReadQuantity(map, f.name, f.unit, source, inner);
  try {
    Validate(limits, source);
  } catch (const InputError& e) {
    // Validate names fields "limits.x"; re-prefix with the nesting of this node.
    throw InputError(e.source(), where + e.field(), e.message());
  }
  return limits;
}

RobotModel ParseModel(std::string_view yaml_text, const std::string& source) {
  const YAML::Node root = yaml::Parse(yaml_text, source);
  if (!root.IsMap()) throw InputError(source, "", "expected a YAML map with keys model, parameters, limits");
  yaml::RejectUnknownKeys(root, {"model", "description", "provenance", "parameters", "limits"}, source, "");
  RobotModel model;
  const YAML::Node name = root["model"];
  if (!name || !name.IsScalar() || name.Scalar().empty()) {
    throw InputError(source, "model", "missing (expected the model's name)");
  }
  yaml::RequireUtf8(name.Scalar(), source, "model");
  model.name = name.Scalar();
  model.source = source;
  if (const YAML::Node d = root["description"]) {
    if (!d.IsScalar()) throw InputError(source, "description", "expected a string");
    yaml::RequireUtf8(d.Scalar(), source, "description");
    model.description = d.Scalar();
  }
  if (const YAML::Node prov = root["provenance"]) {
    if (!prov.IsMap()) throw InputError(source, "provenance", "expected a map of texts (key: text)");
    std::set<std::string> seen;
    for (const auto& item : prov) {
      const std::string key = item.first.IsScalar() ? item.first.Scalar() : "";
      if (key.empty()) throw InputError(source, "provenance", "expected text keys");
      yaml::RequireUtf8(key, source, "provenance");
      if (!seen.insert(key).second) throw InputError(source, "provenance." + key, "given twice");
      if (!item.second.IsScalar()) throw InputError(source, "provenance." + key, "expected a text");
      yaml::RequireUtf8(item.second.Scalar(), source, "provenance." + key);
      model.provenance.emplace_back(key, item.second.Scalar());
    }
  }
  model.parameters = ParametersFromYaml(root, source, "");
  model.limits = LimitsFromYaml(root, source, "");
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
                     fmt::format("unknown preset (expected one of {}, or a path to a .yaml file)", list));
  }
  return ParseModel(yaml::ReadFileText(name_or_path, "model"), name_or_path);
}

std::string ModelToYaml(const RobotModel& model) {
  std::string out = fmt::format("model: {}\n", QuotedYaml(model.name));
  if (!model.description.empty()) out += fmt::format("description: {}\n", QuotedYaml(model.description));
  if (!model.provenance.empty()) {
    out += "provenance:\n";
    for (const auto& [key, text] : model.provenance) out += fmt::format("  {}: {}\n", QuotedYaml(key), QuotedYaml(text));
  }
  return out + ParametersAndLimitsYaml(model, 0);
}

std::string QuotedYaml(const std::string& text) {
  YAML::Emitter e;
  e << YAML::DoubleQuoted << text;
  return e.c_str();
}

std::string ParametersAndLimitsYaml(const RobotModel& model, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  std::string out = pad + "parameters:\n";
  for (const auto& f : ParameterFields()) {
    out += fmt::format("{}  {}: {}  # {}\n", pad, f.name, FormatQuantity(model.parameters.*f.member, f.unit), f.meaning);
  }
  out += pad + "limits:\n";
  for (const auto& f : LimitFields()) {
    out += fmt::format("{}  {}: {}  # {}\n", pad, f.name, FormatQuantity(model.limits.*f.member, f.unit), f.meaning);
  }
  return out;
}

}  // namespace brachio::model
