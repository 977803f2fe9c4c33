#pragma once
/// @file The run log's columns: one CSV row per control tick, described once, in kLogTable.
///
/// The controller's side first (time, phase, event, command, the sensors as read, whether the
/// reading was fresh, the estimate, the estimated gripper distance, the pivot and target bars),
/// then the simulated robot's truth (empty cells when the robot is real). Units: s, V, rad,
/// rad/s, m; gripper and freshness flags 0/1; the arm indices 0 = A, 1 = B; a bar as its x and y
/// in the world frame (world/ladder.h: bar 0 at the origin, y up). Logs written before the y
/// columns read as bars at y = 0; the oldest, before the pivot columns, have none of them
/// (viz::LoadScene draws both). A number is written as fmt's "{}" (the shortest text
/// that reads back to the same double); a value that is not finite (a NaN reading) is an empty
/// cell, never "nan". README.md, "The runtime controller" (its paragraph "The per-tick log"),
/// describes the log for its readers.
///
/// kLogTable is the one list of the columns: each entry is a column's name and the value of a
/// tick (TickRecord) its cell holds. The header (LogHeader), every row (AppendLogRow) and the
/// names readers look up (kLogColumns, LogColumnName) come from it; LogColumn names its entries,
/// in the same order (checked at compile time).

#include <array>
#include <cstddef>
#include <string>

#include "brachio/runtime/robot_interface.h"
#include "brachio/runtime/supervisor.h"

namespace brachio::runtime {

enum class LogColumn : int {
  kTime, kPhase, kEvent, kVoltage, kOpenA, kOpenB, kGyroRate, kElbowCounts, kClosedA, kClosedB, kFresh,
  kTheta1Estimate, kTheta2Estimate, kTheta1RateEstimate, kTheta2RateEstimate, kGripperDistance,
  kPivotArm, kPivotX, kPivotY, kTargetX, kTargetY,
  kTheta1True, kTheta2True, kTheta1RateTrue, kTheta2RateTrue, kPivotArmTrue, kPivotXTrue, kPivotYTrue,
  kCount,
};

inline constexpr std::size_t kLogColumnCount = static_cast<std::size_t>(LogColumn::kCount);

/// What one tick logs: the controller's side of the tick (the reading it stepped on, the
/// command it sent, its report) and the robot's truth when the robot is simulated.
struct TickRecord {
  double t;                      ///< s of task time
  const StepReport& report;
  const Command& command;
  const SensorReading& reading;
  bool fresh;                    ///< the reading arrived this tick (else the step ran on the prediction)
  const RobotTruth* truth;       ///< the simulated robot's truth; nullptr for a real robot (empty cells)
};

/// The value of one cell: a number (empty when not finite), an integer, a text, or nothing.
struct LogCell {
  enum class Kind { kEmpty, kNumber, kInteger, kText };
  Kind kind = Kind::kEmpty;
  double number = 0.0;
  long long integer = 0;
  const char* text = "";

