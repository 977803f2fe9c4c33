#include "brachio/design/problem.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "brachio/common/error.h"
#include "brachio/io/hash.h"
#include "brachio/model/model_io.h"
#include "common/yaml_io.h"
#include "world/ladder_yaml.h"

namespace brachio::design {

Spacings Spacings::Family(double from, double to, int count) {
  Spacings s;
  s.form = Form::kFamily;
  s.values.clear();
  // The last is `to` itself: from + (to - from) (count - 1)/(count - 1) can round off it, and the
  // family is written back by its ends.
  for (int i = 0; i + 1 < count; ++i) s.values.push_back(from + (to - from) * i / (count - 1));
  s.values.push_back(to);
  return s;
}

world::Ladder Spacings::Ladder() const {
  if (form == Form::kBars) return world::Ladder::FromBars(bars);
  return world::Ladder::FromSpacings(values);
}

namespace {

// The most spacings a family or an irregular ladder may list.
constexpr int kMaxSpacings = 10000;

// The scalar fields of each section, described once for reading, writing and checking. The
// spacing, the kick and the gains-or-search choice have several forms and are handled around
// these.
template <class Self, class V>
void VisitModels(Self& p, V& v) {
  v.Text("plant", p.plant, "the robot simulated: a preset or a model file");
  v.Text("controller", p.controller, "the model the law cancels (default: the plant's)", /*optional=*/true);
}

template <class Self, class V>
void VisitLadder(Self& p, V& v) {
  v.Choice("condition", p.condition, kLadderConditionNames,
           "symmetric | reach | capture", /*optional=*/true);
}

template <class Self, class V>
void VisitSwingUp(Self& p, V& v) {
  v.Quantity("horizon", p.horizon, Unit::kSecond, Bounds::Between(0.0, 600.0, true, false), "longest swing-up simulated",
             true);
  v.Choice("side", p.side, kCaptureSideNames, "which bar counts for capture", true);
  v.Quantity("limit_margin", p.limit_margin, Unit::kDimensionless, Bounds::Between(0.0, 1.0, true, false),
             "peaks must stay within this fraction of the voltage and elbow-speed limits", true);
}

template <class Self, class V>
void VisitGains(Self& p, V& v) {
  v.Quantity("ke", p.ke, Unit::kSecondPerRadian2, Bounds::PositiveUpTo(config::kMaxKe), "energy-pumping gain K_e");
  v.Quantity("energy_ratio", p.energy_ratio, Unit::kDimensionless, Bounds::PositiveUpTo(config::kMaxEnergyRatio),
             "R: E* = R E*_nom", true);
}

template <class Self, class V>
void VisitSearch(Self& p, V& v) {
  v.Group("ke", "bounds on K_e", [&] {
    v.Quantity("from", p.box.ke_min, Unit::kSecondPerRadian2, Bounds::PositiveUpTo(config::kMaxKe), "", true);
    v.Quantity("to", p.box.ke_max, Unit::kSecondPerRadian2, Bounds::PositiveUpTo(config::kMaxKe), "", true);
  });
  v.Group("energy_ratio", "bounds on R", [&] {
    v.Quantity("from", p.box.ratio_min, Unit::kDimensionless, Bounds::PositiveUpTo(config::kMaxEnergyRatio), "", true);
    v.Quantity("to", p.box.ratio_max, Unit::kDimensionless, Bounds::PositiveUpTo(config::kMaxEnergyRatio), "", true);
  });
  v.Choice("objective", p.box.objective, kSwingUpObjectiveNames, "time | margin", true);
  v.Quantity("seed", p.box.seed, Unit::kDimensionless, Bounds::Between(0.0, 4294967295.0), "seed of the search", true);
}

template <class Self, class V>
void VisitCapture(Self& p, V& v) {
  v.Quantity("tolerance", p.capture_tolerance, Unit::kMeter, Bounds::Between(0.0, 0.2, true, false),
             "capture radius around the bar", true);
  v.Quantity("max_speed", p.capture_max_speed, Unit::kMeterPerSecond, Bounds::Between(0.0, 20.0, true, false),
             "the fastest arrival the gripper catches", true);
}

template <class Self, class V>
void VisitIntegrator(Self& p, V& v) {
  v.Quantity("rtol", p.rtol, Unit::kDimensionless, Bounds::Between(0.0, 1e-3, true, true),
             "the integrator's relative and absolute tolerance", true);
}

// A section `key` of the file read by `describe` (one of the Visit* functions above).
template <class Describe>
void ReadSection(const YAML::Node& root, const char* key, DesignProblem& p, Describe describe, bool required) {
  const YAML::Node node = root[key];
  if (!node) {
    if (required) throw InputError(p.source, key, "missing (expected a map)");
    return;
  }
  if (!node.IsMap()) throw InputError(p.source, key, "expected a map");
  yaml::ReadFields(node, p, describe, p.source, std::string(key) + ".");
}

// The Visit* functions as values (a function template cannot be passed as one).
constexpr auto kModels = [](auto& p, auto& v) { VisitModels(p, v); };
constexpr auto kLadder = [](auto& p, auto& v) { VisitLadder(p, v); };
constexpr auto kSwingUp = [](auto& p, auto& v) { VisitSwingUp(p, v); };
constexpr auto kGains = [](auto& p, auto& v) { VisitGains(p, v); };
constexpr auto kSearch = [](auto& p, auto& v) { VisitSearch(p, v); };
constexpr auto kCapture = [](auto& p, auto& v) { VisitCapture(p, v); };
constexpr auto kIntegrator = [](auto& p, auto& v) { VisitIntegrator(p, v); };

// One spacing with its unit, a list of them, or {from, to, count}.
Spacings ReadSpacings(const YAML::Node& node, const std::string& source, const std::string& field) {
  Spacings s;
  if (node.IsScalar()) {
    s.values = {ParseQuantity(node.Scalar(), Unit::kMeter, source, field)};
    return s;
  }
  if (node.IsSequence()) {
    if (node.size() == 0 || node.size() > static_cast<std::size_t>(kMaxSpacings)) {
      throw InputError(source, field, fmt::format("expected 1 to {} spacings", kMaxSpacings));
    }
    s.form = node.size() == 1 ? Spacings::Form::kOne : Spacings::Form::kList;
    s.values.clear();
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string at = fmt::format("{}[{}]", field, i);
      if (!node[i].IsScalar()) throw InputError(source, at, "expected a spacing with its unit (0.6 m)");
      s.values.push_back(ParseQuantity(node[i].Scalar(), Unit::kMeter, source, at));
    }
    return s;
  }
  if (node.IsMap()) {
    yaml::RejectUnknownKeys(node, {"from", "to", "count"}, source, field + ".");
    const double from = yaml::ReadQuantity(node, "from", Unit::kMeter, source, field + ".");
    const double to = yaml::ReadQuantity(node, "to", Unit::kMeter, source, field + ".");
    const double count = yaml::ReadQuantity(node, "count", Unit::kDimensionless, source, field + ".");
    if (!(count >= 2 && count <= kMaxSpacings && count == std::floor(count))) {
      throw InputError(source, field + ".count", fmt::format("{}: expected an integer from 2 to {}", FormatNumber(count), kMaxSpacings));
    }
    if (!(to > from)) throw InputError(source, field, "expected from < to");
    return Spacings::Family(from, to, static_cast<int>(count));
  }
  throw InputError(source, field, "expected a spacing (0.6 m), a list of them or {from, to, count}");
}

void ReadKick(const YAML::Node& node, DesignProblem& p) {
  const std::string field = "swingup.kick";
  if (!node.IsMap()) throw InputError(p.source, field, "expected {speed: S rad/s} or {voltage: V V, duration: T s}");
  if (node["speed"]) {
    yaml::RejectUnknownKeys(node, {"speed"}, p.source, field + ".");
    p.kick = Kick{};
    p.kick.speed = yaml::ReadQuantity(node, "speed", Unit::kRadianPerSecond, p.source, field + ".");
    return;
  }
  yaml::RejectUnknownKeys(node, {"voltage", "duration"}, p.source, field + ".");
  p.kick = Kick{};
  p.kick.voltage = yaml::ReadQuantity(node, "voltage", Unit::kVolt, p.source, field + ".");
  p.kick.duration = yaml::ReadQuantity(node, "duration", Unit::kSecond, p.source, field + ".");
  // Not 0 s: a problem with no pulse length would be an ideal impulse at the default speed.
  if (!(p.kick.duration > 0.0)) {
    throw InputError(p.source, field + ".duration", "must be > 0 s (an ideal impulse is {speed: S rad/s})");
  }
}

template <class Describe>
std::string WriteSection(const char* key, const DesignProblem& p, Describe describe, const std::string& extra = "") {
  return std::string(key) + ":\n" + extra + yaml::WriteFields(p, describe, 2);
}

std::string SpacingYaml(const Spacings& s) {
  if (s.form == Spacings::Form::kFamily) {
    return fmt::format("{{from: {}, to: {}, count: {}}}", FormatQuantity(s.values.front(), Unit::kMeter),
                       FormatQuantity(s.values.back(), Unit::kMeter), s.values.size());
  }
  if (s.form == Spacings::Form::kOne) return FormatQuantity(s.values.front(), Unit::kMeter);
  std::string out;
  for (const double d : s.values) out += (out.empty() ? "" : ", ") + FormatQuantity(d, Unit::kMeter);
  return "[" + out + "]";
}

// A model reference as LoadModel takes it: a preset name, or a path relative to the problem file.
std::string ResolveModel(const std::string& reference, const std::string& problem_source) {
  const bool path = reference.find('/') != std::string::npos || reference.find('.') != std::string::npos;
  if (!path || problem_source.empty() || std::filesystem::path(reference).is_absolute()) return reference;
  return (std::filesystem::path(problem_source).parent_path() / reference).lexically_normal().string();
}

model::RobotModel LoadProblemModel(const DesignProblem& p, const std::string& reference, const char* field) {
  const std::string resolved = ResolveModel(reference, p.source);
  try {
    return model::LoadModel(resolved);
  } catch (const InputError& e) {
    // An unknown preset or a missing file is the problem's field; a bad model file names itself.
    if (e.source() == resolved && (e.field() == "model" || e.field().empty())) {
      throw InputError(p.Origin(), field, fmt::format("'{}': {}", reference, e.message()));
    }
    throw;
  }
}

}  // namespace

