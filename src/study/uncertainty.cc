#include "brachio/study/uncertainty.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "brachio/common/error.h"
#include "brachio/io/hash.h"
#include "common/yaml_io.h"

namespace brachio::study {
namespace {

// A quantity the file may name: where it lives, its unit, and what it must stay above.
enum class Sign { kPositive, kNonNegative };
struct Known {
  const char* group;
  const char* name;
  Unit unit;
  Sign sign;
  double limit;  // the plausible upper bound (a larger draw is refused)
};

constexpr Known kKnown[] = {
    {"plant", "m1", Unit::kKilogram, Sign::kPositive, model::kMaxMass},
    {"plant", "m2", Unit::kKilogram, Sign::kPositive, model::kMaxMass},
    {"plant", "I1", Unit::kKilogramMeter2, Sign::kPositive, model::kMaxInertia},
    {"plant", "I2", Unit::kKilogramMeter2, Sign::kPositive, model::kMaxInertia},
    {"plant", "l1", Unit::kMeter, Sign::kPositive, model::kMaxLength},
    {"plant", "l2", Unit::kMeter, Sign::kPositive, model::kMaxLength},
    {"plant", "lc1", Unit::kMeter, Sign::kPositive, model::kMaxLength},
    {"plant", "lc2", Unit::kMeter, Sign::kPositive, model::kMaxLength},
    {"plant", "d1", Unit::kNewtonMeterSecond, Sign::kNonNegative, model::kMaxFriction},
    {"plant", "d2", Unit::kNewtonMeterSecond, Sign::kNonNegative, model::kMaxFriction},
    {"plant", "c1", Unit::kNewtonMeter, Sign::kNonNegative, model::kMaxFriction},
    {"plant", "c2", Unit::kNewtonMeter, Sign::kNonNegative, model::kMaxFriction},
    {"plant", "K", Unit::kNewtonMeterPerVolt, Sign::kPositive, model::kMaxTorqueConstant},
    {"robot", "gyro_bias", Unit::kRadianPerSecond, Sign::kNonNegative, 10.0},
    {"robot", "gyro_noise", Unit::kRadianPerSecond, Sign::kNonNegative, 10.0},
    {"robot", "gyro_drift", Unit::kRadianPerSecond, Sign::kNonNegative, 10.0},
    {"robot", "release_delay", Unit::kSecond, Sign::kNonNegative, 10.0},
    {"robot", "close_time", Unit::kSecond, Sign::kNonNegative, 10.0},
    {"robot", "cable_drag", Unit::kNewtonMeterSecond, Sign::kNonNegative, 10.0},
    {"robot", "packet_loss", Unit::kDimensionless, Sign::kNonNegative, 1.0},
    {"robot", "kick_voltage", Unit::kVolt, Sign::kNonNegative, model::kMaxVoltage},
    {"robot", "kick_duration", Unit::kSecond, Sign::kPositive, 10.0},
};

const Known* Find(const std::string& group, const std::string& name) {
  for (const Known& k : kKnown) {
    if (group == k.group && name == k.name) return &k;
  }
  return nullptr;
}

std::vector<std::string> NamesIn(const char* group) {
  std::vector<std::string> names;
  for (const Known& k : kKnown) {
    if (std::string(group) == k.group) names.emplace_back(k.name);
  }
  return names;
}

// "30 %" or a bare fraction "0.3".
double ReadFraction(const YAML::Node& node, const std::string& source, const std::string& field) {
  if (!node.IsScalar()) throw InputError(source, field, "expected a fraction such as 30 % or 0.3");
  const double v = ParseFraction(node.Scalar(), source, field);
  if (!(v >= 0.0 && v <= 10.0)) throw InputError(source, field, fmt::format("{}: expected a spread from 0 to 1000 %", node.Scalar()));
  return v;
}

double ReadValue(const YAML::Node& node, Unit unit, const std::string& source, const std::string& field) {
  if (!node.IsScalar()) throw InputError(source, field, fmt::format("expected a quantity in {}", UnitName(unit)));
  const double v = ParseQuantity(node.Scalar(), unit, source, field);
  if (!std::isfinite(v)) throw InputError(source, field, "must be finite");
  return v;
}

UncertainQuantity ReadEntry(const YAML::Node& node, const Known& k, const std::string& source) {
  const std::string where = fmt::format("{}.{}", k.group, k.name);
  if (!node.IsMap()) throw InputError(source, where, "expected a map such as {distribution: uniform, relative: 5 %}");
  UncertainQuantity q;
  q.group = k.group;
  q.name = k.name;
  if (node["fixed"]) {
    yaml::RejectUnknownKeys(node, {"fixed"}, source, where + ".");
    q.distribution = Distribution::kFixed;
    q.value = ReadValue(node["fixed"], k.unit, source, where + ".fixed");
    if (!(q.value >= 0.0 && q.value <= k.limit) || (k.sign == Sign::kPositive && !(q.value > 0.0))) {
      throw InputError(source, where + ".fixed", fmt::format("expected a value {} 0 and at most {}",
                                                             k.sign == Sign::kPositive ? ">" : ">=", FormatNumber(k.limit)));
    }
    return q;
  }
  yaml::RejectUnknownKeys(node, {"distribution", "relative", "absolute", "from", "to"}, source, where + ".");
  const std::string d = yaml::ReadText(node, "distribution", source, where + ".", true);
  if (d == "uniform") {
    q.distribution = Distribution::kUniform;
  } else if (d == "normal") {
    q.distribution = Distribution::kNormal;
  } else if (d == "lognormal") {
    q.distribution = Distribution::kLogNormal;
  } else {
    throw InputError(source, where + ".distribution", fmt::format("'{}': expected uniform, normal or lognormal", d));
  }
  const int forms = (node["relative"] ? 1 : 0) + (node["absolute"] ? 1 : 0) + (node["from"] || node["to"] ? 1 : 0);
  if (forms != 1) {
    throw InputError(source, where, "give exactly one of relative: X %, absolute: Q, or from: A, to: B");
  }
  if (node["relative"]) {
    q.relative = true;
    q.spread = ReadFraction(node["relative"], source, where + ".relative");
  } else if (node["absolute"]) {
    if (q.distribution == Distribution::kLogNormal) {
      throw InputError(source, where + ".absolute", "a lognormal spread is relative: use relative: X %");
    }
    q.relative = false;
    q.spread = ReadValue(node["absolute"], k.unit, source, where + ".absolute");
    if (!(q.spread >= 0.0 && q.spread <= k.limit)) {
      throw InputError(source, where + ".absolute", fmt::format("expected a spread from 0 to {}", FormatNumber(k.limit)));
    }
  } else {
    if (q.distribution != Distribution::kUniform) throw InputError(source, where, "from/to is a uniform range");
    if (!node["from"] || !node["to"]) throw InputError(source, where, "a range needs both from and to");
    q.distribution = Distribution::kRange;
    q.from = ReadValue(node["from"], k.unit, source, where + ".from");
    q.to = ReadValue(node["to"], k.unit, source, where + ".to");
    if (!(q.from <= q.to) || q.from < 0.0 || q.to > k.limit) {
      throw InputError(source, where, fmt::format("expected 0 <= from <= to <= {}", FormatNumber(k.limit)));
    }
  }
  return q;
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
  yaml::RejectUnknownKeys(node, {"name", "members", "correlation"}, source, where + ".");
  CorrelatedGroup g;
  g.name = yaml::ReadText(node, "name", source, where + ".", true);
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

// Where a quantity's value lives in a sample (release_delay: the delay's lower end, which the
// draw sets the upper end to as well).
double* Field(Sample& s, const UncertainQuantity& q) {
  model::Parameters& p = s.plant;
  runtime::SimulatedRobotOptions& r = s.robot;
  const std::string& n = q.name;
  if (q.group == "plant") {
    for (auto [name, field] : {std::pair{"m1", &p.m1}, {"m2", &p.m2}, {"I1", &p.I1}, {"I2", &p.I2}, {"l1", &p.l1},
                               {"l2", &p.l2}, {"lc1", &p.lc1}, {"lc2", &p.lc2}, {"d1", &p.d1}, {"d2", &p.d2},
                               {"c1", &p.c1}, {"c2", &p.c2}, {"K", &p.K}}) {
      if (n == name) return field;
    }
    return nullptr;
  }
  for (auto [name, field] : {std::pair{"gyro_bias", &r.gyro_bias}, {"gyro_noise", &r.gyro_noise},
                             {"gyro_drift", &r.gyro_drift}, {"release_delay", &r.release_delay_min},
                             {"close_time", &r.close_time}, {"cable_drag", &r.cable_drag},
                             {"packet_loss", &s.packet_loss}, {"kick_voltage", &s.kick.voltage},
                             {"kick_duration", &s.kick.duration}}) {
    if (n == name) return field;
  }
  return nullptr;
}

}  // namespace

Uncertainty ParseUncertainty(const std::string& text, const std::string& source) {
  yaml::RequireUtf8(text, source, "");
  const YAML::Node root = yaml::Parse(text, source);
  if (!root.IsMap()) throw InputError(source, "", "expected a YAML map with uncertainty, seed, plant and robot");
  yaml::RejectUnknownKeys(root, {"uncertainty", "description", "seed", "plant", "robot", "groups"}, source, "");
  Uncertainty u;
  u.source = source;
  u.name = yaml::ReadText(root, "uncertainty", source, "", true);
  u.description = yaml::ReadText(root, "description", source, "", false);
  if (root["seed"]) {
    const double seed = ReadValue(root["seed"], Unit::kDimensionless, source, "seed");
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
  if (u.quantities.empty()) throw InputError(source, "plant", "no uncertain quantity: name at least one under plant or robot");
  if (const YAML::Node groups = root["groups"]; groups && !groups.IsNull()) {
    if (!groups.IsSequence()) throw InputError(source, "groups", "expected a list of {name, members, correlation}");
    std::vector<bool> grouped(u.quantities.size(), false);
    for (std::size_t k = 0; k < groups.size(); ++k) u.groups.push_back(ReadGroup(groups[k], k, u, grouped, source));
  }
  u.sha256 = io::Sha256Hex(text);
  return u;
}

Uncertainty LoadUncertainty(const std::string& path) {
  return ParseUncertainty(yaml::ReadFileText(path, "uncertainty file"), path);
}

Sample DrawSample(const Uncertainty& u, std::uint64_t index, const model::Parameters& plant,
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
    double* target = Field(s, q);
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
      switch (q.distribution) {
        case Distribution::kUniform: v = q.relative ? nominal * (1.0 + q.spread * a) : nominal + q.spread * a; break;
        case Distribution::kNormal: v = q.relative ? nominal * (1.0 + q.spread * z) : nominal + q.spread * z; break;
        case Distribution::kLogNormal: v = nominal * std::exp(q.spread * z); break;
        case Distribution::kRange: v = q.from + 0.5 * (a + 1.0) * (q.to - q.from); break;
        case Distribution::kFixed: v = q.value; break;
      }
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
  return s;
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
