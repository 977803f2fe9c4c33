#include "brachio/config/controller_config.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <ctime>
#include <optional>
#include <stdexcept>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "brachio/common/version.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/hash.h"
#include "brachio/model/model_io.h"
#include "common/yaml_io.h"
#include "config/law_yaml.h"
#include "world/ladder_yaml.h"

namespace brachio::config {

const char* ControllerConfig::LawKind() const noexcept {
  return swingup ? LawKindName(*swingup) : LadderLawConfig::kKind;
}

bool ControllerConfig::operator==(const ControllerConfig& o) const noexcept {
  return schema_version == o.schema_version && model.name == o.model.name &&
         model.description == o.model.description && model.parameters == o.model.parameters &&
         model.limits == o.model.limits && swingup == o.swingup && ladder == o.ladder && rungs == o.rungs &&
         control_rate == o.control_rate && gripper_open_lead == o.gripper_open_lead &&
         capture_tolerance == o.capture_tolerance && capture_max_speed == o.capture_max_speed &&
         watchdog == o.watchdog && robot == o.robot && link == o.link && validation == o.validation &&
         provenance == o.provenance;
}

std::size_t ControllerConfig::RungFor(std::size_t swing, int pivot_arm) const noexcept {
  if (!ladder.regular()) return std::min(swing, rungs.size() - 1);
  const RungArm wanted = pivot_arm == 0 ? RungArm::kA : RungArm::kB;
  for (std::size_t i = 0; i < rungs.size(); ++i) {
    if (rungs[i].arm == wanted) return i;
  }
  return 0;
}

LawConfig ControllerConfig::RungLaw(std::size_t swing, int pivot_arm) const {
  if (swing >= SwingCount()) {
    throw std::out_of_range(fmt::format("swing {} of a ladder with {} ladder swings", swing, SwingCount()));
  }
  LadderLawConfig law;
  law.omega = rungs.at(RungFor(swing, pivot_arm)).omega;
  law.center = world::SwingCenter(world::RungSwing(ladder, swing));
  return law;
}

namespace {

// The config file after its schema and law, described once: the parser, the writer, Validate
// and the format reference all read this. The watchdog is optional in files written before it
// existed; its lower bound (two control periods) depends on the rate and is checked in Validate.
template <class Self, class V>
void VisitConfigBody(Self& c, V& v) {
  v.Custom("ladder", "a map: spacing or bars (the rows below)", "the bars the config was designed for");
  v.List("rungs", c.rungs, 1, kMaxRungs, "the ladder omega of each swing (a regular ladder: one, or one per arm)");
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
    v.Quantity("max_speed", c.capture_max_speed, Unit::kMeterPerSecond, Bounds::Between(0.0, 20.0, true, false),
               "the fastest arrival the gripper catches", /*optional=*/true);
  });
  v.Group("model", "the controller's model: what the law cancels", [&] {
    v.Text("name", c.model.name, ReferenceOnly("the model's name"));
    v.Text("description", c.model.description, ReferenceOnly("what the model is"), /*optional=*/true);
    model::VisitParametersAndLimits(c.model, v);
  });
  v.Custom("robot", "a map (the rows below)", "the robot description the config was designed for", /*optional=*/true);
  v.Custom("link", "a map (the rows below)", "how the link to the robot authenticates", /*optional=*/true);
  v.Custom("validation", "a map (the rows below)", "the success probability measured on fresh samples", /*optional=*/true);
  v.Group("provenance", ReferenceOnly("what made this config"), [&] { Provenance::VisitFields(c.provenance, v); });
}

// The optional sections, each a struct with its own description.
template <class T>
void ReadOptionalSection(const YAML::Node& root, const char* key, std::optional<T>& out, const std::string& source) {
  if (!root[key]) return;
  const YAML::Node node = yaml::RequireMap(root, key, source, "");
  T value;
  yaml::ReadFields(node, value, source, std::string(key) + ".");
  out = value;
}
template <class T>
std::string OptionalSectionYaml(const char* key, const std::optional<T>& value) {
  if (!value) return "";
  yaml::FieldWriter writer(2);
  T::VisitFields(*value, writer);
  return std::string(key) + ":\n" + writer.text();
}

// A version 1 file's rungs are {spacing, omega}: the spacings become the ladder's spacing list,
// read here, and are removed from the rungs read by the body's description.
std::vector<double> ReadVersion1Spacings(YAML::Node& root, const std::string& source) {
  if (root["ladder"]) throw InputError(source, "ladder", "only in version 2 files (this file is schema_version 1)");
  const YAML::Node rungs = root["rungs"];
  if (!rungs || !rungs.IsSequence() || rungs.size() == 0) {
    throw InputError(source, "rungs", "missing (expected a list of {spacing, omega})");
  }
  std::vector<double> spacings;
  for (std::size_t i = 0; i < rungs.size(); ++i) {
    const std::string where = fmt::format("rungs[{}].", i);
    if (!rungs[i].IsMap()) throw InputError(source, where.substr(0, where.size() - 1), "expected {spacing, omega}");
    spacings.push_back(yaml::ReadQuantity(rungs[i], "spacing", Unit::kMeter, source, where));
    YAML::Node rung = rungs[i];
    rung.remove("spacing");
  }
  return spacings;
}