DesignProblem ParseProblem(const std::string& text, const std::string& source) {
  DesignProblem p;
  p.source = source;
  p.sha256 = io::Sha256Hex(text);
  const YAML::Node root = yaml::Parse(text, source);
  if (!root.IsMap()) throw InputError(source, "", "expected a YAML map (a brachio design problem)");
  yaml::RejectUnknownKeys(root, {"problem", "description", "kind", "models", "ladder", "swingup", "capture", "integrator"},
                          source, "");
  p.name = yaml::ReadText(root, "problem", source, "", true);
  p.description = yaml::ReadText(root, "description", source, "", false);
  {
    yaml::FieldReader reader(root, source, "");
    reader.Choice("kind", p.kind, kProblemKindNames, "");
    const YAML::Node node = root["kind"];
    if (!node) throw InputError(source, "kind", "missing (expected ladder or swingup)");
  }
  ReadSection(root, "models", p, kModels, true);
  const char* section = ProblemKindName(p.kind);
  const char* other = ProblemKindName(p.kind == ProblemKind::kLadder ? ProblemKind::kSwingUp : ProblemKind::kLadder);
  if (root[other]) throw InputError(source, other, fmt::format("only for kind: {} (this problem is kind {})", other, section));
  const YAML::Node body = root[section];
  if (!body) throw InputError(source, section, "missing (expected a map with the spacing)");
  if (!body.IsMap()) throw InputError(source, section, "expected a map");
  const std::string where = std::string(section) + ".";
  if (p.kind == ProblemKind::kLadder) {
    yaml::FieldReader reader(body, source, where);
    for (const std::string& key : world::LadderKeys()) reader.Allow(key.c_str());
    VisitLadder(p, reader);
    reader.Finish();
    if (body["spacing"] && body["spacing"].IsMap()) {
      if (body["bars"]) throw InputError(source, where + "bars", "give either spacing or bars, not both");
      p.spacings = ReadSpacings(body["spacing"], source, where + "spacing");
    } else {
      const world::Ladder ladder = world::ReadLadder(body, source, where);
      if (body["bars"]) {
        p.spacings.form = Spacings::Form::kBars;
        p.spacings.values.clear();
        p.spacings.bars = ladder.bars();
      } else {
        p.spacings = ReadSpacings(body["spacing"], source, where + "spacing");
      }
    }
  } else {
    yaml::RejectUnknownKeys(body, {"spacing", "omega", "kick", "gains", "search", "horizon", "side", "limit_margin"},
                            source, where);
    p.spacings.values = {yaml::ReadQuantity(body, "spacing", Unit::kMeter, source, where)};
    if (body["omega"]) p.omega = yaml::ReadQuantity(body, "omega", Unit::kRadianPerSecond, source, where);
    if (body["kick"]) ReadKick(body["kick"], p);
    if (body["gains"] && body["search"]) throw InputError(source, where + "search", "give either gains or search, not both");
    if (!body["gains"] && !body["search"]) throw InputError(source, where + "gains", "missing (expected gains or search)");
    const std::string choice = body["gains"] ? "gains" : "search";
    const YAML::Node inner = body[choice];
    if (!inner.IsMap()) throw InputError(source, where + choice, "expected a map");
    yaml::FieldReader reader(inner, source, where + choice + ".");
    if (choice == "gains") {
      VisitGains(p, reader);
    } else {
      p.search = true;
      VisitSearch(p, reader);
    }
    reader.Finish();
    yaml::FieldReader rest(body, source, where);
    for (const char* key : {"spacing", "omega", "kick", "gains", "search"}) rest.Allow(key);
    VisitSwingUp(p, rest);
    rest.Finish();
  }
  ReadSection(root, "capture", p, kCapture, false);
  ReadSection(root, "integrator", p, kIntegrator, false);
  Validate(p);
  return p;
}

