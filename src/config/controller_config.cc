#include "brachio/config/controller_config.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <ctime>
#include <fstream>
#include <sstream>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "brachio/common/version.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/hash.h"
#include "brachio/model/model_io.h"
#include "common/yaml_io.h"
#include "config/law_yaml.h"
#include "model/model_yaml.h"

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

// The timing and capture sections, described once for reading, writing and checking. The
// watchdog is optional in files written before it existed; its lower bound (two control
// periods) depends on the rate and is checked in Validate.
template <class Self, class V>
void VisitTiming(Self& c, V& v) {
  v.Quantity("control_rate", c.control_rate, Unit::kHertz, Bounds::Between(50.0, 20000.0), "");
  v.Quantity("gripper_open_lead", c.gripper_open_lead, Unit::kSecond, Bounds::Between(0.0, 1.0),
             "open command before the law starts");
  v.Quantity("watchdog", c.watchdog, Unit::kSecond, Bounds::Between(0.0, 1.0, true, false),
             "no fresh sensor reading this long: safe stop", /*optional=*/true);
}

template <class Self, class V>
void VisitCapture(Self& c, V& v) {
  v.Quantity("tolerance", c.capture_tolerance, Unit::kMeter, Bounds::Between(0.0, 0.2, true, false), "");
}

template <class Self, class V>
void VisitRung(Self& r, V& v) {
  v.Quantity("spacing", r.spacing, Unit::kMeter, Bounds::Positive(), "");
  v.Quantity("omega", r.omega, Unit::kRadianPerSecond, Bounds::PositiveUpTo(kMaxOmega), "");
}

template <class Self, class V>
void VisitProvenance(Self& p, V& v) {
  v.Text("tool", p.tool, "");
  v.Text("git_revision", p.git_revision, "");
  v.Text("created", p.created, "");
  v.Text("command", p.command, "");
  v.Text("solver_status", p.solver_status, "");
  v.Quantity("residual", p.residual, Unit::kDimensionless, Bounds::Any(), "");
  v.Text("condition", p.condition, "", /*optional=*/true);
  v.Text("problem", p.problem, "the design problem file", /*optional=*/true);
  v.Text("problem_sha256", p.problem_sha256, "SHA-256 of its bytes", /*optional=*/true);
  v.Text("nominal_robot", p.nominal_robot, "a robust design: the robot's own model", /*optional=*/true);
  v.Text("uncertainty", p.uncertainty, "a robust design: the uncertainty file", /*optional=*/true);
  v.Text("uncertainty_sha256", p.uncertainty_sha256, "SHA-256 of its bytes", /*optional=*/true);
  v.Text("verified", p.verified, "a robust design: its verified success probability", /*optional=*/true);
  v.Text("limits", p.limits, "a swing-up design: its limit margin and peaks", /*optional=*/true);
}

template <class T, class Visit>
void Check(const T& object, Visit visit, const std::string& source, const std::string& where) {
  yaml::FieldChecker check(source, where);
  visit(object, check);
}

template <class T, class Visit>
void Read(const YAML::Node& map, T& object, Visit visit, const std::string& source, const std::string& where) {
  yaml::FieldReader reader(map, source, where);
  visit(object, reader);
  reader.Finish();
}

template <class T, class Visit>
std::string Write(const T& object, Visit visit, int indent) {
  yaml::FieldWriter writer(indent);
  visit(object, writer);
  return writer.text();
}

#define BRACHIO_VISITOR(F) [](auto& object, auto& visitor) { F(object, visitor); }

}  // namespace

