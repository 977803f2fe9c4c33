#pragma once
/// @file Robot models from YAML: the presets in problems/models/ and user files.
///
/// A model argument anywhere in brachio is a preset name (`table1`, `ladder-tuned`,
/// `swingup-tuned`, `point-mass`) or a path to a YAML file of the same form:
///
///     model: table1
///     description: Table 1 of the paper
///     provenance:        # optional: texts saying where the model came from (an import's URDF, hash)
///       urdf: robot.urdf
///     parameters:
///       m1: 3.499 kg
///       ...            # every field of Parameters, each with its unit
///     limits:
///       voltage: 10 V
///       elbow_speed: 720 deg/s
///       theta2: 170 deg
///
/// Every field is required, unknown keys are rejected, and the parameters are validated.
/// The presets are compiled into the library from problems/models/*.yaml.

#include <string>
#include <string_view>
#include <vector>

#include "brachio/common/quantity.h"
#include "brachio/model/parameters.h"

namespace brachio::model {

/// The parameters' and limits' fields in file order (kParameterFields, kLimitFields).
inline const decltype(kParameterFields)& ParameterFields() noexcept { return kParameterFields; }
inline const decltype(kLimitFields)& LimitFields() noexcept { return kLimitFields; }

/// The model file format as a Markdown table, from its one description (docs/formats.md).
std::string ModelFormatReference();

/// Names of the built-in presets.
std::vector<std::string> PresetNames();

/// Loads a preset by name or a model file by path. Throws InputError on bad input.
RobotModel LoadModel(const std::string& name_or_path);

/// Parses a model from YAML text; `source` names it in errors.
RobotModel ParseModel(std::string_view yaml_text, const std::string& source);

/// Writes a model as YAML text in the file format above (round-trips through ParseModel).
std::string ModelToYaml(const RobotModel& model);

/// The `parameters:` and `limits:` maps of a model as YAML lines indented by `indent` spaces
/// (the part a model file and a controller config's model section share).
std::string ParametersAndLimitsYaml(const RobotModel& model, int indent);

/// A YAML scalar, double-quoted and escaped.
std::string QuotedYaml(const std::string& text);

namespace internal {
struct EmbeddedPreset {
  const char* name;
  const char* path;
  const char* text;
};
const std::vector<EmbeddedPreset>& EmbeddedPresets();
}  // namespace internal

}  // namespace brachio::model