DesignProblem LoadProblem(const std::string& path) {
  return ParseProblem(yaml::ReadFileText(path, "design problem"), path);
}

std::string ProblemToYaml(const DesignProblem& p) {
  std::string out = fmt::format("problem: {}\n", model::QuotedYaml(p.name));
  if (!p.description.empty()) out += fmt::format("description: {}\n", model::QuotedYaml(p.description));
  out += fmt::format("kind: {}\n", ProblemKindName(p.kind));
  out += WriteSection("models", p, kModels);
  if (p.kind == ProblemKind::kLadder) {
    out += WriteSection("ladder", p, kLadder,
                        p.spacings.form == Spacings::Form::kBars ? world::LadderYaml(p.spacings.Ladder(), 2)
                                                                  : "  spacing: " + SpacingYaml(p.spacings) + "\n");
  } else {
    std::string head = "  spacing: " + FormatQuantity(p.spacings.values.front(), Unit::kMeter) + "\n";
    if (p.omega) head += "  omega: " + FormatQuantity(*p.omega, Unit::kRadianPerSecond) + "\n";
    head += p.kick.IsPulse() ? fmt::format("  kick: {{voltage: {}, duration: {}}}\n", FormatQuantity(p.kick.voltage, Unit::kVolt),
                                           FormatQuantity(p.kick.duration, Unit::kSecond))
                             : fmt::format("  kick: {{speed: {}}}\n", FormatQuantity(p.kick.speed, Unit::kRadianPerSecond));
    yaml::FieldWriter inner(4);
    if (p.search) {
      VisitSearch(p, inner);
    } else {
      VisitGains(p, inner);
    }
    head += std::string(p.search ? "  search:\n" : "  gains:\n") + inner.text();
    out += WriteSection("swingup", p, kSwingUp, head);
  }
  out += WriteSection("capture", p, kCapture);
  out += WriteSection("integrator", p, kIntegrator);
  return out;
}

