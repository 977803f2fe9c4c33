#pragma once
/// @file Motion logs for identification: what a robot did (angles, rates, inputs over time),
/// read from `brachio run` logs, `brachio simulate` trajectories, or any CSV through a column map.
///
/// Real logs are irregularly sampled, have gaps, and carry `nan` where a value was not recorded.
/// A MotionLog keeps the samples as they are (times strictly increasing; rows whose time is
/// missing, non-finite or not increasing are dropped and counted in `notes`, and so are rows
/// with NaN in θ1, θ2 or the input); the optional rate columns may hold NaN, and the
/// identification then differentiates the angles instead.
///
/// A column map (YAML, e.g. problems/acromonk-columns.yaml) says which column is what:
///
///     columns:
///       time:     {column: meas_time, unit: s}
///       theta1:   {column: shoulder_meas_pos, unit: rad, sign: 1, offset: 0 rad}
///       theta2:   {column: elbow_meas_pos, unit: rad}
///       theta1_dot: {column: shoulder_meas_vel, unit: rad/s}      # optional
///       theta2_dot: {column: elbow_meas_vel, unit: rad/s}         # optional
///       input:    {column: elbow_meas_tau, unit: N*m}             # or unit: V
///       joint1_torque: {column: ..., unit: N*m}                   # optional
///     nan: skip            # skip: a row with nan in a required column is dropped (counted)
///     windows:             # optional: stretches of a log held by the other arm, or read otherwise
///       - {log: BF_pd_5x.csv, from: 2.4295 s, to: 4.3086 s, arm: B,
///          theta2: {sign: -1}, theta2_dot: {sign: -1}, input: {sign: -1}}
///
/// brachio's angle convention (docs/conventions.md) is θ = sign·(column·unit) + offset.
///
/// A window's rows (from ≤ time ≤ to, in the time column's own values, of the logs named `log`:
/// a file name, or every log read through the map when it has none) are read with the window's
/// signs and offsets in place of the map's for the columns it names (the others as the map says),
/// and are held by the window's `arm`: A (the model's `parameters`), or B (the same robot held
/// by its other arm, modelled as model::Flipped of them). A window's rows form their own
/// segments. Windows of one log may not overlap.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "brachio/common/fields.h"
#include "brachio/common/quantity.h"

namespace brachio::ident {

/// The unit of the elbow input in a log.
enum class InputUnit { kVolt, kNewtonMetre };
inline constexpr ChoiceName<InputUnit> kInputUnitNames[] = {{"V", InputUnit::kVolt}, {"N*m", InputUnit::kNewtonMetre}};
constexpr NameList<InputUnit> Names(InputUnit) noexcept { return kInputUnitNames; }
/// "V", "N*m".
inline const char* InputUnitName(InputUnit unit) noexcept { return NameOf(unit, "N*m"); }

/// What a column of a column map holds: the units it may be written in, and whether it takes an
/// offset (the angles and their rates do).
enum class ColumnQuantity { kTime, kAngle, kRate, kInput, kTorque };

/// The units a kind of column may be written in, by dimension (an input: a voltage or a torque);
/// each takes every spelling of its dimension that quantities take (common/quantity.h).
std::vector<Unit> ColumnUnits(ColumnQuantity quantity);

/// The description of a kind of column's `unit` field: "the column's unit, any spelling of a
/// time: s, ms, us or min" (a static string).
const char* ColumnUnitDoc(ColumnQuantity quantity);

/// One column of a column map: value_SI = sign · scale(unit) · raw + offset.
struct ColumnSpec {
  explicit ColumnSpec(ColumnQuantity what = ColumnQuantity::kTime) : quantity(what) {}

  ColumnQuantity quantity;  ///< what it holds (set by ColumnMap, not read)
  std::string column;   ///< header name in the CSV; empty: the quantity is absent
  std::string unit;     ///< as the file spells it, a unit of one of ColumnUnits(quantity)
  double sign = 1.0;    ///< +1 or −1
  double offset = 0.0;  ///< SI, added after scaling and the sign
  bool present() const noexcept { return !column.empty(); }
  /// `unit` read: its SI unit and the factor to it. Throws InputError(source, field) for a unit
  /// none of ColumnUnits(quantity) takes.
  SpelledUnit ReadUnit(const std::string& source = "", const std::string& field = "unit") const {
    return ParseUnit(unit, ColumnUnits(quantity), source, field);
  }
  /// The unit conversion to SI.
  double scale() const { return ReadUnit().factor; }

