#pragma once
/// @file The robot in simulation: the plant of sim/ behind RobotInterface, one tick at a time.
///
/// World: bars as points (x ahead, y up, m) in the frame of world/ladder.h. The arm whose gripper
/// holds the pivot bar is link 1 of the model; when the pivot releases while the other gripper
/// holds, the roles swap and the plant goes on with the parameters of the arm now on the pivot
/// (model::RobotModel::ForPivot: the same ones for both, the paper's "flipped over" robot of
/// sec. 4.3, unless the model has a pivot_b), with the coordinate map
///   θ1' = θ1 + θ2 + π (wrapped to (−π, π]),  θ2' = −θ2,  θ̇1' = θ̇1 + θ̇2,  θ̇2' = −θ̇2,
/// which keeps every point of the arm where it is (derived: the new link 1 is the old link 2
/// reversed). With both grippers on bars the arm cannot move and is held at the two-bar pose;
/// with one, the plant swings under the voltage held for the tick, integrated by
/// sim::HeldVoltagePlant (the simulator's hybrid ODE and exact friction, one integrator kept
/// across ticks, allocation-free); with none, it has fallen (status fault).
///
/// Actuator: the voltage saturates at the model's limit, less the torque–speed line's share in
/// the direction the elbow turns (model::Limits::Available, when the model has a no-load
/// speed); at the elbow-speed limit the drive gives no more torque in the direction of motion;
/// a drive with a lag (Td > 0) carries its torque from tick to tick (sim::HeldVoltagePlant).
/// Sensors: gyro rate with a constant bias, a random-walk drift and white noise; elbow encoder
/// quantised, reading φ_B − φ_A + its offset; gripper switches. Grippers
/// release a random 0.08–0.1 s after the open command and take a closing time to close, when
/// they grab a bar within the grab radius. An optional cable drag on the pivot joint is a
/// disturbance the controller does not model. Everything random is seeded.

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "brachio/model/dynamics.h"
#include "brachio/runtime/robot_interface.h"
#include "brachio/runtime/start_pose.h"
#include "brachio/sim/held_voltage_plant.h"
#include "brachio/world/ladder.h"

namespace brachio::runtime {

struct SimulatedRobotOptions {
  double control_period = 0.002;     ///< s
  double release_delay_min = 0.08;   ///< s, open command to release (sec. 4.1.1)
  double release_delay_max = 0.10;   ///< s
  double close_time = 0.03;          ///< s, close command to closed
  double grab_radius = 0.03;         ///< m, a closing gripper grabs a bar this near
  double voltage_limit = 10.0;       ///< V, drive saturation
  double elbow_speed_limit = 12.566; ///< rad/s, drive speed limit
  /// rad/s, the torque–speed line's no-load speed (model::Limits::no_load_speed; 0: none)
  double no_load_speed = 0.0;
  /// rad, the elbow encoder's zero: it reads φ_B − φ_A + this (arm A's model's o2: with arm A
  /// on the pivot the encoder reads θ2 + o2, with arm B −θ2' + o2, i.e. θ2' + o2' with o2' = −o2)
  double encoder_offset = 0.0;
  double gyro_bias = 0.005;          ///< rad/s
  double gyro_noise = 0.002;         ///< rad/s, standard deviation per sample
  double gyro_drift = 0.0005;        ///< rad/s per sqrt(s), bias random walk
  double encoder_resolution = kElbowEncoderResolution;  ///< rad per count
  std::uint64_t seed = 1;
  double rtol = 1e-8;                ///< plant integration tolerance per tick
  /// A disturbance the controller's model does not know: drag on the pivot joint, as from the
  /// paper's cable hanging from above (sec. 4.3), torque −cable_drag·θ̇1, N·m·s/rad.
  double cable_drag = 0.0;
};

}  // namespace brachio::runtime

#include "brachio/config/controller_config.h"

