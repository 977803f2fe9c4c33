#include "brachio/study/uncertainty.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <type_traits>

#include "brachio/common/error.h"
#include "brachio/io/hash.h"
#include "brachio/model/model_io.h"
#include "common/yaml_io.h"

namespace brachio::study {
namespace {

// A quantity the file may name: where it lives, its unit, what it must stay above, and where
// a sample holds it. The plant's are the model's parameters (model::ParameterFields).
// (kSigned: a displacement, a nominal of 0 and either sign, within ±limit.)
enum class Sign { kPositive, kNonNegative, kSigned };
struct Known {
  std::string group;
  std::string name;
  Unit unit;
  Sign sign;
  double limit;                           // the plausible upper bound (a larger draw is refused)
  double model::Parameters::*plant;       // a plant quantity's parameter, else null
  double* (*robot)(Sample&);              // a robot quantity's place in the sample, else null
};

// What a plant parameter of this unit must stay within; false for one that is not uncertain
// (g, the planet's rather than the robot's).
bool PlantBound(Unit unit, Sign& sign, double& limit) {
  switch (unit) {
    case Unit::kKilogram: sign = Sign::kPositive, limit = model::kMaxMass; return true;
    case Unit::kKilogramMeter2: sign = Sign::kPositive, limit = model::kMaxInertia; return true;
    case Unit::kMeter: sign = Sign::kPositive, limit = model::kMaxLength; return true;
    case Unit::kNewtonMeterSecond: sign = Sign::kNonNegative, limit = model::kMaxFriction; return true;
    case Unit::kNewtonMeter: sign = Sign::kNonNegative, limit = model::kMaxFriction; return true;
    case Unit::kNewtonMeterPerVolt: sign = Sign::kPositive, limit = model::kMaxTorqueConstant; return true;
    default: return false;
  }
}

// Every quantity a file may name, plant first (in the model's order), then the robot's.
const std::vector<Known>& KnownQuantities() {
  static const std::vector<Known> known = [] {
    std::vector<Known> k;
    for (const model::ParameterField& f : model::ParameterFields()) {
      Sign sign = Sign::kPositive;
      double limit = 0.0;
      if (f.optional) {
        // A term a real robot adds (armature, offsets, lag): its own bounds say how it may vary.
        sign = f.bounds.lower < 0.0 ? Sign::kSigned : (f.bounds.lower_open ? Sign::kPositive : Sign::kNonNegative);
        limit = std::isfinite(f.bounds.plausible) ? f.bounds.plausible : f.bounds.upper;
        if (sign == Sign::kSigned && std::isfinite(f.bounds.upper)) limit = std::min(limit, f.bounds.upper);
        k.push_back({"plant", f.name, f.unit, sign, limit, f.member, nullptr});
      } else if (PlantBound(f.unit, sign, limit)) {
        k.push_back({"plant", f.name, f.unit, sign, limit, f.member, nullptr});
      }
    }
    const auto robot = [&k](const char* name, Unit unit, Sign sign, double limit, double* (*at)(Sample&)) {
      k.push_back({"robot", name, unit, sign, limit, nullptr, at});
    };
    // (release_delay: the delay's lower end, which the draw sets the upper end to as well)
    robot("gyro_bias", Unit::kRadianPerSecond, Sign::kNonNegative, 10.0,
          [](Sample& s) { return &s.robot.gyro_bias; });
    robot("gyro_noise", Unit::kRadianPerSecond, Sign::kNonNegative, 10.0,
          [](Sample& s) { return &s.robot.gyro_noise; });
    robot("gyro_drift", Unit::kRadianPerSecond, Sign::kNonNegative, 10.0,
          [](Sample& s) { return &s.robot.gyro_drift; });
    robot("release_delay", Unit::kSecond, Sign::kNonNegative, 10.0,
          [](Sample& s) { return &s.robot.release_delay_min; });
    robot("close_time", Unit::kSecond, Sign::kNonNegative, 10.0, [](Sample& s) { return &s.robot.close_time; });
    robot("cable_drag", Unit::kNewtonMeterSecond, Sign::kNonNegative, 10.0,
          [](Sample& s) { return &s.robot.cable_drag; });
    robot("packet_loss", Unit::kDimensionless, Sign::kNonNegative, 1.0, [](Sample& s) { return &s.packet_loss; });
    robot("kick_voltage", Unit::kVolt, Sign::kNonNegative, model::kMaxVoltage,
          [](Sample& s) { return &s.kick.voltage; });
    robot("kick_duration", Unit::kSecond, Sign::kPositive, 10.0, [](Sample& s) { return &s.kick.duration; });
    return k;
  }();
  return known;
}

// A bar's displacement in x or y under `group` ("ladder.each", "ladder.whole", "ladder.bars.J").
constexpr double kMaxDisplacement = 1.0;  // m: farther is another ladder
Known LadderCoordinate(const std::string& group, const char* name) {
  return {group, name, Unit::kMeter, Sign::kSigned, kMaxDisplacement, nullptr, nullptr};
}

// The values an entry of quantity k may hold: from 0 (exclusive for a positive one), or from
// -limit for a displacement, to its limit.
Bounds ValueRange(const Known& k) {
  if (k.sign == Sign::kSigned) return Bounds::Between(-k.limit, k.limit);
  return Bounds::Between(0.0, k.limit, /*lower_open=*/k.sign == Sign::kPositive);
}

const Known* Find(const std::string& group, const std::string& name) {
  for (const Known& k : KnownQuantities()) {
    if (group == k.group && name == k.name) return &k;
  }
  return nullptr;
}

std::vector<std::string> NamesIn(const char* group) {
  std::vector<std::string> names;
  for (const Known& k : KnownQuantities()) {
    if (k.group == group) names.push_back(k.name);
  }
  return names;
}

// The file's own fields (`plant` and `robot` are maps of entries, `groups` a list).
struct FileFields {
  std::string name, description;
  double seed = 1.0;