// Each version 1 spacing checked as the rung field the file names (rungs[i].spacing), before the
// ladder they become is.
void CheckVersion1Spacings(const std::vector<double>& spacings, const model::Parameters& p, const std::string& source) {
  for (std::size_t i = 0; i < spacings.size(); ++i) {
    world::Validate(world::Ladder::Regular(spacings[i]), p.l1 + p.l2, source, fmt::format("rungs[{}].", i));
  }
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
  if (v < 1) {
    throw InputError(source, "schema_version", fmt::format("{} is not a valid version (expected 1 to {})", v, kSchemaVersion));
  }
  return v;
}

}  // namespace

namespace {

// A listed ladder: one rung per swing. A regular one: one rung, or one per arm (A and B).
void ValidateRungs(const ControllerConfig& c, const std::string& source) {
  if (!c.ladder.regular()) {
    if (c.rungs.size() != c.ladder.rungs()) {
      throw InputError(source, "rungs",
                       fmt::format("{} rungs for {} bars: expected one per ladder swing ({}: the bars less the two "
                                   "the robot starts on)",
                                   c.rungs.size(), c.ladder.bars().size(), c.ladder.rungs()));
    }
    return;
  }
  if (c.rungs.size() == 1) {
    if (c.rungs[0].arm != RungArm::kEither) {
      throw InputError(source, "rungs[0].arm", "a regular ladder's single rung serves both arms (expected either)");
    }
    return;
  }
  const bool per_arm = c.rungs.size() == 2 && ((c.rungs[0].arm == RungArm::kA && c.rungs[1].arm == RungArm::kB) ||
                                               (c.rungs[0].arm == RungArm::kB && c.rungs[1].arm == RungArm::kA));
  if (!per_arm) {
    throw InputError(source, "rungs",
                     fmt::format("{} rungs on a regular ladder: expected one, or two with arm A and arm B",
                                 c.rungs.size()));
  }
}

}  // namespace

