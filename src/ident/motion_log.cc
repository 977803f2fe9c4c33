#include "brachio/ident/motion_log.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "brachio/common/error.h"
#include "brachio/io/csv.h"
#include "brachio/io/hash.h"
#include "brachio/io/read_file.h"
#include "brachio/runtime/run_log.h"
#include "common/yaml_io.h"

namespace brachio::ident {
namespace {

constexpr std::size_t kMinSamples = 20;
constexpr double kGapFactor = 5.0;     // a step longer than this many median steps is a gap
constexpr double kMinMotion = 1e-3;    // rad: θ1 and θ2 both moving less than this is no motion

// The units a quantity of a column map may be written in, with their factor to SI.
struct UnitChoice {
  const char* name;
  double scale;
};
const std::vector<UnitChoice> kTimeUnits = {{"s", 1.0}, {"ms", 1e-3}};
const std::vector<UnitChoice> kAngleUnits = {{"rad", 1.0}, {"deg", M_PI / 180.0}};
const std::vector<UnitChoice> kRateUnits = {{"rad/s", 1.0}, {"deg/s", M_PI / 180.0}};
const std::vector<UnitChoice> kInputUnits = {{"V", 1.0}, {"N*m", 1.0}};
const std::vector<UnitChoice> kTorqueUnits = {{"N*m", 1.0}};

std::string UnitList(const std::vector<UnitChoice>& units) {
  std::string out;
  for (const auto& u : units) out += (out.empty() ? "" : " or ") + std::string(u.name);
  return out;
}

// Reads one column of a map. `offset_unit` null: the quantity takes no offset.
ColumnSpec ReadSpec(const YAML::Node& columns, const char* name, bool required, const std::vector<UnitChoice>& units,
                    const Unit* offset_unit, const std::string& source, std::string* unit_name = nullptr) {
  const std::string where = std::string("columns.") + name;
  const YAML::Node node = columns[name];
  ColumnSpec spec;
  if (!node) {
    if (required) {
      throw InputError(source, where, fmt::format("missing (expected {{column: <header name>, unit: {}}})", UnitList(units)));
    }
    return spec;
  }
  if (!node.IsMap()) throw InputError(source, where, "expected a map {column: <header name>, unit: ...}");
  std::vector<std::string> allowed = {"column", "unit", "sign"};
  if (offset_unit) allowed.emplace_back("offset");
  yaml::RejectUnknownKeys(node, allowed, source, where + ".");
  spec.column = yaml::ReadText(node, "column", source, where + ".", true);
  if (spec.column.empty()) throw InputError(source, where + ".column", "empty (expected a column name of the CSV header)");
  const std::string unit = yaml::ReadText(node, "unit", source, where + ".", true);
  std::string spelled = unit;
  if (spelled == "N m" || spelled == "N\xC2\xB7m" || spelled == "Nm") spelled = "N*m";
  const auto u = std::find_if(units.begin(), units.end(), [&](const UnitChoice& c) { return spelled == c.name; });
  if (u == units.end()) {
    throw InputError(source, where + ".unit", fmt::format("'{}' is not a unit of this quantity (expected {})", unit, UnitList(units)));
  }
  spec.scale = u->scale;
  if (unit_name) *unit_name = u->name;
  if (const YAML::Node s = node["sign"]) {
    const double sign = s.IsScalar() ? ParseQuantity(s.Scalar(), Unit::kDimensionless, source, where + ".sign") : 0.0;
    if (sign != 1.0 && sign != -1.0) throw InputError(source, where + ".sign", "expected 1 or -1");
    spec.sign = sign;
  }
  if (offset_unit && node["offset"]) spec.offset = yaml::ReadQuantity(node, "offset", *offset_unit, source, where + ".");
  return spec;
}

// A cell as a number; an empty cell, "nan" or an infinity is NaN (not recorded). Throws
// InputError naming the line and column when the cell is not a number at all.
double Cell(const io::TextTable& table, std::size_t row, int column, const std::string& path) {
  if (column < 0) return NAN;
  const std::string& text = table.rows[row][static_cast<std::size_t>(column)];
  if (text.empty()) return NAN;
  const double value = io::ParseCsvNumber(table, row, static_cast<std::size_t>(column), path);
  return std::isfinite(value) ? value : NAN;
}

int RequireColumn(const io::TextTable& table, const std::string& name, const std::string& path, const std::string& field,
                  const std::string& csv) {
  const int c = table.Column(name);
  if (c < 0) throw InputError(path, field, fmt::format("no column \"{}\" in {}", name, csv));
  return c;
}

// One row of the file before filtering, in SI units and brachio's conventions.
struct Row {
  double t, theta1, theta2, theta1_dot, theta2_dot, input, joint1_torque;
  int key;  // rows with the same non-negative key may share a segment; −1: never in a segment
};

}  // namespace

ColumnMap ReadColumnMap(const std::string& path) {
  const std::string text = yaml::ReadFileText(path, "column map");
  const YAML::Node root = yaml::Parse(text, path);
  if (!root.IsMap()) throw InputError(path, "", "expected a YAML map with keys columns and nan");
  yaml::RejectUnknownKeys(root, {"columns", "nan"}, path, "");
  if (const YAML::Node nan = root["nan"]) {
    if (!nan.IsScalar() || nan.Scalar() != "skip") {
      throw InputError(path, "nan", fmt::format("'{}': expected skip (rows with nan in a required column are dropped)",
                                                nan.IsScalar() ? nan.Scalar() : std::string("a non-scalar")));
    }
  }
  const YAML::Node columns = yaml::RequireMap(root, "columns", path, "");
  yaml::RejectUnknownKeys(columns, {"time", "theta1", "theta2", "theta1_dot", "theta2_dot", "input", "joint1_torque"},
                          path, "columns.");
  ColumnMap map;
  map.source = path;
  const Unit rad = Unit::kRadian, rate = Unit::kRadianPerSecond;
  map.time = ReadSpec(columns, "time", true, kTimeUnits, nullptr, path);
  map.theta1 = ReadSpec(columns, "theta1", true, kAngleUnits, &rad, path);
  map.theta2 = ReadSpec(columns, "theta2", true, kAngleUnits, &rad, path);
  map.theta1_dot = ReadSpec(columns, "theta1_dot", false, kRateUnits, &rate, path);
  map.theta2_dot = ReadSpec(columns, "theta2_dot", false, kRateUnits, &rate, path);
  std::string input_unit;
  map.input = ReadSpec(columns, "input", true, kInputUnits, nullptr, path, &input_unit);
  map.input_unit = input_unit == "V" ? InputUnit::kVolt : InputUnit::kNewtonMetre;
  map.joint1_torque = ReadSpec(columns, "joint1_torque", false, kTorqueUnits, nullptr, path);
  return map;
}

MotionLog ReadMotionLog(const std::string& path, const ColumnMap* map) {
  MotionLog log;
  log.path = path;
  log.sha256 = io::Sha256Hex(io::ReadRegularFile(path, "motion log"));
  const io::TextTable table = io::ReadCsvText(path);

  std::vector<Row> rows(table.rows.size());
  bool has_joint1_torque = false;
  const auto is_run_log = [&] {
    for (const char* name : runtime::kLogColumns) {
      if (table.Column(name) < 0) return false;
    }
    return true;
  };
  if (map) {
    log.format = "column map " + map->source;
    log.input_unit = map->input_unit;
    const auto column = [&](const ColumnSpec& s, const char* field) {
      return s.present() ? RequireColumn(table, s.column, map->source, std::string("columns.") + field + ".column", path)
                         : -1;
    };
    const int ct = column(map->time, "time"), c1 = column(map->theta1, "theta1"), c2 = column(map->theta2, "theta2"),
              cd1 = column(map->theta1_dot, "theta1_dot"), cd2 = column(map->theta2_dot, "theta2_dot"),
              cu = column(map->input, "input"), cj = column(map->joint1_torque, "joint1_torque");
    has_joint1_torque = cj >= 0;
    const auto value = [&](std::size_t r, int c, const ColumnSpec& s) {
      return c < 0 ? NAN : s.sign * s.scale * Cell(table, r, c, path) + s.offset;
    };
    for (std::size_t r = 0; r < rows.size(); ++r) {
      rows[r] = {value(r, ct, map->time),        value(r, c1, map->theta1), value(r, c2, map->theta2),
                 value(r, cd1, map->theta1_dot), value(r, cd2, map->theta2_dot), value(r, cu, map->input),
                 value(r, cj, map->joint1_torque), 0};
    }
  } else if (is_run_log()) {
    using runtime::LogColumn;
    using runtime::LogColumnName;
    log.format = "brachio run log";
    log.input_unit = InputUnit::kVolt;
    log.input_held = true;
    const auto col = [&](LogColumn c) { return table.Column(LogColumnName(c)); };
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const double a = Cell(table, r, col(LogColumn::kClosedA), path), b = Cell(table, r, col(LogColumn::kClosedB), path);
      const double pivot = Cell(table, r, col(LogColumn::kPivotArm), path);
      // One gripper closed (the two-link model holds): the segment key is the pivot arm.
      const bool one_closed = (a == 1.0) != (b == 1.0) && (a == 0.0 || a == 1.0) && (b == 0.0 || b == 1.0);
      const int key = one_closed && (pivot == 0.0 || pivot == 1.0) ? static_cast<int>(pivot) : -1;
      rows[r] = {Cell(table, r, col(LogColumn::kTime), path),
                 Cell(table, r, col(LogColumn::kTheta1Estimate), path),
                 Cell(table, r, col(LogColumn::kTheta2Estimate), path),
                 Cell(table, r, col(LogColumn::kTheta1RateEstimate), path),
                 Cell(table, r, col(LogColumn::kTheta2RateEstimate), path),
                 Cell(table, r, col(LogColumn::kVoltage), path),
                 NAN,
                 key};
    }
  } else {
    const char* names[] = {"t", "theta1", "theta2", "theta1_dot", "theta2_dot", "voltage"};
    for (const char* n : names) {
      if (table.Column(n) < 0) {
        throw InputError(path, "header",
                         fmt::format("not a brachio run log or trajectory (no column \"{}\"; expected the columns "
                                     "`brachio run` or `brachio simulate` write, or a column map)",
                                     n));
      }
    }
    log.format = "brachio trajectory";
    log.input_unit = InputUnit::kVolt;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      rows[r] = {Cell(table, r, table.Column("t"), path),          Cell(table, r, table.Column("theta1"), path),
                 Cell(table, r, table.Column("theta2"), path),     Cell(table, r, table.Column("theta1_dot"), path),
                 Cell(table, r, table.Column("theta2_dot"), path), Cell(table, r, table.Column("voltage"), path),
                 NAN,                                              0};
    }
  }

  // Drop rows without a time, with nan in a required column, or not later than the last kept.
  std::size_t no_time = 0, no_theta1 = 0, no_theta2 = 0, no_input = 0, not_increasing = 0;
  std::vector<int> keys;
  for (const Row& row : rows) {
    if (!std::isfinite(row.t)) {
      ++no_time;
      continue;
    }
    if (std::isnan(row.theta1)) ++no_theta1;
    if (std::isnan(row.theta2)) ++no_theta2;
    if (std::isnan(row.input)) ++no_input;
    if (std::isnan(row.theta1) || std::isnan(row.theta2) || std::isnan(row.input)) continue;
    if (!log.t.empty() && !(row.t > log.t.back())) {
      ++not_increasing;
      continue;
    }
    log.t.push_back(row.t);
    log.theta1.push_back(row.theta1);
    log.theta2.push_back(row.theta2);
    log.theta1_dot.push_back(row.theta1_dot);
    log.theta2_dot.push_back(row.theta2_dot);
    log.input.push_back(row.input);
    if (has_joint1_torque) log.joint1_torque.push_back(row.joint1_torque);
    keys.push_back(row.key);
  }
  const auto note = [&](std::size_t count, const std::string& what) {
    if (count) log.notes.push_back(fmt::format("{} row{} {} dropped", count, count == 1 ? "" : "s", what));
  };
  note(no_time, "without a finite time");
  note(no_theta1, "with nan in theta1");
  note(no_theta2, "with nan in theta2");
  note(no_input, "with nan in the input");
  note(not_increasing, "with a time not after the previous row's");
  if (log.size() < kMinSamples) {
    throw InputError(path, "rows", fmt::format("{} usable sample{} (expected at least {} with a time, theta1, theta2 "
                                               "and the input)",
                                               log.size(), log.size() == 1 ? "" : "s", kMinSamples));
  }
  const auto [min1, max1] = std::minmax_element(log.theta1.begin(), log.theta1.end());
  const auto [min2, max2] = std::minmax_element(log.theta2.begin(), log.theta2.end());
  if (*max1 - *min1 < kMinMotion && *max2 - *min2 < kMinMotion) {
    throw InputError(path, "theta1", fmt::format("no motion: theta1 and theta2 each range over less than {} rad",
                                                 FormatNumber(kMinMotion)));
  }

  // Gaps: a step longer than kGapFactor median steps ends a segment.
  std::vector<double> steps(log.size() - 1);
  for (std::size_t i = 1; i < log.size(); ++i) steps[i - 1] = log.t[i] - log.t[i - 1];
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double median = steps[steps.size() / 2];
  std::size_t gaps = 0;
  std::size_t begin = 0, short_segments = 0;
  for (std::size_t i = 1; i <= log.size(); ++i) {
    const bool gap = i < log.size() && log.t[i] - log.t[i - 1] > kGapFactor * median;
    gaps += gap && keys[i] >= 0 && keys[i] == keys[i - 1];
    if (i < log.size() && !gap && keys[i] == keys[begin]) continue;
    if (keys[begin] >= 0) {
      if (i - begin >= kMinSamples) {
        log.segments.emplace_back(begin, i);
      } else {
        ++short_segments;
      }
    }
    begin = i;
  }
  if (gaps) {
    log.notes.push_back(fmt::format("split at {} gap{} longer than {} times the median step ({} s)", gaps,
                                    gaps == 1 ? "" : "s", FormatNumber(kGapFactor), FormatNumber(median)));
  }
  if (short_segments) {
    log.notes.push_back(fmt::format("{} segment{} shorter than {} samples dropped", short_segments,
                                    short_segments == 1 ? "" : "s", kMinSamples));
  }
  if (log.segments.empty()) {
    throw InputError(path, "segments",
                     fmt::format("no run of at least {} samples in free motion ({})", kMinSamples,
                                 log.format == "brachio run log" ? "exactly one gripper closed, the same pivot arm"
                                                                 : "without a gap"));
  }
  return log;
}

