#include "brachio/ident/motion_log.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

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

// Reads one column of a map, `columns.<name>`, through ColumnSpec's description; the empty
// column and the sign's two values are checked here, beside it.
void ReadColumnSpec(const YAML::Node& columns, const char* name, bool required, ColumnSpec& spec,
                    const std::string& source) {
  const std::string where = std::string("columns.") + name;
  const YAML::Node node = columns[name];
  if (!node) {
    if (required) {
      std::string units;
      for (const Unit unit : ColumnUnits(spec.quantity)) units += (units.empty() ? "" : " or ") + std::string(UnitName(unit));
      throw InputError(source, where, fmt::format("missing (expected {{column: <header name>, unit: {}}})", units));
    }
    return;
  }
  if (!node.IsMap()) throw InputError(source, where, "expected a map {column: <header name>, unit: ...}");
  yaml::FieldReader reader(node, source, where + ".");
  ColumnSpec::VisitFields(spec, reader);
  reader.Finish();
  if (spec.column.empty()) throw InputError(source, where + ".column", "empty (expected a column name of the CSV header)");
  spec.ReadUnit(source, where + ".unit");
  if (spec.sign != 1.0 && spec.sign != -1.0) throw InputError(source, where + ".sign", "expected 1 or -1");
  yaml::FieldChecker check(source, where + ".");
  ColumnSpec::VisitFields(spec, check);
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

// The file's rows in SI units, and what its format says about them.
struct RawLog {
  std::vector<Row> rows;
  std::string format;
  InputUnit input_unit = InputUnit::kVolt;
  bool input_held = false;
  bool has_joint1_torque = false;
  bool arms = false;  // the keys are the holding arm (MotionLog::arm)
};

bool IsRunLog(const io::TextTable& table) {
  for (const char* name : runtime::kLogColumns) {
    if (table.Column(name) < 0) return false;
  }
  return true;
}

// The columns' conversions of one stretch of a log: the map's, or a window's.
struct Conversions {
  const ColumnSpec *theta1, *theta2, *theta1_dot, *theta2_dot, *input;
  int arm;
};

// The map's windows that apply to the log at `path` (by file name).
std::vector<const ColumnWindow*> WindowsOf(const ColumnMap& map, const std::string& path) {
  const std::string name = std::filesystem::path(path).filename().string();
  std::vector<const ColumnWindow*> out;
  for (const ColumnWindow& w : map.windows)
    if (w.log.empty() || w.log == name) out.push_back(&w);
  return out;
}

// The rows of a CSV read through a column map: every mapped column must exist (the map's error).
// A row inside one of the map's windows is read with the window's conversions and keyed by its
// arm (its own segments).
RawLog RowsThroughMap(const io::TextTable& table, const ColumnMap& map, const std::string& path) {
  RawLog raw;
  raw.format = "column map " + map.source;
  raw.input_unit = map.input_unit();
  const auto column = [&](const ColumnSpec& s, const char* field) {
    return s.present() ? RequireColumn(table, s.column, map.source, std::string("columns.") + field + ".column", path)
                       : -1;
  };
  const int ct = column(map.time, "time"), c1 = column(map.theta1, "theta1"), c2 = column(map.theta2, "theta2"),
            cd1 = column(map.theta1_dot, "theta1_dot"), cd2 = column(map.theta2_dot, "theta2_dot"),
            cu = column(map.input, "input"), cj = column(map.joint1_torque, "joint1_torque");
  raw.has_joint1_torque = cj >= 0;
  const auto scale = [](const ColumnSpec& s) { return s.present() ? s.scale() : 0.0; };
  const double scales[] = {scale(map.time),       scale(map.theta1), scale(map.theta2),         scale(map.theta1_dot),
                           scale(map.theta2_dot), scale(map.input),  scale(map.joint1_torque)};
  const auto value = [&](std::size_t r, int c, const ColumnSpec& s, int k) {
    return c < 0 ? NAN : s.sign * scales[k] * Cell(table, r, c, path) + s.offset;
  };
  const std::vector<const ColumnWindow*> windows = WindowsOf(map, path);
  const Conversions outside{&map.theta1, &map.theta2, &map.theta1_dot, &map.theta2_dot, &map.input, 0};
  raw.rows.resize(table.rows.size());
  for (std::size_t r = 0; r < raw.rows.size(); ++r) {
    const double t = value(r, ct, map.time, 0);
    Conversions c = outside;
    for (const ColumnWindow* w : windows)
      if (t >= w->from && t <= w->to)
        c = {&w->theta1, &w->theta2, &w->theta1_dot, &w->theta2_dot, &w->input, w->arm == HoldingArm::kB ? 1 : 0};
    raw.rows[r] = {t,
                   value(r, c1, *c.theta1, 1),
                   value(r, c2, *c.theta2, 2),
                   value(r, cd1, *c.theta1_dot, 3),
                   value(r, cd2, *c.theta2_dot, 4),
                   value(r, cu, *c.input, 5),
                   value(r, cj, map.joint1_torque, 6),
                   c.arm};
  }
  raw.arms = !windows.empty();
  return raw;
}

// The rows of a `brachio run` log: the estimates and the voltage command, each row keyed by its
// pivot arm while exactly one gripper is closed (the two-link model holds only then).
RawLog RowsOfRunLog(const io::TextTable& table, const std::string& path) {
  using runtime::LogColumn;
  using runtime::LogColumnName;
  RawLog raw;
  raw.format = "brachio run log";
  raw.input_unit = InputUnit::kVolt;
  raw.input_held = true;
  const auto col = [&](LogColumn c) { return table.Column(LogColumnName(c)); };
  raw.rows.resize(table.rows.size());
  for (std::size_t r = 0; r < raw.rows.size(); ++r) {
    const double a = Cell(table, r, col(LogColumn::kClosedA), path), b = Cell(table, r, col(LogColumn::kClosedB), path);
    const double pivot = Cell(table, r, col(LogColumn::kPivotArm), path);
    // One gripper closed (the two-link model holds): the segment key is the pivot arm.
    const bool one_closed = (a == 1.0) != (b == 1.0) && (a == 0.0 || a == 1.0) && (b == 0.0 || b == 1.0);
    const int key = one_closed && (pivot == 0.0 || pivot == 1.0) ? static_cast<int>(pivot) : -1;
    raw.rows[r] = {Cell(table, r, col(LogColumn::kTime), path),
                   Cell(table, r, col(LogColumn::kTheta1Estimate), path),
                   Cell(table, r, col(LogColumn::kTheta2Estimate), path),
                   Cell(table, r, col(LogColumn::kTheta1RateEstimate), path),
                   Cell(table, r, col(LogColumn::kTheta2RateEstimate), path),
                   Cell(table, r, col(LogColumn::kVoltage), path),
                   NAN,
                   key};
  }
  raw.arms = true;  // the key is the pivot arm (MotionLog::arm; FollowBaseModelsArms)
  return raw;
}

// The rows of a `brachio simulate` trajectory; throws InputError(path, "header") for a CSV that
// is neither a trajectory nor a run log.
RawLog RowsOfTrajectory(const io::TextTable& table, const std::string& path) {
  const char* names[] = {"t", "theta1", "theta2", "theta1_dot", "theta2_dot", "voltage"};
  for (const char* n : names) {
    if (table.Column(n) < 0) {
      throw InputError(path, "header",
                       fmt::format("not a brachio run log or trajectory (no column \"{}\"; expected the columns "
                                   "`brachio run` or `brachio simulate` write, or a column map)",
                                   n));
    }
  }
  RawLog raw;
  raw.format = "brachio trajectory";
  raw.input_unit = InputUnit::kVolt;
  raw.rows.resize(table.rows.size());
  for (std::size_t r = 0; r < raw.rows.size(); ++r) {
    raw.rows[r] = {Cell(table, r, table.Column("t"), path),          Cell(table, r, table.Column("theta1"), path),
                   Cell(table, r, table.Column("theta2"), path),     Cell(table, r, table.Column("theta1_dot"), path),
                   Cell(table, r, table.Column("theta2_dot"), path), Cell(table, r, table.Column("voltage"), path),
                   NAN,                                              0};
  }
  return raw;
}

// Appends the usable rows to `log` (its samples) and returns their segment keys: a row without a
// finite time, with NaN in θ1, θ2 or the input, or not later than the last kept is dropped, each
// reason counted in a note.
std::vector<int> KeepUsableRows(const RawLog& raw, MotionLog& log) {
  std::size_t no_time = 0, no_theta1 = 0, no_theta2 = 0, no_input = 0, not_increasing = 0;
  std::vector<int> keys;
  for (const Row& row : raw.rows) {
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
    if (raw.has_joint1_torque) log.joint1_torque.push_back(row.joint1_torque);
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
  return keys;
}

// Throws InputError(path, "rows") for fewer than kMinSamples samples, and (path, "theta1") when
// θ1 and θ2 both range over less than kMinMotion.
void RequireSamplesAndMotion(const MotionLog& log, const std::string& path) {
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
}

// The log's segments: runs of samples with the same non-negative key, split where a step is
// longer than kGapFactor median steps; runs shorter than kMinSamples are dropped (counted).
// Throws InputError(path, "segments") when none is left.
void Segment(MotionLog& log, const std::vector<int>& keys, const std::string& path) {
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
}

// Throws InputError naming `from_field` or `to_field` when [from, to] is empty, lies outside
// the log, or keeps fewer than kMinSamples samples; otherwise the kept samples [first, last).
std::pair<std::size_t, std::size_t> WindowSamples(const MotionLog& log, double from, double to,
                                                  const std::string& from_field, const std::string& to_field) {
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
  return {first, last};
}

// Reads the map's optional `windows`: each starts from the map's columns and sets the signs and
// offsets it names. Throws InputError(path, "windows[i].<field>") for a bad window, and for two
// windows of one log that overlap.
void ReadWindows(const YAML::Node& root, const std::string& path, ColumnMap& map) {
  const YAML::Node node = root["windows"];
  if (!node) return;
  if (!node.IsSequence()) throw InputError(path, "windows", "expected a list of maps {log, from, to, arm, ...}");
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string where = fmt::format("windows[{}].", i);
    if (!node[i].IsMap()) throw InputError(path, where.substr(0, where.size() - 1), "expected a map {log, from, to, arm, ...}");
    ColumnWindow w;
    w.theta1 = map.theta1;
    w.theta2 = map.theta2;
    w.theta1_dot = map.theta1_dot;
    w.theta2_dot = map.theta2_dot;
    w.input = map.input;
    yaml::ReadFields(node[i], w, path, where);
    yaml::CheckFields(w, path, where);
    if (!(w.to > w.from))
      throw InputError(path, where + "to", fmt::format("{} s is not after the window's start {} s", FormatNumber(w.to), FormatNumber(w.from)));
    const std::pair<const char*, const ColumnSpec*> specs[] = {
        {"theta1", &w.theta1}, {"theta2", &w.theta2}, {"theta1_dot", &w.theta1_dot}, {"theta2_dot", &w.theta2_dot}, {"input", &w.input}};
    for (const auto& [name, spec] : specs) {
      if (spec->sign != 1.0 && spec->sign != -1.0) throw InputError(path, where + name + ".sign", "expected 1 or -1");
      if (!spec->present() && node[i][name])
        throw InputError(path, where + name, fmt::format("the map has no {} column (columns.{}) to read otherwise here", name, name));
    }
    for (std::size_t j = 0; j < map.windows.size(); ++j) {
      const ColumnWindow& o = map.windows[j];
      const bool same_logs = o.log.empty() || w.log.empty() || o.log == w.log;
      if (same_logs && w.from <= o.to && o.from <= w.to)
        throw InputError(path, where + "from", fmt::format("the window {} to {} s overlaps windows[{}] ({} to {} s) of the same log",
                                                           FormatNumber(w.from), FormatNumber(w.to), j, FormatNumber(o.from), FormatNumber(o.to)));
    }
    map.windows.push_back(w);
  }
}

}  // namespace


