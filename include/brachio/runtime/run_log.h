#pragma once
/// @file The run log's columns: one CSV row per control tick (README "The run log").
///
/// The controller's side first (time, phase, event, command, the sensors as read, whether the
/// reading was fresh, the estimate, the estimated gripper distance, the pivot and target bars),
/// then the simulated robot's truth (empty cells when the robot is real). Units: s, V, rad,
/// rad/s, m; gripper and freshness flags 0/1; the arm indices 0 = A, 1 = B.

#include <array>
#include <string>

namespace brachio::runtime {

enum class LogColumn : int {
  kTime, kPhase, kEvent, kVoltage, kOpenA, kOpenB, kGyroRate, kElbowCounts, kClosedA, kClosedB, kFresh,
  kTheta1Estimate, kTheta2Estimate, kTheta1RateEstimate, kTheta2RateEstimate, kGripperDistance,
  kPivotArm, kPivotX, kTargetX,
  kTheta1True, kTheta2True, kTheta1RateTrue, kTheta2RateTrue, kPivotArmTrue, kPivotXTrue,
  kCount,
};

/// The column names, in order.
inline constexpr std::array<const char*, static_cast<std::size_t>(LogColumn::kCount)> kLogColumns = {
    "t", "phase", "event", "voltage", "open_a", "open_b", "gyro_rate", "elbow_counts", "closed_a", "closed_b", "fresh",
    "theta1_est", "theta2_est", "theta1_dot_est", "theta2_dot_est", "gripper_distance",
    "pivot_arm", "pivot_x", "target_x",
    "theta1_true", "theta2_true", "theta1_dot_true", "theta2_dot_true", "pivot_arm_true", "pivot_x_true",
};

/// The name of a column in the log's header.
constexpr const char* LogColumnName(LogColumn column) { return kLogColumns[static_cast<std::size_t>(column)]; }

/// The header line, without the newline.
inline std::string LogHeader() {
  std::string out;
  for (const char* name : kLogColumns) out += (out.empty() ? "" : ",") + std::string(name);
  return out;
}

}  // namespace brachio::runtime