void Validate(const DesignProblem& p) {
  const std::string source = p.Origin();
  const auto check = [&](auto describe, const std::string& where) { yaml::CheckFields(p, describe, source, where); };
  check(kCapture, "capture.");
  check(kIntegrator, "integrator.");
  if (p.plant.empty()) throw InputError(source, "models.plant", "missing (expected a preset or a model file)");
  const std::string section = ProblemKindName(p.kind);
  const std::string spacing = section + ".spacing";
  if (p.spacings.form == Spacings::Form::kBars) {
    if (p.kind != ProblemKind::kLadder) throw InputError(source, section + ".bars", "only for kind: ladder");
    world::Validate(p.spacings.Ladder(), 0.0, source, section + ".");
    check(kLadder, "ladder.");
    return;
  }
  if (p.spacings.values.empty()) throw InputError(source, spacing, "missing (expected a spacing with its unit)");
  if (p.spacings.values.size() > static_cast<std::size_t>(kMaxSpacings)) {
    throw InputError(source, spacing, fmt::format("{} spacings: expected at most {}", p.spacings.values.size(), kMaxSpacings));
  }
  for (const double d : p.spacings.values) {
    if (!(d > 0.0) || !std::isfinite(d)) {
      throw InputError(source, spacing, fmt::format("{} m: expected a spacing > 0 m", FormatNumber(d)));
    }
  }
  if (p.kind == ProblemKind::kLadder) {
    check(kLadder, "ladder.");
    return;
  }
  if (p.spacings.values.size() != 1) throw InputError(source, spacing, "a swing-up aims at one bar: give one spacing");
  check(kSwingUp, "swingup.");
  if (p.search) {
    check(kSearch, "swingup.search.");
    if (!(p.box.ke_max > p.box.ke_min)) throw InputError(source, "swingup.search.ke", "expected from < to");
    if (!(p.box.ratio_max > p.box.ratio_min)) throw InputError(source, "swingup.search.energy_ratio", "expected from < to");
    if (p.box.seed != std::floor(p.box.seed)) throw InputError(source, "swingup.search.seed", "expected an integer");
  } else {
    check(kGains, "swingup.gains.");
  }
  if (p.omega && !Bounds::PositiveUpTo(config::kMaxOmega).Contains(*p.omega)) {
    throw InputError(source, "swingup.omega",
                     fmt::format("{} is out of range (expected {})", FormatNumber(*p.omega),
                                 Bounds::PositiveUpTo(config::kMaxOmega).Describe(Unit::kRadianPerSecond)));
  }
  if (p.kick.IsPulse()) {
    if (!std::isfinite(p.kick.voltage) || p.kick.voltage == 0.0) {
      throw InputError(source, "swingup.kick.voltage", "must be a non-zero finite voltage (its sign picks the swing direction)");
    }
    if (!(p.kick.duration < p.horizon)) throw InputError(source, "swingup.kick.duration", "must be shorter than the horizon");
  } else {
    if (!(p.kick.duration == 0.0)) throw InputError(source, "swingup.kick.duration", "must be > 0 s");
    if (!std::isfinite(p.kick.speed) || p.kick.speed == 0.0) {
      throw InputError(source, "swingup.kick.speed", "must be a non-zero finite rate in rad/s (its sign picks the swing direction)");
    }
  }
}