std::vector<Unit> ColumnUnits(ColumnQuantity quantity) {
  switch (quantity) {
    case ColumnQuantity::kTime: return {Unit::kSecond};
    case ColumnQuantity::kAngle: return {Unit::kRadian};
    case ColumnQuantity::kRate: return {Unit::kRadianPerSecond};
    case ColumnQuantity::kInput: return {Unit::kVolt, Unit::kNewtonMeter};
    case ColumnQuantity::kTorque: return {Unit::kNewtonMeter};
  }
  return {};
}

const char* ColumnUnitDoc(ColumnQuantity quantity) {
  static const auto doc = [](ColumnQuantity q) { return "the column's unit, any spelling of " + UnitExpectation(ColumnUnits(q)); };
  static const std::string docs[] = {doc(ColumnQuantity::kTime), doc(ColumnQuantity::kAngle), doc(ColumnQuantity::kRate),
                                     doc(ColumnQuantity::kInput), doc(ColumnQuantity::kTorque)};
  return docs[static_cast<int>(quantity)].c_str();
}

ColumnMap ReadColumnMap(const std::string& path) {
  const std::string text = yaml::ReadFileText(path, "column map");
  const YAML::Node root = yaml::Parse(text, path);
  if (!root.IsMap()) throw InputError(path, "", "expected a YAML map with keys columns and nan");
  ColumnMap map;
  map.source = path;
  yaml::FieldReader reader(root, path, "");
  reader.Allow("columns");
  ColumnMap::VisitFields(map, reader);
  reader.Finish();
  const YAML::Node columns = yaml::RequireMap(root, "columns", path, "");
  std::vector<std::string> names;
  ColumnMap::VisitColumns(map, [&](const char* name, const ColumnSpec&, bool) { names.emplace_back(name); });
  yaml::RejectUnknownKeys(columns, names, path, "columns.");
  ColumnMap::VisitColumns(map, [&](const char* name, ColumnSpec& spec, bool required) {
    ReadColumnSpec(columns, name, required, spec, path);
  });
  ReadWindows(root, path, map);
  return map;
}

