#pragma once
/// @file What crosses between the runtime controller and a robot, once per control tick.
///
/// The robot has two physical arms, A (index 0) and B (index 1), joined at the elbow; each ends
/// in a gripper. Sensors as on the paper's robot: a rate gyro on arm A (its absolute angular
/// rate, rad/s), an optical encoder on the elbow (counts of φ_B − φ_A, the angle of arm B
/// relative to arm A), and on each gripper an encoder and a closed switch. Whichever arm hangs
/// from the bar is "link 1" of the model: the controller maps sensors to (θ1, θ2) through the
/// pivot's identity (runtime/estimator.h).

#include <cstdint>

namespace brachio::runtime {

/// The elbow encoder's resolution on the paper's robot: 20000 counts per turn, rad per count.
inline constexpr double kElbowEncoderResolution = 2.0 * 3.14159265358979323846 / 20000.0;

struct SensorReading {
  std::uint32_t sequence = 0;
  double robot_time = 0.0;        ///< s, the robot's clock
  double gyro_rate = 0.0;         ///< rad/s, absolute angular rate of arm A (bias and noise included)
  std::int32_t elbow_counts = 0;  ///< encoder counts of φ_B − φ_A
  bool gripper_closed[2] = {false, false};  ///< switches: gripper A, gripper B holds a bar
  std::uint32_t echoed_command = 0;         ///< sequence of the last command the robot applied
  std::uint32_t status = 0;       ///< fault flags (robot side), 0 = healthy
};

struct Command {
  std::uint32_t sequence = 0;
  std::uint32_t echoed_sensor = 0;  ///< sequence of the sensor reading this answers
  double voltage = 0.0;             ///< elbow voltage command v_r, V
  bool gripper_open[2] = {false, false};  ///< true: open (release) gripper A / B
  bool enable = false;              ///< false: e-stop (the robot zeroes its drive)
};

/// What a simulated robot knows of itself, for logs and tests.
struct RobotTruth {
  double q[4] = {0, 0, 0, 0};  ///< θ1, θ2 (rad), θ̇1, θ̇2 (rad/s) in the frame of the arm on the pivot
  int pivot_arm = 0;           ///< the arm whose gripper is the pivot: 0 = A, 1 = B
  double pivot_x = 0.0;        ///< world position of the pivot bar, m (world/ladder.h's frame)
  double pivot_y = 0.0;
};

/// One exchange per tick: apply `command` for one control period, then report the sensors.
/// Returns false when the link failed (no fresh reading this tick); `reading` is then stale.
class RobotInterface {
 public:
  virtual ~RobotInterface() = default;
  virtual bool Exchange(const Command& command, SensorReading& reading) noexcept = 0;
  /// The robot's true state for logs and tests, when the robot is simulated (else false).
  virtual bool Truth(RobotTruth& truth) const noexcept { (void)truth; return false; }
  /// Readings the robot sent that never arrived (a link's count; 0 in process).
  virtual long ReadingsLost() const noexcept { return 0; }
};

}  // namespace brachio::runtime