  template <class Self, class V>
  static void VisitFields(Self& f, V& v) {
    v.Text("uncertainty", f.name, "its name");
    v.Text("description", f.description, "", /*optional=*/true);
    v.Quantity("seed", f.seed, Unit::kDimensionless, Bounds::Between(0.0, 9007199254740992.0),
               "an integer: sample i is seeded by (seed, i)", /*optional=*/true);
    v.Custom("plant", "a map: parameter name to an entry {distribution, relative | absolute | from, to} or {fixed}", "the model parameters drawn", /*optional=*/true);
    v.Custom("robot", "a map: quantity name to an entry, as for plant", "the robot's sensor, gripper, link and kick quantities drawn", /*optional=*/true);
    v.Custom("groups", "a list of {name, members, correlation}", "correlated quantities", /*optional=*/true);
    v.Custom("ladder", "a map with each, whole and bars", "the bars' displacements (m), drawn per sample", /*optional=*/true);
  }
};

// The file's `ladder` and a named bar's entries (read as maps of entries).
struct LadderFields {
  template <class Self, class V>
  static void VisitFields(Self&, V& v) {
    v.Custom("each", "a map {x: entry, y: entry} (either optional)",
             "every bar the robot is not placed on (bars 0 and 1 from the ceiling, bar 0 hanging) displaced "
             "independently, relative to those", /*optional=*/true);
    v.Custom("whole", "a map {x: entry, y: entry} (either optional)",
             "one displacement per sample shared by every bar the robot is not placed on: the ladder ahead "
             "mounted off", /*optional=*/true);
    v.Custom("bars", "a map: bar index (1 or more) to {x: entry, y: entry}",
             "a named bar's own displacement, on top of each and whole (none for a bar the robot is placed on or "
             "the task does not reach)", /*optional=*/true);
  }
};

// An entry {fixed: Q}: the value, not drawn, within its quantity's bounds.
struct FixedFields {
  const Known* known = nullptr;
  double fixed = 0.0;

  template <class Self, class V>
  static void VisitFields(Self& f, V& v) {
    v.Quantity("fixed", f.fixed, f.known->unit, ValueRange(*f.known), "the value, in the quantity's unit");
  }
};

inline constexpr ChoiceName<Distribution> kDrawnNames[] = {
    {"uniform", Distribution::kUniform}, {"normal", Distribution::kNormal}, {"lognormal", Distribution::kLogNormal}};

// An entry drawn from a distribution: one of relative, absolute, or from and to (ReadEntry).
struct DrawnFields {
  const Known* known = nullptr;
  Distribution distribution = Distribution::kUniform;
  std::string relative;  // a fraction: "30 %" or 0.3
  double absolute = 0.0, from = 0.0, to = 0.0;