std::string ColumnMapFormatReference() {
  const ColumnMap map;
  yaml::FieldDoc doc;
  ColumnMap::VisitFields(map, doc);
  std::string rows = doc.Rows();
  ColumnMap::VisitColumns(map, [&](const char* name, const ColumnSpec& spec, bool required) {
    yaml::FieldDoc group;
    group.Group((std::string("columns.") + name).c_str(), "", [&] { ColumnSpec::VisitFields(spec, group); },
                /*optional=*/!required);
    rows += group.Rows();
  });
  const ColumnWindow window;
  yaml::FieldDoc windows("windows[].");
  ColumnWindow::VisitFields(window, windows);
  rows += windows.Rows();
  return yaml::ReferenceTable(rows);
}

MotionLog ReadMotionLog(const std::string& path, const ColumnMap* map) {
  MotionLog log;
  log.path = path;
  log.sha256 = io::Sha256Hex(io::ReadRegularFile(path, "motion log"));
  const io::TextTable table = io::ReadCsvText(path);
  const RawLog raw = map ? RowsThroughMap(table, *map, path)
                         : IsRunLog(table) ? RowsOfRunLog(table, path) : RowsOfTrajectory(table, path);
  log.format = raw.format;
  log.input_unit = raw.input_unit;
  log.input_held = raw.input_held;
  const std::vector<int> keys = KeepUsableRows(raw, log);
  if (raw.arms) log.arm = keys;
  RequireSamplesAndMotion(log, path);
  Segment(log, keys, path);
  return log;
}

MotionLog Window(const MotionLog& log, double from, double to, const std::string& from_field, const std::string& to_field) {
  const std::pair<std::size_t, std::size_t> kept = WindowSamples(log, from, to, from_field, to_field);
  const std::size_t first = kept.first, last = kept.second;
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
  if (!log.arm.empty()) out.arm.assign(log.arm.begin() + static_cast<std::ptrdiff_t>(first), log.arm.begin() + static_cast<std::ptrdiff_t>(last));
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

bool HasArmBSegment(const MotionLog& log) {
  for (const auto& segment : log.segments)
    if (SegmentArm(log, segment.first) == 1) return true;
  return false;
}

std::string FollowBaseModelsArms(MotionLog& log, bool base_has_pivot_b) {
  if (log.format != "brachio run log" || !HasArmBSegment(log)) return "";
  if (base_has_pivot_b) {
    return std::string("its swings with arm B on the pivot are modelled as the same robot held by its other arm "
                      "(model::Flipped of the fitted parameters; the base model has a pivot_b)");
  }
  log.arm.clear();
  return std::string("its swings with arm B on the pivot are modelled with the same parameters as arm A's (the base "
                    "model has no pivot_b: a robot symmetric about its elbow)");
}

}  // namespace brachio::ident
