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
#include "brachio/model/model_io.h"

namespace brachio::config {

const char* LawKindName(LawKind law) noexcept { return law == LawKind::kLadder ? "ladder" : "swingup"; }

control::TargetDynamics ControllerConfig::LadderTarget(std::size_t rung) const {
  return control::TargetDynamics::Ladder(rungs.at(rung).omega);
}

bool ControllerConfig::operator==(const ControllerConfig& o) const noexcept {
  return schema_version == o.schema_version && model.name == o.model.name &&
         model.description == o.model.description && model.parameters == o.model.parameters &&
         model.limits == o.model.limits && law == o.law && (law != LawKind::kSwingUp || swingup == o.swingup) &&
         rungs == o.rungs && control_rate == o.control_rate && gripper_open_lead == o.gripper_open_lead &&
         capture_tolerance == o.capture_tolerance && watchdog == o.watchdog && provenance == o.provenance;
}

namespace {

void Range(bool ok, const std::string& source, const std::string& field, const std::string& expected, double value) {
  if (!ok || !std::isfinite(value)) {
    throw InputError(source, field, fmt::format("{} is out of range (expected {})", FormatNumber(value), expected));
  }
}

std::string ReadString(const YAML::Node& map, const char* key, const std::string& source, const std::string& where,
                       bool required = true) {
  const YAML::Node node = map[key];
  if (!node) {
    if (required) throw InputError(source, where + key, "missing (expected a string)");
    return "";
  }
  if (!node.IsScalar()) throw InputError(source, where + key, fmt::format("expected a string (line {})", node.Mark().line + 1));
  return node.Scalar();
}

YAML::Node Map(const YAML::Node& parent, const char* key, const std::string& source, const std::string& where) {
  const YAML::Node node = parent[key];
  if (!node) throw InputError(source, where + key, "missing (expected a map)");
  if (!node.IsMap()) throw InputError(source, where + key, fmt::format("expected a map (line {})", node.Mark().line + 1));
  return node;
}

}  // namespace

void Validate(const ControllerConfig& c, const std::string& source) {
  model::Validate(c.model.parameters, source);
  model::Validate(c.model.limits, source);
  const double reach = c.model.parameters.l1 + c.model.parameters.l2;
  if (c.rungs.empty()) throw InputError(source, "rungs", "empty (expected at least one rung: spacing and omega)");
  for (std::size_t i = 0; i < c.rungs.size(); ++i) {
    const std::string at = fmt::format("rungs[{}].", i);
    Range(c.rungs[i].spacing > 0.0 && c.rungs[i].spacing < reach, source, at + "spacing",
          fmt::format("0 < d < l1 + l2 = {} m", FormatNumber(reach)), c.rungs[i].spacing);
    Range(c.rungs[i].omega > 0.0, source, at + "omega", "omega > 0 rad/s", c.rungs[i].omega);
  }
  if (c.law == LawKind::kSwingUp) {
    Range(c.swingup.omega > 0.0, source, "law.swingup.omega", "> 0 rad/s", c.swingup.omega);
    Range(c.swingup.ke > 0.0, source, "law.swingup.ke", "K_e > 0 s/rad^2", c.swingup.ke);
    Range(c.swingup.energy_ratio > 0.0, source, "law.swingup.energy_ratio", "R > 0", c.swingup.energy_ratio);
    Range(c.swingup.kick_voltage != 0.0 && std::abs(c.swingup.kick_voltage) <= c.model.limits.voltage, source,
          "law.swingup.kick.voltage", "non-zero, within the voltage limit", c.swingup.kick_voltage);
    Range(c.swingup.kick_duration > 0.0 && c.swingup.kick_duration <= 2.0, source, "law.swingup.kick.duration",
          "0 < T <= 2 s", c.swingup.kick_duration);
  }
  Range(c.control_rate >= 50.0 && c.control_rate <= 20000.0, source, "timing.control_rate", "50 to 20000 Hz",
        c.control_rate);
  Range(c.gripper_open_lead >= 0.0 && c.gripper_open_lead <= 1.0, source, "timing.gripper_open_lead", "0 to 1 s",
        c.gripper_open_lead);
  Range(c.capture_tolerance > 0.0 && c.capture_tolerance <= 0.2, source, "capture.tolerance", "0 < tolerance <= 0.2 m",
        c.capture_tolerance);
  Range(c.watchdog >= 2.0 / c.control_rate && c.watchdog <= 1.0, source, "timing.watchdog",
        "two control periods to 1 s", c.watchdog);
}

ControllerConfig ParseConfig(const std::string& text, const std::string& source) {
  const YAML::Node root = model::ParseYamlText(text, source);
  if (!root.IsMap()) throw InputError(source, "", "expected a YAML map (a brachio controller config)");
  // The schema first, so that a newer file is reported as such rather than by its keys.
  const std::string schema = ReadString(root, "schema", source, "");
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
  model::RejectUnknownKeys(root, {"schema", "schema_version", "law", "rungs", "timing", "capture", "model", "provenance"},
                           source, "");
  ControllerConfig c;
  c.schema_version = v;

  const YAML::Node law = Map(root, "law", source, "");
  model::RejectUnknownKeys(law, {"kind", "swingup"}, source, "law.");
  const std::string kind = ReadString(law, "kind", source, "law.");
  if (kind == "ladder") {
    c.law = LawKind::kLadder;
    if (law["swingup"]) throw InputError(source, "law.swingup", "only for kind: swingup");
  } else if (kind == "swingup") {
    c.law = LawKind::kSwingUp;
    const YAML::Node s = Map(law, "swingup", source, "law.");
    model::RejectUnknownKeys(s, {"omega", "ke", "energy_ratio", "pumping", "kick"}, source, "law.swingup.");
    const YAML::Node kick = Map(s, "kick", source, "law.swingup.");
    model::RejectUnknownKeys(kick, {"voltage", "duration"}, source, "law.swingup.kick.");
    c.swingup.kick_voltage = model::ReadQuantity(kick, "voltage", Unit::kVolt, source, "law.swingup.kick.");
    c.swingup.kick_duration = model::ReadQuantity(kick, "duration", Unit::kSecond, source, "law.swingup.kick.");
    c.swingup.omega = model::ReadQuantity(s, "omega", Unit::kRadianPerSecond, source, "law.swingup.");
    c.swingup.ke = model::ReadQuantity(s, "ke", Unit::kSecondPerRadian2, source, "law.swingup.");
    c.swingup.energy_ratio = model::ReadQuantity(s, "energy_ratio", Unit::kDimensionless, source, "law.swingup.");
    const std::string pumping = ReadString(s, "pumping", source, "law.swingup.");
    if (pumping == "velocity") {
      c.swingup.pumping = control::EnergyPumping::kVelocity;
    } else if (pumping == "printed-eq10") {
      c.swingup.pumping = control::EnergyPumping::kPrintedEq10;
    } else {
      throw InputError(source, "law.swingup.pumping", fmt::format("'{}': expected velocity or printed-eq10", pumping));
    }
  } else {
    throw InputError(source, "law.kind", fmt::format("'{}': expected ladder or swingup", kind));
  }

  const YAML::Node rungs = root["rungs"];
  if (!rungs) throw InputError(source, "rungs", "missing (expected a list of {spacing, omega})");
  if (!rungs.IsSequence()) throw InputError(source, "rungs", "expected a list of {spacing, omega}");
  for (std::size_t i = 0; i < rungs.size(); ++i) {
    const std::string at = fmt::format("rungs[{}].", i);
    if (!rungs[i].IsMap()) throw InputError(source, fmt::format("rungs[{}]", i), "expected a map {spacing, omega}");
    model::RejectUnknownKeys(rungs[i], {"spacing", "omega"}, source, at);
    Rung r;
    r.spacing = model::ReadQuantity(rungs[i], "spacing", Unit::kMeter, source, at);
    r.omega = model::ReadQuantity(rungs[i], "omega", Unit::kRadianPerSecond, source, at);
    c.rungs.push_back(r);
  }

  const YAML::Node timing = Map(root, "timing", source, "");
  model::RejectUnknownKeys(timing, {"control_rate", "gripper_open_lead", "watchdog"}, source, "timing.");
  c.control_rate = model::ReadQuantity(timing, "control_rate", Unit::kHertz, source, "timing.");
  c.gripper_open_lead = model::ReadQuantity(timing, "gripper_open_lead", Unit::kSecond, source, "timing.");
  if (timing["watchdog"]) c.watchdog = model::ReadQuantity(timing, "watchdog", Unit::kSecond, source, "timing.");

  const YAML::Node capture = Map(root, "capture", source, "");
  model::RejectUnknownKeys(capture, {"tolerance"}, source, "capture.");
  c.capture_tolerance = model::ReadQuantity(capture, "tolerance", Unit::kMeter, source, "capture.");

  const YAML::Node m = Map(root, "model", source, "");
  model::RejectUnknownKeys(m, {"name", "description", "parameters", "limits"}, source, "model.");
  c.model.name = ReadString(m, "name", source, "model.");
  c.model.description = ReadString(m, "description", source, "model.", false);
  c.model.source = source + " (model)";
  c.model.parameters = model::ParametersFromYaml(m, source, "model.");
  c.model.limits = model::LimitsFromYaml(m, source, "model.");

  const YAML::Node p = Map(root, "provenance", source, "");
  model::RejectUnknownKeys(p, {"tool", "git_revision", "created", "command", "solver_status", "residual", "condition"},
                           source, "provenance.");
  c.provenance.tool = ReadString(p, "tool", source, "provenance.");
  c.provenance.git_revision = ReadString(p, "git_revision", source, "provenance.");
  c.provenance.created = ReadString(p, "created", source, "provenance.");
  c.provenance.command = ReadString(p, "command", source, "provenance.");
  c.provenance.solver_status = ReadString(p, "solver_status", source, "provenance.");
  c.provenance.residual = model::ReadQuantity(p, "residual", Unit::kDimensionless, source, "provenance.");
  c.provenance.condition = ReadString(p, "condition", source, "provenance.", false);

  Validate(c, source);
  return c;
}

ControllerConfig LoadConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open controller config (no such file or not readable)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseConfig(buffer.str(), path);
}