void Validate(const ControllerConfig& c, const std::string& source) {
  model::Validate(c.model.parameters, source);
  model::ValidateForTargetDynamics(c.model.parameters, source, "model.parameters.");
  model::Validate(c.model.limits, source);
  if (c.rungs.empty()) throw InputError(source, "rungs", "empty (expected at least one rung: spacing and omega)");
  if (c.rungs.size() > kMaxRungs) {
    throw InputError(source, "rungs", fmt::format("{} rungs: expected at most {}", c.rungs.size(), kMaxRungs));
  }
  for (std::size_t i = 0; i < c.rungs.size(); ++i) {
    const std::string at = fmt::format("rungs[{}].", i);
    Check(c.rungs[i], BRACHIO_VISITOR(VisitRung), source, at);
    if (!model::Reachable(c.model.parameters, c.rungs[i].spacing)) {
      throw InputError(source, at + "spacing",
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
  Check(c, BRACHIO_VISITOR(VisitTiming), source, "timing.");
  Check(c, BRACHIO_VISITOR(VisitCapture), source, "capture.");
  if (!(c.watchdog >= 2.0 / c.control_rate)) {
    throw InputError(source, "timing.watchdog",
                     fmt::format("{} is out of range (expected two control periods to 1 s)", FormatNumber(c.watchdog)));
  }
}

ControllerConfig ParseConfig(const std::string& text, const std::string& source) {
  const YAML::Node root = yaml::Parse(text, source);
  if (!root.IsMap()) throw InputError(source, "", "expected a YAML map (a brachio controller config)");
  // The schema first, so that a newer file is reported as such rather than by its keys.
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
  yaml::RejectUnknownKeys(root, {"schema", "schema_version", "law", "rungs", "timing", "capture", "model", "provenance"},
                          source, "");
  ControllerConfig c;
  c.schema_version = v;

  // law: {kind: ladder} or {kind: K, K: {the law's fields}}.
  const YAML::Node law = yaml::RequireMap(root, "law", source, "");
  const std::string kind = yaml::ReadText(law, "kind", source, "law.", true);
  if (kind == LadderLawConfig::kKind) {
    yaml::RejectUnknownKeys(law, {"kind"}, source, "law.");
  } else {
    if (!IsLawKind(kind)) throw InputError(source, "law.kind", fmt::format("'{}': expected one of {}", kind, LawKindNames()));
    yaml::RejectUnknownKeys(law, {"kind", kind}, source, "law.");
    const YAML::Node section = law[kind];
    if (!section) throw InputError(source, "law." + kind, "missing (expected a map of the law's fields)");
    if (!section.IsMap()) throw InputError(source, "law." + kind, "expected a map of the law's fields");
    c.swingup = ReadLaw(kind, section, source, "law." + kind + ".");
  }

  const YAML::Node rungs = root["rungs"];
  if (!rungs) throw InputError(source, "rungs", "missing (expected a list of {spacing, omega})");
  if (!rungs.IsSequence()) throw InputError(source, "rungs", "expected a list of {spacing, omega}");
  if (rungs.size() > kMaxRungs) {
    throw InputError(source, "rungs", fmt::format("{} rungs: expected at most {}", rungs.size(), kMaxRungs));
  }
  for (std::size_t i = 0; i < rungs.size(); ++i) {
    if (!rungs[i].IsMap()) throw InputError(source, fmt::format("rungs[{}]", i), "expected a map {spacing, omega}");
    Rung r;
    Read(rungs[i], r, BRACHIO_VISITOR(VisitRung), source, fmt::format("rungs[{}].", i));
    c.rungs.push_back(r);
  }
  Read(yaml::RequireMap(root, "timing", source, ""), c, BRACHIO_VISITOR(VisitTiming), source, "timing.");
  Read(yaml::RequireMap(root, "capture", source, ""), c, BRACHIO_VISITOR(VisitCapture), source, "capture.");

  const YAML::Node m = yaml::RequireMap(root, "model", source, "");
  yaml::RejectUnknownKeys(m, {"name", "description", "parameters", "limits"}, source, "model.");
  c.model.name = yaml::ReadText(m, "name", source, "model.", true);
  c.model.description = yaml::ReadText(m, "description", source, "model.", false);
  c.model.source = source + " (model)";
  c.model.parameters = model::ParametersFromYaml(m, source, "model.");
  c.model.limits = model::LimitsFromYaml(m, source, "model.");

  Read(yaml::RequireMap(root, "provenance", source, ""), c.provenance, BRACHIO_VISITOR(VisitProvenance), source,
       "provenance.");
  Validate(c, source);
  return c;
}

ControllerConfig LoadConfig(const std::string& path, std::string* sha256) {
  const std::string text = yaml::ReadFileText(path, "controller config");
  if (sha256) *sha256 = io::Sha256Hex(text);
  return ParseConfig(text, path);
}

std::string ConfigToYaml(const ControllerConfig& c) {
  using model::QuotedYaml;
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
  out += "rungs:  # spacing to the next bar and the ladder omega designed for it\n";
  for (const Rung& r : c.rungs) {
    out += fmt::format("  - spacing: {}\n    omega: {}\n", FormatQuantity(r.spacing, Unit::kMeter),
                       FormatQuantity(r.omega, Unit::kRadianPerSecond));
  }
  out += "timing:\n" + Write(c, BRACHIO_VISITOR(VisitTiming), 2);
  out += "capture:\n" + Write(c, BRACHIO_VISITOR(VisitCapture), 2);
  out += "model:  # the controller's model: what the law cancels\n";
  out += fmt::format("  name: {}\n", QuotedYaml(c.model.name));
  if (!c.model.description.empty()) out += fmt::format("  description: {}\n", QuotedYaml(c.model.description));
  out += model::ParametersAndLimitsYaml(c.model, 2);
  out += "provenance:\n" + Write(c.provenance, BRACHIO_VISITOR(VisitProvenance), 2);
  return out;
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
