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
///
/// brachio's angle convention (docs/conventions.md) is θ = sign·(column·unit) + offset.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "brachio/common/enum_names.h"

namespace brachio::ident {

/// The unit of the elbow input in a log.
enum class InputUnit { kVolt, kNewtonMetre };
inline constexpr ChoiceName<InputUnit> kInputUnitNames[] = {{"V", InputUnit::kVolt}, {"N*m", InputUnit::kNewtonMetre}};
constexpr NameList<InputUnit> Names(InputUnit) noexcept { return kInputUnitNames; }
/// "V", "N*m".
inline const char* InputUnitName(InputUnit unit) noexcept { return NameOf(unit, "N*m"); }

/// One column of a column map: value_SI = sign · scale(unit) · raw + offset.
struct ColumnSpec {
  std::string column;   ///< header name in the CSV; empty: the quantity is absent
  double scale = 1.0;   ///< unit conversion to SI (deg → rad: π/180)
  double sign = 1.0;    ///< +1 or −1
  double offset = 0.0;  ///< SI, added after scaling and the sign
  bool present() const noexcept { return !column.empty(); }
};

struct ColumnMap {
  std::string source;  ///< the map's path, for messages and provenance
  ColumnSpec time, theta1, theta2, theta1_dot, theta2_dot, input, joint1_torque;
  InputUnit input_unit = InputUnit::kVolt;
};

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
  /// What reading assumed or dropped, one line each ("12 rows with nan in theta1 dropped").
  std::vector<std::string> notes;

  std::size_t size() const noexcept { return t.size(); }
};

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