ProblemModels LoadModels(const DesignProblem& p) {
  ProblemModels m;
  m.plant = LoadProblemModel(p, p.plant, "models.plant");
  m.controller = p.controller.empty() ? m.plant : LoadProblemModel(p, p.controller, "models.controller");
  // The laws' own conditions (l1 = l2, eq. 6), checked where a law is designed, not at loading.
  model::ValidateForTargetDynamics(m.plant.parameters, m.plant.source);
  model::ValidateForTargetDynamics(m.controller.parameters, m.controller.source);
  if (m.plant.pivot_b) model::ValidateForTargetDynamics(*m.plant.pivot_b, m.plant.source, "pivot_b.");
  if (m.controller.pivot_b) model::ValidateForTargetDynamics(*m.controller.pivot_b, m.controller.source, "pivot_b.");
  const std::string section = std::string(ProblemKindName(p.kind)) + ".";
  if (p.spacings.form == Spacings::Form::kBars) {
    world::Validate(p.spacings.Ladder(), m.plant.parameters.l1 + m.plant.parameters.l2, p.Origin(), section);
    return m;
  }
  for (const double d : p.spacings.values) model::RequireReachable(m.plant.parameters, d, p.Origin(), section + "spacing");
  return m;
}

bool LadderRungs::converged() const noexcept {
  for (const auto& d : designs) {
    if (!d.report.converged()) return false;
  }
  return !designs.empty();
}

namespace {

// "bar 4 at (2.4, 0.08) m": the bar a rung aims at, in the world frame.
std::string BarName(const world::Ladder& ladder, std::size_t bar) {
  const world::Point p = ladder.Bar(bar);
  return fmt::format("bar {} at ({:.4g}, {:+.4g}) m", bar, p.x, p.y);
}

}  // namespace

std::string UnreachableReason(const LadderProblem& p, const LadderDesign& d) {
  bool fast = false, limits = false;
  std::string verdicts;
  for (const LadderRoot& r : d.roots) {
    fast = fast || r.verdict == RootVerdict::kFastArrival;
    limits = limits || r.verdict == RootVerdict::kBeyondLimits;
    if (!r.physical) verdicts += fmt::format("{}omega {:.4g} rad/s: {}", verdicts.empty() ? "" : "; ", r.omega, r.rejection);
  }
  std::string why =
      d.roots.empty()
          ? fmt::format("no omega in the scanned range brings the gripper to the bar (closest: {:.3g} m {} at omega = "
                        "{:.4g} rad/s)",
                        std::abs(d.closest_residual), d.closest_residual < 0.0 ? "short" : "beyond", d.closest_omega)
          : fmt::format("no physical root ({})", verdicts);
  std::string remedy;
  if (limits) {
    remedy = "more energy than one swing gets within the drive's limits: a swing-up (pumping over several swings) or an "
             "intermediate bar would reach it";
  } else if (fast) {
    remedy = fmt::format("every root arrives faster than the gripper catches ({} m/s): an intermediate bar would reach it",
                         p.max_arrival_speed);
  } else {
    remedy = "an intermediate bar would reach it";
  }
  return why + "; " + remedy;
}