  /// The fields of one column, `columns.<name>` in the file. The sign's two values are checked
  /// beside this description (Bounds holds an interval, not a set).
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Text("column", self.column, "header name in the CSV");
    v.Text("unit", self.unit, ColumnUnitDoc(self.quantity));
    VisitConversion(self, v);
  }
  /// The sign and the offset: what a column map's `windows` may set for a stretch of the log.
  template <class Self, class V>
  static void VisitConversion(Self& self, V& v) {
    v.Quantity("sign", self.sign, Unit::kDimensionless, Bounds::Any(), "1 or -1, applied after the unit", true);
    if (self.quantity == ColumnQuantity::kAngle) {
      v.Quantity("offset", self.offset, Unit::kRadian, Bounds::Any(), "added after the unit and the sign", true);
    } else if (self.quantity == ColumnQuantity::kRate) {
      v.Quantity("offset", self.offset, Unit::kRadianPerSecond, Bounds::Any(), "added after the unit and the sign", true);
    }
  }
};

/// The arm holding the bar: A (the model's parameters) or B (model::Flipped of them).
enum class HoldingArm { kA, kB };
inline constexpr ChoiceName<HoldingArm> kHoldingArmNames[] = {{"A", HoldingArm::kA}, {"B", HoldingArm::kB}};
constexpr NameList<HoldingArm> Names(HoldingArm) noexcept { return kHoldingArmNames; }

/// A stretch of a log read with its own arm, signs and offsets (a column map's `windows`).
struct ColumnWindow {
  std::string log;           ///< the file name it applies to; empty: every log
  double from = 0.0, to = 0.0;  ///< s, in the time column's values
  HoldingArm arm = HoldingArm::kA;
  /// The map's columns with this window's signs and offsets (ColumnMap::ReadColumnMap fills them).
  ColumnSpec theta1{ColumnQuantity::kAngle}, theta2{ColumnQuantity::kAngle}, theta1_dot{ColumnQuantity::kRate},
      theta2_dot{ColumnQuantity::kRate}, input{ColumnQuantity::kInput};

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Text("log", self.log, "the file name (no folder) of the logs it applies to; absent: every log read through the map", true);
    v.Quantity("from", self.from, Unit::kSecond, Bounds::Any(), "the window's first time (the time column's value)");
    v.Quantity("to", self.to, Unit::kSecond, Bounds::Any(), "its last time");
    v.Choice("arm", self.arm, kHoldingArmNames,
             "the arm holding the bar: A (the model's parameters) or B (the same robot held by its other arm)", true);
    const auto conversion = [&](const char* name, auto& spec) {
      v.Group(name, "the column's sign and offset in this window (one it leaves out is the map's, not the default below)", [&] { ColumnSpec::VisitConversion(spec, v); }, true);
    };
    conversion("theta1", self.theta1);
    conversion("theta2", self.theta2);
    conversion("theta1_dot", self.theta1_dot);
    conversion("theta2_dot", self.theta2_dot);
    conversion("input", self.input);
  }
};

/// What a row with NaN in a required column does.
enum class NanRows { kSkip };
inline constexpr ChoiceName<NanRows> kNanRowsNames[] = {{"skip", NanRows::kSkip}};
constexpr NameList<NanRows> Names(NanRows) noexcept { return kNanRowsNames; }

struct ColumnMap {
  std::string source;  ///< the map's path, for messages and provenance
  ColumnSpec time{ColumnQuantity::kTime}, theta1{ColumnQuantity::kAngle}, theta2{ColumnQuantity::kAngle},
      theta1_dot{ColumnQuantity::kRate}, theta2_dot{ColumnQuantity::kRate}, input{ColumnQuantity::kInput},
      joint1_torque{ColumnQuantity::kTorque};
  NanRows nan = NanRows::kSkip;
  std::vector<ColumnWindow> windows;  ///< optional, in file order

  /// The elbow input's unit, from the input column's.
  InputUnit input_unit() const { return input.ReadUnit().unit == Unit::kVolt ? InputUnit::kVolt : InputUnit::kNewtonMetre; }