std::string ConfigToYaml(const ControllerConfig& c) {
  using model::QuotedYaml;
  std::string out;
  out += "# brachio controller config: what the runtime controller executes. Units on every number.\n";
  out += fmt::format("schema: {}\nschema_version: {}\n", kSchemaName, c.schema_version);
  out += fmt::format("law:\n  kind: {}\n", LawKindName(c.law));
  if (c.law == LawKind::kSwingUp) {
    out += "  swingup:  # eq. (9): theta'' = -omega^2 theta - K_e (E - R E*_nom) theta'\n";
    out += fmt::format("    omega: {}\n", FormatQuantity(c.swingup.omega, Unit::kRadianPerSecond));
    out += fmt::format("    ke: {}\n", FormatQuantity(c.swingup.ke, Unit::kSecondPerRadian2));
    out += fmt::format("    energy_ratio: {}\n", FormatQuantity(c.swingup.energy_ratio, Unit::kDimensionless));
    out += fmt::format("    pumping: {}\n",
                       c.swingup.pumping == control::EnergyPumping::kVelocity ? "velocity" : "printed-eq10");
    out += fmt::format("    kick:  # the pulse before the law starts, as designed\n      voltage: {}\n      duration: {}\n",
                       FormatQuantity(c.swingup.kick_voltage, Unit::kVolt), FormatQuantity(c.swingup.kick_duration, Unit::kSecond));
  }
  out += "rungs:  # spacing to the next bar and the ladder omega designed for it\n";
  for (const Rung& r : c.rungs) {
    out += fmt::format("  - spacing: {}\n    omega: {}\n", FormatQuantity(r.spacing, Unit::kMeter),
                       FormatQuantity(r.omega, Unit::kRadianPerSecond));
  }
  out += fmt::format("timing:\n  control_rate: {}\n  gripper_open_lead: {}  # open command before the law starts\n"
                     "  watchdog: {}  # no fresh sensor reading this long: safe stop\n",
                     FormatQuantity(c.control_rate, Unit::kHertz), FormatQuantity(c.gripper_open_lead, Unit::kSecond),
                     FormatQuantity(c.watchdog, Unit::kSecond));
  out += fmt::format("capture:\n  tolerance: {}\n", FormatQuantity(c.capture_tolerance, Unit::kMeter));
  out += "model:  # the controller's model: what the law cancels\n";
  out += fmt::format("  name: {}\n", QuotedYaml(c.model.name));
  if (!c.model.description.empty()) out += fmt::format("  description: {}\n", QuotedYaml(c.model.description));
  out += model::ParametersAndLimitsYaml(c.model, 2);
  out += "provenance:\n";
  out += fmt::format("  tool: {}\n  git_revision: {}\n  created: {}\n  command: {}\n  solver_status: {}\n",
                     QuotedYaml(c.provenance.tool), QuotedYaml(c.provenance.git_revision),
                     QuotedYaml(c.provenance.created), QuotedYaml(c.provenance.command),
                     QuotedYaml(c.provenance.solver_status));
  out += fmt::format("  residual: {}\n", c.provenance.residual);
  if (!c.provenance.condition.empty()) out += fmt::format("  condition: {}\n", QuotedYaml(c.provenance.condition));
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
  if (c.law == LawKind::kSwingUp) {
    out += fmt::format("kick {} V for {} s, swing-up law (eq. 9) with omega = {} rad/s, K_e = {} s/rad^2, E* = {} x E*_nom{}, then ",
                       c.swingup.kick_voltage, c.swingup.kick_duration, c.swingup.omega, c.swingup.ke, c.swingup.energy_ratio,
                       c.swingup.pumping == control::EnergyPumping::kPrintedEq10 ? " (printed eq. 10 form)" : "");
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
  if (!c.provenance.solver_status.empty()) {
    out += fmt::format("\n  design: {} condition, {}, residual {:.3g}", c.provenance.condition.empty() ? "-" : c.provenance.condition,
                       c.provenance.solver_status, c.provenance.residual);
  }
  return out;
}

}  // namespace brachio::config
