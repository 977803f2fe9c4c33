#include "world/ladder_yaml.h"

#include <fmt/format.h>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "common/yaml_io.h"

namespace brachio::world {

namespace {

constexpr const char* kSpacingForm = "a spacing with its unit (0.6 m) or a list of them ([0.55 m, 0.7 m])";
constexpr const char* kBarsForm = "a list of points {x: X m, y: Y m}";

std::vector<double> ReadSpacings(const YAML::Node& node, const std::string& source, const std::string& field) {
  if (node.IsScalar()) return {ParseQuantity(node.Scalar(), Unit::kMeter, source, field)};
  if (!node.IsSequence() || node.size() == 0 || node.size() + 2 > kMaxBars) {
    throw InputError(source, field, fmt::format("expected {} (1 to {} spacings)", kSpacingForm, kMaxBars - 2));
  }
  std::vector<double> spacings;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string at = fmt::format("{}[{}]", field, i);
    if (!node[i].IsScalar()) throw InputError(source, at, "expected a spacing with its unit (0.6 m)");
    spacings.push_back(ParseQuantity(node[i].Scalar(), Unit::kMeter, source, at));
  }
  return spacings;
}

std::vector<Point> ReadBars(const YAML::Node& node, const std::string& source, const std::string& field) {
  if (!node.IsSequence() || node.size() < 2 || node.size() > kMaxBars) {
    throw InputError(source, field, fmt::format("expected {} (2 to {} bars)", kBarsForm, kMaxBars));
  }
  std::vector<Point> bars;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string at = fmt::format("{}[{}].", field, i);
    if (!node[i].IsMap()) throw InputError(source, at.substr(0, at.size() - 1), "expected a point {x: X m, y: Y m}");
    yaml::RejectUnknownKeys(node[i], {"x", "y"}, source, at);
    bars.push_back({yaml::ReadQuantity(node[i], "x", Unit::kMeter, source, at),
                    yaml::ReadQuantity(node[i], "y", Unit::kMeter, source, at)});
  }
  return bars;
}

}  // namespace

Ladder ReadLadder(const YAML::Node& section, const std::string& source, const std::string& where) {
  if (section["lines"]) {
    throw InputError(source, where + "lines", "handholds along a line (a rope) are not read by this version of brachio");
  }
  const bool spacing = static_cast<bool>(section["spacing"]);
  const bool bars = static_cast<bool>(section["bars"]);
  if (spacing && bars) throw InputError(source, where + "bars", "give either spacing or bars, not both");
  if (!spacing && !bars) {
    throw InputError(source, where + "spacing", fmt::format("missing (expected {}, or bars: {})", kSpacingForm, kBarsForm));
  }
  if (spacing) return Ladder::FromSpacings(ReadSpacings(section["spacing"], source, where + "spacing"));
  return Ladder::FromBars(ReadBars(section["bars"], source, where + "bars"));
}

std::string LadderYaml(const Ladder& ladder, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  const std::vector<double> spacings = ladder.AsSpacings();
  if (spacings.size() == 1) return fmt::format("{}spacing: {}\n", pad, FormatQuantity(spacings.front(), Unit::kMeter));
  if (!spacings.empty()) {
    std::string list;
    for (const double d : spacings) list += (list.empty() ? "" : ", ") + FormatQuantity(d, Unit::kMeter);
    return fmt::format("{}spacing: [{}]  # rung k takes a bar d_k ahead; the start bars are d_0 apart\n", pad, list);
  }
  std::string out = fmt::format("{}bars:  # (x, y) in the order of travel; x ahead, y up, bar 0 at the origin\n", pad);
  for (const Point& p : ladder.bars()) {
    out += fmt::format("{}  - {{x: {}, y: {}}}\n", pad, FormatQuantity(p.x, Unit::kMeter), FormatQuantity(p.y, Unit::kMeter));
  }
  return out;
}

nlohmann::json LadderJson(const Ladder& ladder) {
  if (ladder.regular()) return {{"spacing", ladder.spacing()}};
  nlohmann::json bars = nlohmann::json::array();
  for (const Point& p : ladder.bars()) bars.push_back({{"x", p.x}, {"y", p.y}});
  return {{"bars", bars}};
}

std::string LadderReferenceRows(const std::string& where) {
  std::string rows;
  rows += fmt::format("| `{}spacing` | `m` | {} | one of spacing, bars | a regular ladder (one spacing, unbounded) or "
                      "bars at one height, rung k taking a bar d_k ahead, the start bars d_0 apart |\n",
                      where, kSpacingForm);
  rows += fmt::format("| `{}bars[]` |  | 2 to {} points | one of spacing, bars | the bars in the order of travel, "
                      "bar 0 at the origin, x ahead, y up |\n",
                      where, kMaxBars);
  rows += fmt::format("| `{}bars[].x` | `m` | finite, increasing | required | ahead |\n", where);
  rows += fmt::format("| `{}bars[].y` | `m` | finite | required | up |\n", where);
  rows += fmt::format("| `{}lines` |  | reserved | - | handholds along a line (a rope): not read by this version |\n", where);
  return rows;
}

std::string LadderReferenceNotes(const std::string& key) {
  return fmt::format(
      "**The ladder** (`{0}`): where the bars are, in metres, in one frame: bar 0 at the origin, x ahead (the\n"
      "direction of travel), y up. From the ceiling the robot starts holding bars 0 and 1 (the rear gripper on bar 0,\n"
      "the pivot on bar 1); hanging, it hangs from bar 0 and its swing-up takes bar 1. Rung k (k = 0, 1, ...) pivots\n"
      "on bar k + 1 and takes bar k + 2. Two forms: `spacing: 0.6 m` is a regular ladder, every bar 0.6 m ahead of\n"
      "the last at y = 0, as long as the task needs; a list `spacing: [0.55 m, 0.7 m, 0.6 m]` puts bars at one\n"
      "height, the start bars d_0 apart and rung k's bar d_k ahead of its pivot: (0, 0), (0.55, 0), (1.1, 0),\n"
      "(1.8, 0), (2.4, 0). `bars:` lists the bars as points `{{x: 0.55 m, y: 0.08 m}}` in the order of travel: each\n"
      "ahead of the one before (x increasing), no two within {1} mm, each less than l1 + l2 from the one before.\n"
      "The key `{0}.lines` is reserved for handholds along a line (a rope).\n",
      key, FormatNumber(kMinBarSeparation * 1000.0));
}

}  // namespace brachio::world