namespace {

// DesignLadderRungs for one model (`models` null) or for the arm that pivots in each rung.
LadderRungs DesignRungs(const LadderProblem& base, const world::Ladder& ladder, LadderOptions options,
                        const ProblemModels* models) {
  LadderRungs out;
  out.ladder = ladder;
  const bool per_arm = models && ArmsDiffer(*models);
  const std::size_t rungs = ladder.regular() ? (per_arm ? 2 : 1) : ladder.rungs();
  for (std::size_t k = 0; k < rungs; ++k) {
    const world::Swing swing = world::RungSwing(ladder, k);
    LadderProblem rung = base;
    const int arm = RungPivotArm(k);
    if (per_arm) {
      rung.plant = models->plant.ForPivot(arm);
      rung.controller = models->controller.ForPivot(arm);
    }
    out.arms.push_back(!per_arm ? config::RungArm::kEither : arm == 0 ? config::RungArm::kA : config::RungArm::kB);
    rung.rear = model::AsVector(swing.RearOffset());
    rung.target = model::AsVector(swing.TargetOffset());
    if (!rung.Mirrored() && rung.condition == LadderCondition::kSymmetric) rung.condition = LadderCondition::kReach;
    out.spacings.push_back(rung.Distance());
    out.problems.push_back(rung);
    out.conditions.push_back(rung.condition);
    out.designs.push_back(DesignLadder(rung, options));
    const LadderDesign& d = out.designs.back();
    if (!d.report.converged()) {
      out.stopped = fmt::format("rung {} cannot take {} from {}: {}", k + 1, BarName(ladder, k + 2), BarName(ladder, k + 1),
                                UnreachableReason(rung, d));
      break;
    }
    options.omega_guess = d.omega;
  }
  return out;
}

}  // namespace

LadderRungs DesignLadderRungs(const LadderProblem& base, const world::Ladder& ladder, LadderOptions options) {
  return DesignRungs(base, ladder, std::move(options), nullptr);
}

LadderRungs DesignLadderRungs(const LadderProblem& base, const world::Ladder& ladder, LadderOptions options,
                              const ProblemModels& models) {
  return DesignRungs(base, ladder, std::move(options), &models);
}

LadderDesign DesignSwingUpLadder(const model::RobotModel& plant, const model::RobotModel& controller, double spacing) {
  return DesignSwingUpLadder(plant, controller, spacing, 0);
}

LadderDesign DesignSwingUpLadder(const model::RobotModel& plant, const model::RobotModel& controller, double spacing,
                                 int arm) {
  LadderProblem ladder = LadderProblemFor(plant, spacing);
  ladder.plant = plant.ForPivot(arm);
  ladder.controller = controller.ForPivot(arm);
  return DesignLadder(ladder, {});
}

LadderSolution SolveLadder(const DesignProblem& p, const ProblemModels& m, const LadderOptions& options) {
  LadderProblem base = LadderProblemFor(m.plant, p.spacings.Ladder().Gap(0), p.condition);
  base.controller = m.controller.parameters;
  base.max_arrival_speed = p.capture_max_speed;
  LadderOptions o = options;
  o.rtol = o.atol = p.rtol;
  LadderSolution s;
  s.family = p.spacings.form == Spacings::Form::kFamily;
  if (s.family) {
    s.rungs.spacings = p.spacings.values;
    s.rungs.designs = DesignLadderFamily(base, p.spacings.values, o);
    s.rungs.conditions.assign(s.rungs.designs.size(), p.condition);
    for (const double d : p.spacings.values) {
      s.rungs.problems.push_back(base);
      s.rungs.problems.back().SetLevel(d);
    }
  } else {
    s.rungs = DesignLadderRungs(base, p.spacings.Ladder(), o, m);
  }
  return s;
}