  static constexpr LogCell Number(double v) noexcept { return {Kind::kNumber, v, 0, ""}; }
  static constexpr LogCell Integer(long long v) noexcept { return {Kind::kInteger, 0.0, v, ""}; }
  static constexpr LogCell Flag(bool v) noexcept { return Integer(v ? 1 : 0); }
  static constexpr LogCell Text(const char* v) noexcept { return {Kind::kText, 0.0, 0, v}; }
};

/// A column of the log: its LogColumn, its name in the header, and its cell from a tick.
struct LogColumnSpec {
  LogColumn column;
  const char* name;
  LogCell (*cell)(const TickRecord& tick);
};

namespace log_cells {
/// Element I of the estimate (θ1, θ2, θ̇1, θ̇2).
template <int I>
LogCell Estimate(const TickRecord& k) { return LogCell::Number(k.report.estimate[I]); }
/// Element I of the simulated robot's true state; empty for a real robot.
template <int I>
LogCell TrueState(const TickRecord& k) { return k.truth ? LogCell::Number(k.truth->q[I]) : LogCell{}; }
}  // namespace log_cells

/// The columns, in the order of the header and of every row. Adding a column: a line here and
/// its name in LogColumn.
inline constexpr std::array<LogColumnSpec, kLogColumnCount> kLogTable = {{
    {LogColumn::kTime, "t", [](const TickRecord& k) { return LogCell::Number(k.t); }},
    {LogColumn::kPhase, "phase", [](const TickRecord& k) { return LogCell::Text(PhaseName(k.report.phase)); }},
    {LogColumn::kEvent, "event", [](const TickRecord& k) { return LogCell::Text(TaskEventName(k.report.event)); }},
    {LogColumn::kVoltage, "voltage", [](const TickRecord& k) { return LogCell::Number(k.command.voltage); }},
    {LogColumn::kOpenA, "open_a", [](const TickRecord& k) { return LogCell::Flag(k.command.gripper_open[0]); }},
    {LogColumn::kOpenB, "open_b", [](const TickRecord& k) { return LogCell::Flag(k.command.gripper_open[1]); }},
    {LogColumn::kGyroRate, "gyro_rate", [](const TickRecord& k) { return LogCell::Number(k.reading.gyro_rate); }},
    {LogColumn::kElbowCounts, "elbow_counts", [](const TickRecord& k) { return LogCell::Integer(k.reading.elbow_counts); }},
    {LogColumn::kClosedA, "closed_a", [](const TickRecord& k) { return LogCell::Flag(k.reading.gripper_closed[0]); }},
    {LogColumn::kClosedB, "closed_b", [](const TickRecord& k) { return LogCell::Flag(k.reading.gripper_closed[1]); }},
    {LogColumn::kFresh, "fresh", [](const TickRecord& k) { return LogCell::Flag(k.fresh); }},
    {LogColumn::kTheta1Estimate, "theta1_est", log_cells::Estimate<0>},
    {LogColumn::kTheta2Estimate, "theta2_est", log_cells::Estimate<1>},
    {LogColumn::kTheta1RateEstimate, "theta1_dot_est", log_cells::Estimate<2>},
    {LogColumn::kTheta2RateEstimate, "theta2_dot_est", log_cells::Estimate<3>},
    {LogColumn::kGripperDistance, "gripper_distance",
     [](const TickRecord& k) { return LogCell::Number(k.report.gripper_distance); }},
    {LogColumn::kPivotArm, "pivot_arm", [](const TickRecord& k) { return LogCell::Integer(k.report.pivot_arm); }},
    {LogColumn::kPivotX, "pivot_x", [](const TickRecord& k) { return LogCell::Number(k.report.pivot_x); }},
    {LogColumn::kPivotY, "pivot_y", [](const TickRecord& k) { return LogCell::Number(k.report.pivot_y); }},
    {LogColumn::kTargetX, "target_x", [](const TickRecord& k) { return LogCell::Number(k.report.target_x); }},
    {LogColumn::kTargetY, "target_y", [](const TickRecord& k) { return LogCell::Number(k.report.target_y); }},
    {LogColumn::kTheta1True, "theta1_true", log_cells::TrueState<0>},
    {LogColumn::kTheta2True, "theta2_true", log_cells::TrueState<1>},
    {LogColumn::kTheta1RateTrue, "theta1_dot_true", log_cells::TrueState<2>},
    {LogColumn::kTheta2RateTrue, "theta2_dot_true", log_cells::TrueState<3>},
    {LogColumn::kPivotArmTrue, "pivot_arm_true",
     [](const TickRecord& k) { return k.truth ? LogCell::Integer(k.truth->pivot_arm) : LogCell{}; }},
    {LogColumn::kPivotXTrue, "pivot_x_true",
     [](const TickRecord& k) { return k.truth ? LogCell::Number(k.truth->pivot_x) : LogCell{}; }},
    {LogColumn::kPivotYTrue, "pivot_y_true",
     [](const TickRecord& k) { return k.truth ? LogCell::Number(k.truth->pivot_y) : LogCell{}; }},
}};

namespace log_cells {
/// True when kLogTable lists every LogColumn once, in order, each with a name and a cell.
constexpr bool TableInColumnOrder() {
  for (std::size_t i = 0; i < kLogTable.size(); ++i) {
    const LogColumnSpec& spec = kLogTable[i];
    if (static_cast<std::size_t>(spec.column) != i || spec.name == nullptr || spec.cell == nullptr) return false;
  }
  return true;
}
}  // namespace log_cells
static_assert(log_cells::TableInColumnOrder(), "kLogTable lists the columns in LogColumn's order");

/// The column names, in order.
inline constexpr std::array<const char*, kLogColumnCount> kLogColumns = [] {
  std::array<const char*, kLogColumnCount> names{};
  for (std::size_t i = 0; i < kLogColumnCount; ++i) names[i] = kLogTable[i].name;
  return names;
}();

/// The name of a column in the log's header.
constexpr const char* LogColumnName(LogColumn column) { return kLogColumns[static_cast<std::size_t>(column)]; }

/// The header line, without the newline.
inline std::string LogHeader() {
  std::string out;
  for (const char* name : kLogColumns) out += (out.empty() ? "" : ",") + std::string(name);
  return out;
}

/// Appends the tick's row to `row`: its cells in kLogTable's order, comma-separated, and a
/// newline. Allocates nothing while `row`'s capacity has room for the row.
void AppendLogRow(const TickRecord& tick, std::string& row);

}  // namespace brachio::runtime