  template <class Self, class V>
  static void VisitFields(Self& f, V& v) {
    const Unit unit = f.known->unit;
    const Bounds spread = Bounds::Between(0.0, f.known->limit);
    const Bounds range = f.known->sign == Sign::kSigned ? ValueRange(*f.known) : spread;
    v.Choice("distribution", f.distribution, kDrawnNames, "the distribution");
    v.Text("relative", f.relative, "the spread as a fraction of the nominal value: 30 % or 0.3", /*optional=*/true);
    v.Quantity("absolute", f.absolute, unit, spread, "the spread in the quantity's unit", /*optional=*/true);
    v.Quantity("from", f.from, unit, range, "a uniform range's lower end", /*optional=*/true);
    v.Quantity("to", f.to, unit, range, "a uniform range's upper end", /*optional=*/true);
  }
};

// A correlated group (`members` and `correlation` are lists, or a number for the correlation).
struct GroupFields {
  std::string name;

  template <class Self, class V>
  static void VisitFields(Self& f, V& v) {
    v.Text("name", f.name, "its name");
    v.Custom("members", "a list of two or more quantities of this file", "the quantities correlated");
    v.Custom("correlation", "a number in (-1, 1), or the members' correlation matrix (a list of rows)", "their correlation");
  }
};

// "30 %" or a bare fraction "0.3", a spread from 0 to 1000 %.
double ReadFraction(const std::string& text, const std::string& source, const std::string& field) {
  const double v = ParseFraction(text, source, field);
  if (!(v >= 0.0 && v <= 10.0)) throw InputError(source, field, fmt::format("{}: expected a spread from 0 to 1000 %", text));
  return v;
}

// One entry of plant or robot: read, its form checked (one of relative, absolute, from/to),
// then its values against the quantity's bounds.
UncertainQuantity ReadEntry(const YAML::Node& node, const Known& k, const std::string& source) {
  const std::string where = fmt::format("{}.{}", k.group, k.name);
  if (!node.IsMap()) throw InputError(source, where, "expected a map such as {distribution: uniform, relative: 5 %}");
  UncertainQuantity q;
  q.group = k.group;
  q.name = k.name;
  if (node["fixed"]) {
    FixedFields f;
    f.known = &k;
    yaml::ReadFields(node, f, source, where + ".");
    yaml::CheckFields(f, source, where + ".");
    q.distribution = Distribution::kFixed;
    q.value = f.fixed;
    return q;
  }
  DrawnFields f;
  f.known = &k;
  yaml::ReadFields(node, f, source, where + ".");
  q.distribution = f.distribution;
  const int forms = (node["relative"] ? 1 : 0) + (node["absolute"] ? 1 : 0) + (node["from"] || node["to"] ? 1 : 0);
  if (forms != 1) {
    throw InputError(source, where, "give exactly one of relative: X %, absolute: Q, or from: A, to: B");
  }
  if (k.sign == Sign::kSigned && node["relative"]) {
    throw InputError(source, where + ".relative", "a displacement has no nominal to be relative to: use absolute: Q or from: A, to: B");
  }
  if (k.sign == Sign::kSigned && q.distribution == Distribution::kLogNormal) {
    throw InputError(source, where + ".distribution", "lognormal: a displacement is drawn uniform or normal");
  }
  if (node["absolute"] && q.distribution == Distribution::kLogNormal) {
    throw InputError(source, where + ".absolute", "a lognormal spread is relative: use relative: X %");
  }
  yaml::CheckFields(f, source, where + ".");
  if (node["relative"]) {
    q.relative = true;
    q.spread = ReadFraction(f.relative, source, where + ".relative");
  } else if (node["absolute"]) {
    q.relative = false;
    q.spread = f.absolute;
  } else {
    if (q.distribution != Distribution::kUniform) throw InputError(source, where, "from/to is a uniform range");
    if (!node["from"] || !node["to"]) throw InputError(source, where, "a range needs both from and to");
    q.distribution = Distribution::kRange;
    q.from = f.from;
    q.to = f.to;
    if (!(q.from <= q.to)) {
      throw InputError(source, where, fmt::format("expected {} <= from <= to <= {}",
                                                  FormatNumber(k.sign == Sign::kSigned ? -k.limit : 0.0), FormatNumber(k.limit)));
    }
  }
  return q;
}

// A bar's entries {x: entry, y: entry} under `group` (ladder.each, ladder.whole, ladder.bars.J).
BarDisplacement ReadDisplacement(const YAML::Node& node, const std::string& group, const std::string& source) {
  if (!node.IsMap()) throw InputError(source, group, "expected a map {x: entry, y: entry}, such as {y: {distribution: normal, absolute: 1 cm}}");
  yaml::RejectUnknownKeys(node, {"x", "y"}, source, group + ".");
  BarDisplacement d;
  if (node["x"]) d.x = ReadEntry(node["x"], LadderCoordinate(group, "x"), source);
  if (node["y"]) d.y = ReadEntry(node["y"], LadderCoordinate(group, "y"), source);
  return d;
}

// A named bar's index: an integer from 1 (bar 0 is the frame's origin, where the robot is placed).
std::size_t ReadBarIndex(const YAML::Node& key, const std::string& source) {
  const std::string text = key.IsScalar() ? key.Scalar() : "";
  const std::string field = "ladder.bars." + text;
  std::size_t used = 0;
  long index = -1;
  try {
    index = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw InputError(source, field, "expected a bar index, an integer such as 3");
  if (index == 0) throw InputError(source, field, "bar 0 does not move: the robot is placed on it (the frame's origin)");
  if (index < 1 || static_cast<std::size_t>(index) >= world::kMaxBars) {
    throw InputError(source, field, fmt::format("expected a bar index from 1 to {}", world::kMaxBars - 1));
  }
  return static_cast<std::size_t>(index);
}

LadderUncertainty ReadLadder(const YAML::Node& node, const std::string& source) {
  if (!node.IsMap()) throw InputError(source, "ladder", "expected a map with each, whole or bars");
  LadderFields f;
  yaml::ReadFields(node, f, source, "ladder.");
  LadderUncertainty l;
  if (node["each"]) l.each = ReadDisplacement(node["each"], "ladder.each", source);
  if (node["whole"]) l.whole = ReadDisplacement(node["whole"], "ladder.whole", source);
  if (const YAML::Node bars = node["bars"]) {
    if (!bars.IsMap()) throw InputError(source, "ladder.bars", "expected a map: bar index to {x: entry, y: entry}, such as {3: {y: {fixed: 1 cm}}}");
    for (const auto& entry : bars) {
      const std::size_t index = ReadBarIndex(entry.first, source);
      if (l.bars.count(index) != 0) throw InputError(source, fmt::format("ladder.bars.{}", index), "bar given twice");
      l.bars[index] = ReadDisplacement(entry.second, fmt::format("ladder.bars.{}", index), source);
    }
  }
  if (l.empty()) throw InputError(source, "ladder", "no displacement: give each, whole or bars, or leave ladder out");
  return l;
}

// L with L Lᵀ = c (lower-triangular); false when c is not positive definite.
bool Cholesky(const std::vector<std::vector<double>>& c, std::vector<std::vector<double>>& l) {
  const std::size_t n = c.size();
  l.assign(n, std::vector<double>(n, 0.0));
  for (std::size_t j = 0; j < n; ++j) {
    double d = c[j][j];
    for (std::size_t k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
    if (!(d > 1e-12)) return false;
    l[j][j] = std::sqrt(d);
    for (std::size_t i = j + 1; i < n; ++i) {
      double s = c[i][j];
      for (std::size_t k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
      l[i][j] = s / l[j][j];
    }
  }
  return true;
}

// One correlation, a number in (−1, 1).
double ReadCorrelation(const YAML::Node& node, const std::string& source, const std::string& field) {
  const double r = node.IsScalar() ? ParseQuantity(node.Scalar(), Unit::kDimensionless, source, field)
                                   : std::numeric_limits<double>::quiet_NaN();
  if (!(r > -1.0 && r < 1.0)) {
    throw InputError(source, field, fmt::format("{}: expected a correlation in (-1, 1)", node.IsScalar() ? node.Scalar() : "not a number"));
  }
  return r;
}

CorrelatedGroup ReadGroup(const YAML::Node& node, std::size_t k, const Uncertainty& u, std::vector<bool>& grouped,
                          const std::string& source) {
  const std::string where = fmt::format("groups[{}]", k);
  if (!node.IsMap()) throw InputError(source, where, "expected a map {name: ..., members: [a, b], correlation: r}");
  GroupFields f;
  yaml::ReadFields(node, f, source, where + ".");
  CorrelatedGroup g;
  g.name = f.name;
  const YAML::Node members = node["members"];
  if (!members || !members.IsSequence() || members.size() < 2) {
    throw InputError(source, where + ".members", "expected a list of two or more quantities of this file, such as [m1, m2]");
  }
  for (std::size_t j = 0; j < members.size(); ++j) {
    const std::string field = fmt::format("{}.members[{}]", where, j);
    const std::string name = members[j].IsScalar() ? members[j].Scalar() : "";
    std::size_t index = u.quantities.size();
    for (std::size_t q = 0; q < u.quantities.size(); ++q) {
      if (u.quantities[q].name == name) index = q;
    }
    if (index == u.quantities.size()) {
      throw InputError(source, field, fmt::format("'{}': expected a quantity this file gives under plant or robot", name));
    }
    if (u.quantities[index].distribution == Distribution::kFixed) {
      throw InputError(source, field, fmt::format("'{}' is fixed: only a drawn quantity can be correlated", name));
    }
    if (grouped[index]) throw InputError(source, field, fmt::format("'{}' is already in a group: a quantity joins one group only", name));
    grouped[index] = true;
    g.members.push_back(index);
  }
  const std::size_t n = g.members.size();
  const std::string field = where + ".correlation";
  const YAML::Node c = node["correlation"];
  if (!c) throw InputError(source, field, "missing: give one correlation r in (-1, 1) or the members' matrix");
  g.correlation.assign(n, std::vector<double>(n, 1.0));
  if (c.IsSequence()) {
    if (c.size() != n) throw InputError(source, field, fmt::format("expected a {} x {} matrix (one row per member)", n, n));
    for (std::size_t i = 0; i < n; ++i) {
      if (!c[i].IsSequence() || c[i].size() != n) {
        throw InputError(source, field, fmt::format("row {}: expected {} numbers (one per member)", i + 1, n));
      }
      for (std::size_t j = 0; j < n; ++j) {
        const std::string entry = fmt::format("{}[{}][{}]", field, i, j);
        if (i == j) {
          const double d = c[i][j].IsScalar() ? ParseQuantity(c[i][j].Scalar(), Unit::kDimensionless, source, entry) : 0.0;
          if (d != 1.0) throw InputError(source, entry, "expected 1 on the diagonal");
        } else {
          g.correlation[i][j] = ReadCorrelation(c[i][j], source, entry);
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (g.correlation[i][j] != g.correlation[j][i]) {
          throw InputError(source, field, fmt::format("not symmetric: [{}][{}] is {} but [{}][{}] is {}", i, j,
                                                      FormatNumber(g.correlation[i][j]), j, i, FormatNumber(g.correlation[j][i])));
        }
      }
    }
  } else {
    const double r = ReadCorrelation(c, source, field);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) g.correlation[i][j] = i == j ? 1.0 : r;
    }
    if (!(r > -1.0 / static_cast<double>(n - 1))) {
      throw InputError(source, field, fmt::format("{}: not positive definite: {} members need a common correlation above -1/{} = {}",
                                                  c.Scalar(), n, n - 1, FormatNumber(-1.0 / static_cast<double>(n - 1))));
    }
  }
  if (!Cholesky(g.correlation, g.cholesky)) {
    throw InputError(source, field, "the correlation matrix is not positive definite: expected a valid correlation matrix");
  }
  return g;
}

// SplitMix64: the sample's seed from the file's seed and the index, so that sample i is the
// same whoever draws it and in whatever order.
std::uint64_t Mix(std::uint64_t x) noexcept {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Where a quantity's value lives in a sample.
double* Field(Sample& s, const Known& k) { return k.plant ? &(s.plant.*k.plant) : k.robot(s); }

// A quantity's value around `nominal` from one uniform number a in [−1, 1) and one standard
// normal z.
double Drawn(const UncertainQuantity& q, double nominal, double a, double z) {
  switch (q.distribution) {
    case Distribution::kUniform: return q.relative ? nominal * (1.0 + q.spread * a) : nominal + q.spread * a;
    case Distribution::kNormal: return q.relative ? nominal * (1.0 + q.spread * z) : nominal + q.spread * z;
    case Distribution::kLogNormal: return nominal * std::exp(q.spread * z);
    case Distribution::kRange: return q.from + 0.5 * (a + 1.0) * (q.to - q.from);
    case Distribution::kFixed: return q.value;
  }
  return nominal;
}

// The ladder's draws: a stream per bar and one for the whole ladder, apart from the sample's.
// Every coordinate's draw takes one uniform and one normal number whether or not the file
// gives it, so that an entry added or removed leaves the others' draws alone.
class LadderStream {
 public:
  explicit LadderStream(std::uint64_t seed) : rng_(seed) {}
  double Displacement(const std::optional<UncertainQuantity>& q) {
    const double a = unit_(rng_), z = normal_(rng_);
    return q ? Drawn(*q, 0.0, a, z) : 0.0;
  }
  world::Point Displacement(const BarDisplacement& d) {
    const double x = Displacement(d.x);
    return {x, Displacement(d.y)};
  }

 private:
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> unit_{-1.0, 1.0};
  std::normal_distribution<double> normal_{0.0, 1.0};
};

constexpr std::uint64_t kWholeLadderTag = 0x77686f6c65ULL;  // "whole"
constexpr std::uint64_t kBarTag = 0x6261727300000000ULL;    // "bars"

}  // namespace

Uncertainty ParseUncertainty(const std::string& text, const std::string& source) {
  yaml::RequireUtf8(text, source, "");
  const YAML::Node root = yaml::Parse(text, source);
  if (!root.IsMap()) throw InputError(source, "", "expected a YAML map with uncertainty, seed, plant and robot");
  FileFields f;
  yaml::ReadFields(root, f, source, "");
  Uncertainty u;
  u.source = source;
  u.name = f.name;
  u.description = f.description;
  if (root["seed"]) {
    const double seed = f.seed;
    if (!(seed >= 0.0 && seed <= 9007199254740992.0) || seed != std::floor(seed)) {
      throw InputError(source, "seed", "expected an integer from 0 to 2^53");
    }
    u.seed = static_cast<std::uint64_t>(seed);
  }
  for (const char* group : {"plant", "robot"}) {
    const YAML::Node g = root[group];
    if (!g || g.IsNull()) continue;
    if (!g.IsMap()) throw InputError(source, group, "expected a map of parameter: {distribution: ...}");
    yaml::RejectUnknownKeys(g, NamesIn(group), source, std::string(group) + ".");
    for (const auto& entry : g) {
      const std::string name = entry.first.Scalar();
      u.quantities.push_back(ReadEntry(entry.second, *Find(group, name), source));
    }
  }
  if (const YAML::Node ladder = root["ladder"]; ladder && !ladder.IsNull()) u.ladder = ReadLadder(ladder, source);
  if (u.quantities.empty() && u.ladder.empty()) {
    throw InputError(source, "plant", "no uncertain quantity: name at least one under plant, robot or ladder");
  }
  if (const YAML::Node groups = root["groups"]; groups && !groups.IsNull()) {
    if (!groups.IsSequence()) throw InputError(source, "groups", "expected a list of {name, members, correlation}");
    std::vector<bool> grouped(u.quantities.size(), false);
    for (std::size_t k = 0; k < groups.size(); ++k) u.groups.push_back(ReadGroup(groups[k], k, u, grouped, source));
  }
  u.sha256 = io::Sha256Hex(text);
  return u;
}

std::string UncertaintyFormatReference() {
  // The file's fields; one row per quantity it may name (unit and range from KnownQuantities,
  // so from the model's own description for the plant); an entry's fields in a dimensionless
  // stand-in quantity (each number is written in the quantity's unit).
  yaml::FieldDoc doc;
  const FileFields file;
  FileFields::VisitFields(file, doc);
  for (const Known& k : KnownQuantities()) {
    const Bounds range = Bounds::Between(0.0, k.limit, /*lower_open=*/k.sign == Sign::kPositive);
    const std::string unit = k.unit == Unit::kDimensionless ? std::string("plain numbers")
                                                            : fmt::format("its numbers in {}", UnitName(k.unit));
    const std::string form = fmt::format("an entry; {} ({})", unit, range.Describe(k.unit));
    doc.Custom((k.group + "." + k.name).c_str(), form.c_str(), "drawn, or fixed, per sample", /*optional=*/true);
  }
  const Known entry{"plant", "<entry>", Unit::kDimensionless, Sign::kNonNegative, std::numeric_limits<double>::infinity(),
                    nullptr, nullptr};
  DrawnFields drawn;
  drawn.known = &entry;
  yaml::FieldDoc entries("<group>.<entry>.");
  DrawnFields::VisitFields(drawn, entries);
  FixedFields fixed;
  fixed.known = &entry;
  FixedFields::VisitFields(fixed, entries);
  yaml::FieldDoc groups("groups[].");
  const GroupFields group;
  GroupFields::VisitFields(group, groups);
  yaml::FieldDoc ladder("ladder.");
  const LadderFields ladder_fields;
  LadderFields::VisitFields(ladder_fields, ladder);
  const Known coordinate = LadderCoordinate("ladder", "x");
  const std::string form = fmt::format("an entry as for plant, but absolute (no relative, no lognormal); its numbers in m: "
                                       "from, to and fixed {}, absolute 0 to {} m",
                                       ValueRange(coordinate).Describe(Unit::kMeter), FormatNumber(coordinate.limit));
  for (const char* axis : {"x", "y"}) {
    const std::string name = std::string("<each, whole or bars.J>.") + axis;
    const char* meaning = axis[0] == 'x' ? "the displacement along the ladder (ahead positive)" : "the displacement up";
    ladder.Custom(name.c_str(), form.c_str(), meaning, /*optional=*/true);
  }
  return yaml::ReferenceTable(doc.Rows() + entries.Rows() + groups.Rows() + ladder.Rows());
}

Uncertainty LoadUncertainty(const std::string& path) {
  return ParseUncertainty(yaml::ReadFileText(path, "uncertainty file"), path);
}

namespace {

// The sample with arm A's parameters drawn (DrawSample fills plant_b).
Sample DrawPivotA(const Uncertainty& u, std::uint64_t index, const model::Parameters& plant,
                  const runtime::SimulatedRobotOptions& robot, const config::Kick* kick) {
  Sample s;
  s.index = index;
  s.seed = Mix(Mix(u.seed) ^ index);
  s.plant = plant;
  s.robot = robot;
  s.robot.seed = s.seed;
  s.has_kick = kick != nullptr;
  s.kick = kick ? *kick : config::Kick{0.0, 0.0};  // without a kick, its quantities' nominal is 0
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  // The groups' correlated normals, L·ξ, from a stream of their own; `group_of` names each
  // quantity's group (or none).
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<std::size_t> group_of(u.quantities.size(), kNone);
  std::vector<double> latent(u.quantities.size(), 0.0);
  std::mt19937_64 group_rng(Mix(s.seed ^ 0x636f70756c61ULL));
  std::normal_distribution<double> group_normal(0.0, 1.0);
  for (std::size_t g = 0; g < u.groups.size(); ++g) {
    const CorrelatedGroup& group = u.groups[g];
    std::vector<double> xi(group.members.size());
    for (double& x : xi) x = group_normal(group_rng);
    for (std::size_t i = 0; i < group.members.size(); ++i) {
      double w = 0.0;
      for (std::size_t j = 0; j <= i; ++j) w += group.cholesky[i][j] * xi[j];
      latent[group.members[i]] = w;
      group_of[group.members[i]] = g;
    }
  }
  for (std::size_t qi = 0; qi < u.quantities.size(); ++qi) {
    const UncertainQuantity& q = u.quantities[qi];
    const Known& k = *Find(q.group, q.name);
    double* target = Field(s, k);
    const bool delay = q.name == "release_delay";
    const double nominal = delay ? 0.5 * (s.robot.release_delay_min + s.robot.release_delay_max) : *target;
    const double saved = *target;
    double v = nominal;
    for (int attempt = 0;; ++attempt) {
      if (attempt >= 1000) {
        throw InputError(u.source, q.group + "." + q.name,
                         fmt::format("the distribution keeps drawing values that are not > 0 around {}: narrow it",
                                     FormatNumber(nominal)));
      }
      // Every draw takes one uniform and one normal number, whatever the distribution, so
      // that changing one entry's distribution leaves the other entries' draws alone.
      double a = unit(rng), z = normal(rng);
      if (group_of[qi] != kNone) {
        // A member: its group's normal (a redraw: an independent one), a uniform through Φ.
        z = attempt == 0 ? latent[qi] : group_normal(group_rng);
        a = std::erf(z / std::sqrt(2.0));
      }
      v = Drawn(q, nominal, a, z);
      if (k.sign == Sign::kNonNegative) v = std::max(v, 0.0);
      const bool positive_ok = k.sign != Sign::kPositive || v > 0.0;
      *target = v;
      const bool geometry_ok = s.plant.lc1 <= s.plant.l1 && s.plant.lc2 <= s.plant.l2;
      *target = saved;
      if (positive_ok && geometry_ok) break;
    }
    v = std::min(v, k.limit);
    s.values.push_back(v);
    *target = v;
    if (delay) s.robot.release_delay_max = v;  // a draw is a fixed delay
  }
  s.ladder = u.ladder;
  if (!u.ladder.empty()) s.ladder_shift = LadderStream(Mix(s.seed ^ kWholeLadderTag)).Displacement(u.ladder.whole);
  if (u.ladder.whole.x) s.values.push_back(s.ladder_shift.x);
  if (u.ladder.whole.y) s.values.push_back(s.ladder_shift.y);
  return s;
}

}  // namespace

Sample DrawSample(const Uncertainty& u, std::uint64_t index, const model::Parameters& plant,
                  const runtime::SimulatedRobotOptions& robot, const config::Kick* kick, const model::Parameters* plant_b) {
  Sample s = DrawPivotA(u, index, plant, robot, kick);
  s.plant_b = plant_b != nullptr ? model::PivotBAfter(plant, *plant_b, s.plant) : s.plant;
  return s;
}


std::vector<std::string> DrawnNames(const Uncertainty& u) {
  std::vector<std::string> names;
  for (const UncertainQuantity& q : u.quantities) names.push_back(q.group + "." + q.name);
  if (u.ladder.whole.x) names.push_back("ladder.whole.x");
  if (u.ladder.whole.y) names.push_back("ladder.whole.y");
  return names;
}

std::vector<world::Point> PerturbBars(const Sample& s, std::vector<world::Point> bars, runtime::TaskStart start) {
  if (s.ladder.empty()) return bars;
  const std::size_t placed = start == runtime::TaskStart::kCeiling ? 2 : 1;  // the bars the robot is placed on
  const BarDisplacement none;
  for (std::size_t j = placed; j < bars.size(); ++j) {
    LadderStream stream(Mix(s.seed ^ Mix(kBarTag + j)));
    const world::Point own = stream.Displacement(s.ladder.each);
    const auto named = s.ladder.bars.find(j);
    const world::Point extra = stream.Displacement(named != s.ladder.bars.end() ? named->second : none);
    bars[j] = bars[j] + s.ladder_shift + own + extra;
  }
  return bars;
}

std::string DrawnLadderProblem(const std::vector<world::Point>& bars, double reach) {
  for (std::size_t i = 1; i < bars.size(); ++i) {
    const world::Point& a = bars[i - 1];
    const world::Point& b = bars[i];
    if (!(std::isfinite(b.x) && std::isfinite(b.y) && b.x > a.x)) {
      return "the drawn bars are out of order: a bar is not ahead of the one before";
    }
    const double gap = world::Distance(a, b);
    if (gap < world::kMinBarSeparation) return "the drawn bars are out of order: two bars at one point";
    if (gap > reach) return "a drawn bar is out of reach: farther from the one before than l1 + l2";
  }
  return "";
}

Interval WilsonInterval(long successes, long trials) noexcept {
  if (trials <= 0) return {0.0, 1.0};
  const double z = 1.959963984540054;
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(successes) / n;
  const double denominator = 1.0 + z * z / n;
  const double centre = (p + z * z / (2.0 * n)) / denominator;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

}  // namespace brachio::study