SwingUpProblem SwingUpProblemOf(const DesignProblem& p, const ProblemModels& m, double& ladder_omega) {
  const double spacing = p.spacings.values.front();
  const LadderDesign ladder = DesignSwingUpLadder(m.plant, m.controller, spacing);
  ladder_omega = ladder.report.converged() ? ladder.omega : 0.0;
  SwingUpProblem s = SwingUpProblemFor(m.plant, spacing, 0.0);
  s.controller = m.controller.parameters;
  if (p.omega) {
    s.omega = *p.omega;
  } else if (ladder.report.converged()) {
    s.omega = ladder.omega;
  } else {
    throw InputError(p.Origin(), "swingup.omega",
                     fmt::format("no ladder design for d = {} m on {} ({}); give omega", spacing, m.plant.name,
                                 ladder.report.message));
  }
  s.ke = p.ke;
  s.energy_ratio = p.energy_ratio;
  s.kick = p.kick;
  s.tolerance = p.capture_tolerance;
  s.max_capture_speed = p.capture_max_speed;
  s.horizon = p.horizon;
  s.side = p.side;
  s.rtol = p.rtol;
  s.limit_margin = p.limit_margin;
  return s;
}

SwingUpSolution SolveSwingUp(const DesignProblem& p, const ProblemModels& m) {
  SwingUpSolution out;
  out.problem = SwingUpProblemOf(p, m, out.ladder_omega);
  if (p.search) {
    SwingUpSearchOptions so;
    so.ke_min = p.box.ke_min;
    so.ke_max = p.box.ke_max;
    so.ratio_min = p.box.ratio_min;
    so.ratio_max = p.box.ratio_max;
    so.objective = p.box.objective;
    so.seed = static_cast<unsigned>(p.box.seed);
    out.design = SearchSwingUp(out.problem, so);
  } else {
    out.design = EvaluateSwingUpDesign(out.problem);
  }
  if (ArmsDiffer(m)) {
    // The swing-up hangs from arm A; the ladder swings after it start with arm B on the pivot.
    const LadderDesign b = DesignSwingUpLadder(m.plant, m.controller, p.spacings.values.front(), 1);
    out.ladder_omega_b = b.report.converged() ? b.omega : 0.0;
  }
  return out;
}

namespace {

config::ControllerConfig ConfigBase(const DesignProblem& p, const ProblemModels& m, const std::string& command) {
  config::ControllerConfig c;
  c.model = m.controller;
  c.capture_tolerance = p.capture_tolerance;
  c.capture_max_speed = p.capture_max_speed;
  c.provenance = config::MakeProvenance(command);
  if (!p.source.empty()) {
    c.provenance.problem = p.source;
    c.provenance.problem_sha256 = p.sha256;
  }
  return c;
}

}  // namespace

DesignProblem ForConfig(DesignProblem p) {
  if (p.kind == ProblemKind::kSwingUp && p.side == CaptureSide::kEither) p.side = CaptureSide::kFront;
  return p;
}

void RequireConfigurable(const DesignProblem& p) {
  if (p.kind == ProblemKind::kLadder) {
    if (p.spacings.form == Spacings::Form::kFamily) {
      throw InputError(p.Origin(), "ladder.spacing", "a config is for one ladder: a family (from, to, count) has none");
    }
    return;
  }
  // What is designed is what runs: the runtime kicks with a voltage pulse and swings toward the
  // bar ahead, so a config is designed that way.
  if (!p.kick.IsPulse()) {
    throw InputError(p.Origin(), "swingup.kick",
                     "a config needs a voltage-pulse kick the runtime can apply: add --kick-voltage V --kick-duration T "
                     "(in a problem file, kick: {voltage: V, duration: T})");
  }
  if (p.side != CaptureSide::kFront) {
    throw InputError(p.Origin(), "swingup.side", "a config swings toward the bar ahead: use --side front (side: front)");
  }
}

config::ControllerConfig ToControllerConfig(const DesignProblem& p, const ProblemModels& m, const LadderSolution& s,
                                            const std::string& command) {
  RequireConfigurable(p);
  if (!s.converged()) throw InputError(p.Origin(), "ladder.spacing", "no config: the design did not converge");
  config::ControllerConfig c = ConfigBase(p, m, command);
  c.ladder = s.rungs.ladder;
  for (std::size_t i = 0; i < s.rungs.designs.size(); ++i) {
    const config::RungArm arm = i < s.rungs.arms.size() ? s.rungs.arms[i] : config::RungArm::kEither;
    c.rungs.push_back({s.rungs.designs[i].omega, arm});
  }
  c.provenance.solver_status = SolverStatusName(s.rungs.designs.back().report.status);
  for (const auto& d : s.rungs.designs) c.provenance.residual = std::max(c.provenance.residual, std::abs(d.report.residual));
  c.provenance.condition = LadderConditionName(s.rungs.conditions.front());
  for (std::size_t i = 1; i < s.rungs.conditions.size(); ++i) {
    if (s.rungs.conditions[i] != s.rungs.conditions.front()) {
      c.provenance.condition += std::string(",") + LadderConditionName(s.rungs.conditions[i]);
    }
  }
  config::Validate(c, p.Origin());
  return c;
}