  /// The top-level fields beside `columns`.
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Choice("nan", self.nan, kNanRowsNames, "a row with nan in a required column is dropped (counted)",
             true);
    v.Custom("windows", "a list of maps (windows[] below)",
             "stretches of a log held by the other arm or read with other signs and offsets", true);
  }
  /// The columns under `columns`, each as f(name, spec, required): a map of ColumnSpec's fields,
  /// read beside the field mechanism (its Group has no optional form).
  template <class Self, class F>
  static void VisitColumns(Self& self, F&& f) {
    f("time", self.time, true);
    f("theta1", self.theta1, true);
    f("theta2", self.theta2, true);
    f("theta1_dot", self.theta1_dot, false);
    f("theta2_dot", self.theta2_dot, false);
    f("input", self.input, true);
    f("joint1_torque", self.joint1_torque, false);
  }
};

/// The column map format as a Markdown table, from its descriptions (docs/formats.md).
std::string ColumnMapFormatReference();

/// Reads a column map. Throws InputError(path, field) naming the field.
ColumnMap ReadColumnMap(const std::string& path);

/// A log, in SI units and brachio's conventions.
struct MotionLog {
  std::string path;     ///< as given
  std::string sha256;   ///< of the file's bytes
  std::string format;   ///< "brachio run log", "brachio trajectory", "column map problems/x.yaml"
  std::vector<double> t;            ///< s, strictly increasing
  std::vector<double> theta1;       ///< rad (NaN: not recorded)
  std::vector<double> theta2;       ///< rad
  std::vector<double> theta1_dot;   ///< rad/s; all NaN when the log has no rates
  std::vector<double> theta2_dot;   ///< rad/s
  std::vector<double> input;        ///< elbow input, in input_unit (V or N·m)
  InputUnit input_unit = InputUnit::kVolt;
  /// true: the input is held from each sample to the next (a controller's command, applied for
  /// one tick: run logs); false: it is interpolated linearly between samples (a measurement).
  bool input_held = false;
  std::vector<double> joint1_torque;  ///< N·m; empty when the log has none (a passive joint 1)
  /// Free-motion segments the file itself marks [start, end) as sample indices: for a run log,
  /// the runs of ticks with exactly one gripper closed and the same pivot arm (the two-link model
  /// holds only then); for other formats, the whole log. Always non-empty for a valid log.
  std::vector<std::pair<std::size_t, std::size_t>> segments;
  /// The arm holding the bar at each sample (0: arm A, the model's `parameters`; 1: arm B,
  /// modelled as model::Flipped of them), from a column map's `windows`; empty: arm A
  /// throughout. A segment never spans both arms.
  std::vector<int> arm;
  /// What reading assumed or dropped, one line each ("12 rows with nan in theta1 dropped").
  std::vector<std::string> notes;

  std::size_t size() const noexcept { return t.size(); }
};

/// True when a segment of `log` is held by arm B.
bool HasArmBSegment(const MotionLog& log);

/// A `brachio run` log's segments with arm B on the pivot (its `pivot_arm` column) are modelled
/// as the base model models that pivot: with a `pivot_b`, as model::Flipped of the fitted
/// parameters (one physical robot); without one, with the same parameters as arm A's (the
/// robot symmetric about its elbow the base model describes, as the simulated robot flies it).
/// For the second, the log's arms are cleared; returns a note saying which was assumed, or ""
/// for a log that is not a run log or has no segment held by arm B.
std::string FollowBaseModelsArms(MotionLog& log, bool base_has_pivot_b);

/// The arm holding the bar over the segment that starts at sample `begin` (0: A, 1: B).
inline int SegmentArm(const MotionLog& log, std::size_t begin) noexcept {
  return log.arm.empty() ? 0 : log.arm[begin];
}

/// Reads `path`. With `map` null the format is recognised from the header (a run log or a
/// trajectory); otherwise the map's columns are read. Throws InputError(path, field): missing
/// column, fewer than 20 usable samples, no motion (θ1 and θ2 ranges both below 1 mrad).
MotionLog ReadMotionLog(const std::string& path, const ColumnMap* map);

/// Keeps the samples with from ≤ t ≤ to (segments clipped). Throws InputError(path, "--from"/"--to")
/// when the window lies outside the log or keeps fewer than 20 samples.
/// `from_field` and `to_field` name the window's ends in errors ("--from", "window 1.2:1.5").
MotionLog Window(const MotionLog& log, double from, double to, const std::string& from_field = "--from",
                 const std::string& to_field = "--to");

}  // namespace brachio::ident
