#include "brachio/config/controller_config.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <ctime>
#include <optional>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "brachio/common/version.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/hash.h"
#include "brachio/model/model_io.h"
#include "common/yaml_io.h"
#include "config/law_yaml.h"

namespace brachio::config {

const char* ControllerConfig::LawKind() const noexcept {
  return swingup ? LawKindName(*swingup) : LadderLawConfig::kKind;
}

bool ControllerConfig::operator==(const ControllerConfig& o) const noexcept {
  return schema_version == o.schema_version && model.name == o.model.name &&
         model.description == o.model.description && model.parameters == o.model.parameters &&
         model.limits == o.model.limits && swingup == o.swingup && rungs == o.rungs &&
         control_rate == o.control_rate && gripper_open_lead == o.gripper_open_lead &&
         capture_tolerance == o.capture_tolerance && watchdog == o.watchdog && provenance == o.provenance;
}

namespace {

// The config file after its schema and law, described once: the parser, the writer, Validate
// and the format reference all read this. The watchdog is optional in files written before it
// existed; its lower bound (two control periods) depends on the rate and is checked in Validate.
template <class Self, class V>
void VisitConfigBody(Self& c, V& v) {
  v.List("rungs", c.rungs, 1, kMaxRungs, "spacing to the next bar and the ladder omega designed for it");
  v.Group("timing", ReferenceOnly("the control loop and the grippers"), [&] {
    v.Quantity("control_rate", c.control_rate, Unit::kHertz, Bounds::Between(50.0, 20000.0), ReferenceOnly("ticks of the controller"));
    v.Quantity("gripper_open_lead", c.gripper_open_lead, Unit::kSecond, Bounds::Between(0.0, 1.0),
               "open command before the law starts");
    v.Quantity("watchdog", c.watchdog, Unit::kSecond, Bounds::Between(0.0, 1.0, true, false),
               "no fresh sensor reading this long: safe stop", /*optional=*/true);
  });
  v.Group("capture", ReferenceOnly("when the free gripper has the bar"), [&] {
    v.Quantity("tolerance", c.capture_tolerance, Unit::kMeter, Bounds::Between(0.0, 0.2, true, false),
               ReferenceOnly("gripper-to-bar distance that counts as a capture"));
  });
  v.Group("model", "the controller's model: what the law cancels", [&] {
    v.Text("name", c.model.name, ReferenceOnly("the model's name"));
    v.Text("description", c.model.description, ReferenceOnly("what the model is"), /*optional=*/true);
    model::VisitParametersAndLimits(c.model, v);
  });
  v.Group("provenance", ReferenceOnly("what made this config"), [&] { Provenance::VisitFields(c.provenance, v); });
}

constexpr auto kConfigBody = [](auto& c, auto& v) { VisitConfigBody(c, v); };

// law: {kind: ladder} or {kind: K, K: {the law's fields}}.
std::optional<LawConfig> ReadLawSection(const YAML::Node& root, const std::string& source) {
  const YAML::Node law = yaml::RequireMap(root, "law", source, "");
  const std::string kind = yaml::ReadText(law, "kind", source, "law.", true);
  if (kind == LadderLawConfig::kKind) {
    yaml::RejectUnknownKeys(law, {"kind"}, source, "law.");
    return std::nullopt;
  }
  if (!IsLawKind(kind)) throw InputError(source, "law.kind", fmt::format("'{}': expected one of {}", kind, LawKindNames()));
  yaml::RejectUnknownKeys(law, {"kind", kind}, source, "law.");
  const YAML::Node section = law[kind];
  if (!section) throw InputError(source, "law." + kind, "missing (expected a map of the law's fields)");
  if (!section.IsMap()) throw InputError(source, "law." + kind, "expected a map of the law's fields");
  return ReadLaw(kind, section, source, "law." + kind + ".");
}

// The schema first, so that a newer file is reported as such rather than by its keys.
int ReadSchemaVersion(const YAML::Node& root, const std::string& source) {
  const std::string schema = yaml::ReadText(root, "schema", source, "", true);
  if (schema != kSchemaName) {
    throw InputError(source, "schema", fmt::format("'{}' is not a controller config (expected '{}')", schema, kSchemaName));
  }
  const YAML::Node version = root["schema_version"];
  int v = 0;
  if (!version || !version.IsScalar() || !YAML::convert<int>::decode(version, v)) {
    throw InputError(source, "schema_version", fmt::format("missing or not an integer (expected {})", kSchemaVersion));
  }
  if (v > kSchemaVersion) {
    throw InputError(source, "schema_version",
                     fmt::format("{} is newer than this brachio reads ({}); upgrade brachio", v, kSchemaVersion));
  }
  if (v < 1) throw InputError(source, "schema_version", fmt::format("{} is not a valid version (expected 1)", v));
  return v;
}

}  // namespace

void Validate(const ControllerConfig& c, const std::string& source) {
  model::Validate(c.model.parameters, source, "model.parameters.");
  model::ValidateForTargetDynamics(c.model.parameters, source, "model.parameters.");
  model::Validate(c.model.limits, source, "model.limits.");
  yaml::CheckFields(c, kConfigBody, source, "");
  for (std::size_t i = 0; i < c.rungs.size(); ++i) {
    if (!model::Reachable(c.model.parameters, c.rungs[i].spacing)) {
      throw InputError(source, fmt::format("rungs[{}].spacing", i),
                       fmt::format("{} is out of range (expected 0 < d < l1 + l2 = {} m)", FormatNumber(c.rungs[i].spacing),
                                   FormatNumber(c.model.parameters.l1 + c.model.parameters.l2)));
    }
  }
  if (c.swingup) {
    if (RoleOf(*c.swingup) != LawRole::kSwingUp) {
      throw InputError(source, "law.kind", fmt::format("'{}' is not a swing-up law", LawKindName(*c.swingup)));
    }
    config::Validate(*c.swingup, c.model, source, fmt::format("law.{}.", LawKindName(*c.swingup)));
  }
  if (!(c.watchdog >= 2.0 / c.control_rate)) {
    throw InputError(source, "timing.watchdog",
                     fmt::format("{} is out of range (expected two control periods to 1 s)", FormatNumber(c.watchdog)));
  }
}

ControllerConfig ParseConfig(const std::string& text, const std::string& source) {
  const YAML::Node root = yaml::Parse(text, source);
  if (!root.IsMap()) throw InputError(source, "", "expected a YAML map (a brachio controller config)");
  ControllerConfig c;
  c.schema_version = ReadSchemaVersion(root, source);
  c.swingup = ReadLawSection(root, source);
  c.model.source = source + " (model)";
  yaml::FieldReader reader(root, source, "");
  for (const char* key : {"schema", "schema_version", "law"}) reader.Allow(key);
  VisitConfigBody(c, reader);
  reader.Finish();
  Validate(c, source);
  return c;
}

ControllerConfig LoadConfig(const std::string& path, std::string* sha256) {
  const std::string text = yaml::ReadFileText(path, "controller config");
  if (sha256) *sha256 = io::Sha256Hex(text);
  return ParseConfig(text, path);
}

std::string ConfigToYaml(const ControllerConfig& c) {
  std::string out;
  out += "# brachio controller config: what the runtime controller executes. Units on every number.\n";
  out += fmt::format("schema: {}\nschema_version: {}\n", kSchemaName, c.schema_version);
  out += fmt::format("law:\n  kind: {}\n", c.LawKind());
  if (c.swingup) {
    const std::string summary = std::visit([](const auto& l) { return std::string(std::decay_t<decltype(l)>::kSummary); },
                                           *c.swingup);
    out += fmt::format("  {}:  # {}\n", LawKindName(*c.swingup), summary);
    out += LawFieldsYaml(*c.swingup, 4);
  }
  return out + yaml::WriteFields(c, kConfigBody, 0);
}

nlohmann::json ConfigToJson(const ControllerConfig& c) {
  yaml::FieldJson json;
  VisitConfigBody(c, json);
  nlohmann::json out = json.json();
  out["schema"] = kSchemaName;
  out["schema_version"] = c.schema_version;
  out["law"] = {{"kind", c.LawKind()}};
  if (c.swingup) out["law"][LawKindName(*c.swingup)] = LawFieldsJson(*c.swingup);
  return out;
}

std::string ConfigFormatReference() {
  std::string rows = fmt::format("| `schema` |  | `{}` | required | what the file is |\n", kSchemaName);
  rows += fmt::format("| `schema_version` |  | 1 to {} | required | the format's version |\n", kSchemaVersion);
  rows += "| `law.kind` |  | `ladder` or a swing-up law's kind | required | the law before the rungs |\n";
  return yaml::ReferenceTable(rows + LawsFormatReference() + yaml::FieldsReference<ControllerConfig>(kConfigBody));
}

void SaveConfig(const std::string& path, const ControllerConfig& config) {
  Validate(config, path);
  io::WriteFileAtomically(path, ConfigToYaml(config));
}

Provenance MakeProvenance(const std::string& command) {
  Provenance p;
  p.tool = fmt::format("brachio {}", Version());
  p.git_revision = GitRevision();
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  p.created = buffer;
  p.command = command;
  return p;
}

std::string Describe(const ControllerConfig& c) {
  std::string out;
  if (c.swingup) {
    const Kick* kick = KickOf(*c.swingup);
    out += fmt::format("kick {} V for {} s, {}; then ", kick ? kick->voltage : 0.0, kick ? kick->duration : 0.0,
                       DescribeLaw(*c.swingup));
  }
  out += fmt::format("ladder law (eq. 8) over {} rung{}:\n", c.rungs.size(), c.rungs.size() == 1 ? "" : "s");
  for (std::size_t i = 0; i < c.rungs.size(); ++i) {
    out += fmt::format("  rung {}: spacing {} m, omega {} rad/s (locomotion time pi/omega = {:.4f} s)\n", i + 1,
                       c.rungs[i].spacing, c.rungs[i].omega, M_PI / c.rungs[i].omega);
  }
  out += fmt::format("controller model {} ({} kg + {} kg, K = {} N*m/V); limits {} V, {:.4g} rad/s elbow, |theta2| <= {:.4g} rad\n",
                     c.model.name, c.model.parameters.m1, c.model.parameters.m2, c.model.parameters.K,
                     c.model.limits.voltage, c.model.limits.elbow_speed, c.model.limits.theta2);
  out += fmt::format("control at {} Hz; gripper opens {} s before the law starts; capture within {} m; watchdog {} s\n",
                     c.control_rate, c.gripper_open_lead, c.capture_tolerance, c.watchdog);
  out += fmt::format("written by {} ({}) on {}: {}", c.provenance.tool, c.provenance.git_revision, c.provenance.created,
                     c.provenance.command);
  if (!c.provenance.problem.empty()) {
    out += fmt::format("\n  problem: {} (sha256 {})", c.provenance.problem, c.provenance.problem_sha256);
  }
  if (!c.provenance.uncertainty.empty()) {
    out += fmt::format("\n  robust design for {} (sha256 {}) on the robot {}: {}", c.provenance.uncertainty,
                       c.provenance.uncertainty_sha256, c.provenance.nominal_robot, c.provenance.verified);
  }
  if (!c.provenance.limits.empty()) out += fmt::format("\n  limits: {}", c.provenance.limits);
  if (!c.provenance.solver_status.empty()) {
    out += fmt::format("\n  design: {} condition, {}, residual {:.3g}", c.provenance.condition.empty() ? "-" : c.provenance.condition,
                       c.provenance.solver_status, c.provenance.residual);
  }
  return out;
}

}  // namespace brachio::config