config::ControllerConfig ToControllerConfig(const DesignProblem& p, const ProblemModels& m, const SwingUpSolution& s,
                                            const std::string& command) {
  RequireConfigurable(p);
  if (!s.converged()) throw InputError(p.Origin(), "swingup", "no config: the design is not capture-consistent");
  if (!(s.ladder_omega > 0.0)) throw InputError(p.Origin(), "swingup.spacing", "no ladder omega to continue with for this spacing");
  config::ControllerConfig c = ConfigBase(p, m, command);
  config::SwingUpLawConfig law;
  law.omega = s.problem.omega;
  law.ke = s.design.ke;
  law.energy_ratio = s.design.energy_ratio;
  law.pumping = s.problem.pumping;
  law.kick = {s.problem.kick.voltage, s.problem.kick.duration};
  c.swingup = law;
  c.ladder = world::Ladder::Regular(s.problem.spacing);
  if (ArmsDiffer(m)) {
    if (!(s.ladder_omega_b > 0.0)) {
      throw InputError(p.Origin(), "swingup.spacing", "no ladder omega with arm B on the pivot to continue with for this spacing");
    }
    c.rungs.push_back({s.ladder_omega, config::RungArm::kA});
    c.rungs.push_back({s.ladder_omega_b, config::RungArm::kB});
  } else {
    c.rungs.push_back({s.ladder_omega, config::RungArm::kEither});
  }
  c.provenance.solver_status = SolverStatusName(s.design.report.status);
  c.provenance.residual = s.design.report.residual;
  c.provenance.limits = fmt::format("margin {:g}: peak |v_r| {:.4g} V of {:g} V, peak |theta2_dot| {:.4g} rad/s of {:g} rad/s",
                                    s.problem.limit_margin, s.design.evaluation.peak_voltage, s.problem.limits.voltage,
                                    s.design.evaluation.peak_elbow_speed, s.problem.limits.elbow_speed);
  c.provenance.condition =
      p.search ? std::string("swingup-search-") + NameOf(p.box.objective)
               : "swingup-evaluation";
  config::Validate(c, p.Origin());
  return c;
}

std::string ProblemFormatReference() {
  // The sections' own descriptions (Visit*), with the fields of several forms (the spacing, the
  // kick, gains or search) named beside them, as ParseProblem reads them.
  const DesignProblem p;
  yaml::FieldDoc doc;
  doc.Text("problem", p.name, "the problem's name");
  doc.Text("description", p.description, "what it is", /*optional=*/true);
  doc.Choice("kind", p.kind, kProblemKindNames, "what is designed: omega for a ladder, or K_e and R for a swing-up");
  doc.Group("models", "", [&] { VisitModels(p, doc); });
  doc.Group("ladder", "kind ladder", [&] {
    doc.Custom("spacing", "a spacing (0.6 m), a list of them, or {from, to, count}",
               "a regular ladder, bars at one height (rung k takes a bar d_k ahead, the start bars d_0 apart), or a "
               "family (one design each)",
               /*optional=*/true);
    doc.Custom("bars", "a list of {x: X m, y: Y m}", "the bars as points in the order of travel, bar 0 at the origin "
               "(instead of spacing)", /*optional=*/true);
    VisitLadder(p, doc);
  }, /*optional=*/true);
  doc.Group("swingup", "kind swingup", [&] {
    doc.Custom("spacing", "a spacing (0.6 m)", "the bar the swing-up aims at");
    doc.Custom("omega", "a quantity in rad/s", "the target's omega (default: the ladder omega of the spacing)", true);
    doc.Custom("kick", "{voltage: V, duration: T s} or {speed: S rad/s}", "the pulse before the law starts", true);
    doc.Group("gains", "K_e and R given (or search)", [&] { VisitGains(p, doc); }, /*optional=*/true);
    doc.Group("search", "K_e and R searched in a box (or gains)", [&] { VisitSearch(p, doc); }, /*optional=*/true);
    VisitSwingUp(p, doc);
  }, /*optional=*/true);
  doc.Group("capture", "", [&] { VisitCapture(p, doc); }, /*optional=*/true);
  doc.Group("integrator", "", [&] { VisitIntegrator(p, doc); }, /*optional=*/true);
  return yaml::ReferenceTable(doc.Rows());
}

}  // namespace brachio::design