void Validate(const ControllerConfig& c, const std::string& source) {
  model::Validate(c.model, source, "model.", /*for_laws=*/true);
  yaml::CheckFields(c, kConfigBody, source, "");
  world::Validate(c.ladder, c.model.parameters.l1 + c.model.parameters.l2, source, "ladder.");
  ValidateRungs(c, source);
  if (c.robot) yaml::CheckFields(*c.robot, [](auto& o, auto& v) { RobotReference::VisitFields(o, v); }, source, "robot.");
  if (c.validation) {
    const Validation& val = *c.validation;
    yaml::CheckFields(val, [](auto& o, auto& v) { Validation::VisitFields(o, v); }, source, "validation.");
    if (!(val.lower <= val.success && val.success <= val.upper)) {
      throw InputError(source, "validation.success",
                       fmt::format("{} is outside its interval [{}, {}]", FormatNumber(val.success),
                                   FormatNumber(val.lower), FormatNumber(val.upper)));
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
  YAML::Node body = YAML::Clone(root);
  std::vector<double> version1_spacings;
  if (c.schema_version == 1) {
    version1_spacings = ReadVersion1Spacings(body, source);
    c.ladder = world::Ladder::FromSpacings(version1_spacings);
    for (const char* key : {"robot", "link", "validation"}) {
      if (body[key]) throw InputError(source, key, "only in version 2 files (this file is schema_version 1)");
    }
    if (body["capture"] && body["capture"].IsMap() && body["capture"]["max_speed"]) {
      throw InputError(source, "capture.max_speed", "only in version 2 files (this file is schema_version 1)");
    }
  } else {
    c.ladder = world::ReadLadder(yaml::RequireMap(body, "ladder", source, ""), source, "ladder.");
    yaml::RejectUnknownKeys(body["ladder"], world::LadderKeys(), source, "ladder.");
  }
  ReadOptionalSection(body, "robot", c.robot, source);
  ReadOptionalSection(body, "link", c.link, source);
  ReadOptionalSection(body, "validation", c.validation, source);
  yaml::FieldReader reader(body, source, "");
  for (const char* key : {"schema", "schema_version", "law"}) reader.Allow(key);
  VisitConfigBody(c, reader);
  reader.Finish();
  if (c.schema_version == 1) {
    model::Validate(c.model.parameters, source, "model.parameters.");
    CheckVersion1Spacings(version1_spacings, c.model.parameters, source);
  }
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
  out += fmt::format("schema: {}\nschema_version: {}\n", kSchemaName, kSchemaVersion);
  out += fmt::format("law:\n  kind: {}\n", c.LawKind());
  if (c.swingup) {
    const std::string summary = std::visit([](const auto& l) { return std::string(std::decay_t<decltype(l)>::kSummary); },
                                           *c.swingup);
    out += fmt::format("  {}:  # {}\n", LawKindName(*c.swingup), summary);
    out += LawFieldsYaml(*c.swingup, 4);
  }
  out += "ladder:  # the bars it was designed for (x ahead, y up, bar 0 at the origin)\n" + world::LadderYaml(c.ladder, 2);
  std::string body = yaml::WriteFields(c, kConfigBody, 0);
  // The optional sections go before the provenance, as the description lists them.
  const std::size_t provenance = body.find("\nprovenance:");
  const std::string optional = OptionalSectionYaml("robot", c.robot) + OptionalSectionYaml("link", c.link) +
                               OptionalSectionYaml("validation", c.validation);
  if (provenance != std::string::npos) body.insert(provenance + 1, optional);
  return out + body;
}

nlohmann::json ConfigToJson(const ControllerConfig& c) {
  yaml::FieldJson json;
  VisitConfigBody(c, json);
  nlohmann::json out = json.json();
  out["schema"] = kSchemaName;
  out["schema_version"] = kSchemaVersion;
  out["ladder"] = world::LadderJson(c.ladder);
  if (c.robot) out["robot"] = yaml::FieldsToJson(*c.robot);
  if (c.link) out["link"] = yaml::FieldsToJson(*c.link);
  if (c.validation) out["validation"] = yaml::FieldsToJson(*c.validation);
  out["law"] = {{"kind", c.LawKind()}};
  if (c.swingup) out["law"][LawKindName(*c.swingup)] = LawFieldsJson(*c.swingup);
  return out;
}

std::string ConfigFormatReference() {
  const std::string notes =
      world::LadderReferenceNotes("ladder") +
      "\n**The rungs**: a listed ladder (a spacing list or bars) has one rung per swing, its bars less the two it\n"
      "starts on; a regular ladder one rung, or two, one with `arm: A` and one with `arm: B`. Each rung's centre\n"
      "theta_c comes from its bars (0 for bars at one height).\n"
      "\n**Version 1** files (`schema_version: 1`: no `ladder`, a `spacing` in every rung) still load: one rung's\n"
      "spacing becomes the regular ladder, several rungs' spacings the spacing list; `ladder`, `capture.max_speed`,\n"
      "`robot`, `link` and `validation` are refused in them. brachio always writes version 2: a version 1 file\n"
      "saved again is written as version 2.\n\n";
  std::string rows = fmt::format("| `schema` |  | `{}` | required | what the file is |\n", kSchemaName);
  rows += fmt::format("| `schema_version` |  | 1 to {} | required | the format's version |\n", kSchemaVersion);
  rows += "| `law.kind` |  | `ladder` or a swing-up law's kind | required | the law before the rungs |\n";
  return notes + yaml::ReferenceTable(rows + LawsFormatReference() + yaml::FieldsReference<ControllerConfig>(kConfigBody) +
                              world::LadderReferenceRows("ladder.") + yaml::SelfReference<RobotReference>("robot.") +
                              yaml::SelfReference<LinkSettings>("link.") + yaml::SelfReference<Validation>("validation."));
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
  out += fmt::format("ladder: {}\n", world::Describe(c.ladder));
  if (c.ladder.regular()) {
    for (const Rung& r : c.rungs) {
      out += fmt::format("  every swing{}: ladder law (eq. 8), omega {} rad/s (locomotion time pi/omega = {:.4f} s)\n",
                         r.arm == RungArm::kEither ? "" : fmt::format(" pivoting on arm {}", NameOf(r.arm)), r.omega,
                         M_PI / r.omega);
    }
  } else {
    for (std::size_t i = 0; i < c.rungs.size(); ++i) {
      const world::Swing s = world::RungSwing(c.ladder, i);
      const world::Point to = s.TargetOffset();
      out += fmt::format("  rung {}: to a bar {:.4g} m ahead, {:+.4g} m up; omega {} rad/s about theta_c {:.4g} rad "
                         "(pi/omega = {:.4f} s)\n",
                         i + 1, to.x, to.y, c.rungs[i].omega, world::SwingCenter(s), M_PI / c.rungs[i].omega);
    }
  }
  out += fmt::format("controller model {} ({} kg + {} kg, K = {} N*m/V); limits {} V, {:.4g} rad/s elbow, |theta2| <= {:.4g} rad\n",
                     c.model.name, c.model.parameters.m1, c.model.parameters.m2, c.model.parameters.K,
                     c.model.limits.voltage, c.model.limits.elbow_speed, c.model.limits.theta2);
  out += fmt::format("control at {} Hz; gripper opens {} s before the law starts; capture within {} m at up to {} m/s; "
                     "watchdog {} s\n",
                     c.control_rate, c.gripper_open_lead, c.capture_tolerance, c.capture_max_speed, c.watchdog);
  if (c.robot) out += fmt::format("robot: {} (sha256 {})\n", c.robot->description, c.robot->description_sha256);
  if (c.link) {
    out += fmt::format("link: authentication {}{}\n", NameOf(c.link->authentication),
                       c.link->key_id.empty() ? "" : ", key " + c.link->key_id);
  }
  if (c.validation) {
    const Validation& v = *c.validation;
    out += fmt::format("validated: p = {:.4g}, 95 % interval [{:.4g}, {:.4g}], on {} fresh samples ({}) of {}\n",
                       v.success, v.lower, v.upper, v.samples, v.mode, v.uncertainty);
  }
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