MotionLog Window(const MotionLog& log, double from, double to, const std::string& from_field, const std::string& to_field) {
  if (!(from < to)) {
    throw InputError(log.path, to_field, fmt::format("{} s is not after the window's start {} s", FormatNumber(to), FormatNumber(from)));
  }
  if (log.t.empty() || from > log.t.back()) {
    throw InputError(log.path, from_field, fmt::format("{} s is after the log's end ({} s)", FormatNumber(from),
                                                     FormatNumber(log.t.empty() ? 0.0 : log.t.back())));
  }
  if (to < log.t.front()) {
    throw InputError(log.path, to_field, fmt::format("{} s is before the log's start ({} s)", FormatNumber(to),
                                                   FormatNumber(log.t.front())));
  }
  const std::size_t first = static_cast<std::size_t>(std::lower_bound(log.t.begin(), log.t.end(), from) - log.t.begin());
  const std::size_t last = static_cast<std::size_t>(std::upper_bound(log.t.begin(), log.t.end(), to) - log.t.begin());
  if (last - first < kMinSamples) {
    throw InputError(log.path, to_field, fmt::format("the window {} to {} s keeps {} samples (expected at least {})",
                                                   FormatNumber(from), FormatNumber(to), last - first, kMinSamples));
  }
  MotionLog out;
  out.path = log.path;
  out.sha256 = log.sha256;
  out.format = log.format;
  out.input_unit = log.input_unit;
  out.input_held = log.input_held;
  out.notes = log.notes;
  const auto slice = [&](const std::vector<double>& v) {
    return v.empty() ? v : std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(first),
                                               v.begin() + static_cast<std::ptrdiff_t>(last));
  };
  out.t = slice(log.t);
  out.theta1 = slice(log.theta1);
  out.theta2 = slice(log.theta2);
  out.theta1_dot = slice(log.theta1_dot);
  out.theta2_dot = slice(log.theta2_dot);
  out.input = slice(log.input);
  out.joint1_torque = slice(log.joint1_torque);
  std::size_t short_segments = 0;
  for (const auto& [a, b] : log.segments) {
    const std::size_t lo = std::max(a, first), hi = std::min(b, last);
    if (hi <= lo) continue;
    if (hi - lo < kMinSamples) {
      ++short_segments;
      continue;
    }
    out.segments.emplace_back(lo - first, hi - first);
  }
  out.notes.push_back(fmt::format("window {} to {} s", FormatNumber(from), FormatNumber(to)));
  if (short_segments) {
    out.notes.push_back(fmt::format("{} segment{} cut below {} samples by the window dropped", short_segments,
                                    short_segments == 1 ? "" : "s", kMinSamples));
  }
  if (out.segments.empty()) {
    throw InputError(log.path, from_field, fmt::format("the window {} to {} s holds no free-motion segment of {} samples",
                                                     FormatNumber(from), FormatNumber(to), kMinSamples));
  }
  return out;
}

}  // namespace brachio::ident