namespace brachio::runtime {

/// The options for a config and plant model: the control period from the config, the drive
/// limits from the plant's model, the seed; the sensor and gripper models at their defaults.
SimulatedRobotOptions SimulatedRobotOptionsFor(const config::ControllerConfig& config, const model::RobotModel& plant,
                                               std::uint64_t seed);

class SimulatedRobot final : public RobotInterface {
 public:
  /// `bars`: in the order of travel (TaskBars): from the ceiling the robot holds bars 0 and 1
  /// (the pivot on bar 1), hanging it hangs from bar 0. `pivot_a`, `pivot_b`: the plant's
  /// two-link parameters with arm A, arm B on the pivot (model::RobotModel::ForPivot). Both
  /// plants are built here, so an arm swap allocates nothing; equal parameters share one.
  SimulatedRobot(const model::Parameters& pivot_a, const model::Parameters& pivot_b, std::vector<world::Point> bars,
                 StartPose start, const SimulatedRobotOptions& options);
  /// The same robot for both pivots (the paper's "flipped over" robot).
  SimulatedRobot(const model::Parameters& plant, std::vector<world::Point> bars, StartPose start,
                 const SimulatedRobotOptions& options)
      : SimulatedRobot(plant, plant, std::move(bars), start, options) {}
  /// Both pivots of a robot model (its parameters and its pivot_b).
  SimulatedRobot(const model::RobotModel& plant, std::vector<world::Point> bars, StartPose start,
                 const SimulatedRobotOptions& options)
      : SimulatedRobot(plant.ForPivot(0), plant.ForPivot(1), std::move(bars), start, options) {}

  bool Exchange(const Command& command, SensorReading& reading) noexcept override;
  bool Truth(RobotTruth& truth) const noexcept override;

  int pivot_arm() const noexcept { return pivot_; }
  int pivot_bar() const noexcept { return pivot_bar_; }
  /// The bar gripper `arm` holds, or −1.
  int held_bar(int arm) const noexcept { return held_[arm]; }
  bool fallen() const noexcept { return fallen_; }
  double time() const noexcept { return t_; }
  const model::State& state() const noexcept { return x_; }
  /// World position of the free gripper (the non-pivot arm's end), m.
  model::Vector2 FreeGripperPosition() const noexcept;
  /// Grasps so far: each time a closing gripper took a bar.
  int grasps() const noexcept { return grasps_; }
  /// The free gripper's speed when the last grasp closed on its bar, m/s (0 before any).
  double last_grasp_speed() const noexcept { return last_grasp_speed_; }

 private:
  void Settle(int free_bar) noexcept;
  void Flip() noexcept;
  SensorReading Sense() noexcept;
  /// The drive's limits from the options (model::Limits::Available applies its torque–speed line).
  model::Limits DriveLimits() const noexcept;
  // The parameters and the plant of the arm on the pivot.
  const model::Parameters& Plant() const noexcept { return plants_[pivot_]; }
  sim::HeldVoltagePlant& Swing() noexcept { return pivot_ == 1 && swing_b_ ? *swing_b_ : swing_a_; }

  model::Parameters plants_[2];  ///< with arm A, arm B on the pivot
  sim::HeldVoltagePlant swing_a_;  ///< the plant between commands with arm A on the pivot (after plants_: built from it)
  std::unique_ptr<sim::HeldVoltagePlant> swing_b_;  ///< with arm B on it; empty when both pivots are the same
  std::vector<world::Point> bars_;
  SimulatedRobotOptions o_;
  model::State x_ = model::State::Zero();
  int pivot_ = 0;        // arm whose gripper is the pivot
  int pivot_bar_ = 0;
  int held_[2] = {-1, -1};
  double release_at_[2] = {-1.0, -1.0};
  double closed_at_[2] = {-1.0, -1.0};
  bool fallen_ = false;
  int grasps_ = 0;
  double last_grasp_speed_ = 0.0;
  double t_ = 0.0;
  double gyro_bias_ = 0.0;
  std::uint32_t sequence_ = 0;
  std::uint32_t last_command_ = 0;
  std::mt19937_64 rng_;
};

}  // namespace brachio::runtime
