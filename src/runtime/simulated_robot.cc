#include "brachio/runtime/simulated_robot.h"

#include <algorithm>
#include <cmath>

#include "brachio/control/voltage_source.h"
#include "brachio/runtime/protocol.h"
#include "brachio/sim/simulator.h"

namespace brachio::runtime {
SimulatedRobotOptions SimulatedRobotOptionsFor(const config::ControllerConfig& config, const model::RobotModel& plant,
                                               std::uint64_t seed) {
  SimulatedRobotOptions o;
  o.control_period = 1.0 / config.control_rate;
  o.voltage_limit = plant.limits.voltage;
  o.elbow_speed_limit = plant.limits.elbow_speed;
  o.no_load_speed = plant.limits.no_load_speed;
  o.encoder_offset = plant.parameters.o2;
  o.seed = seed;
  return o;
}

namespace {

// The drag acts as extra viscous friction at the pivot.
model::Parameters WithCableDrag(model::Parameters p, double drag) {
  p.d1 += drag;
  return p;
}

}  // namespace

model::Limits SimulatedRobot::DriveLimits() const noexcept {
  model::Limits l;
  l.voltage = o_.voltage_limit;
  l.elbow_speed = o_.elbow_speed_limit;
  l.no_load_speed = o_.no_load_speed;
  return l;
}

namespace {

sim::IntegratorOptions IntegratorFor(const SimulatedRobotOptions& o) {
  sim::IntegratorOptions i;
  i.rtol = i.atol = o.rtol;
  return i;
}

}  // namespace

SimulatedRobot::SimulatedRobot(const model::Parameters& pivot_a, const model::Parameters& pivot_b,
                               std::vector<world::Point> bars, StartPose start, const SimulatedRobotOptions& options)
    : plants_{WithCableDrag(pivot_a, options.cable_drag), WithCableDrag(pivot_b, options.cable_drag)},
      swing_a_(plants_[0], IntegratorFor(options)),
      swing_b_(plants_[1] == plants_[0] ? nullptr
                                        : std::make_unique<sim::HeldVoltagePlant>(plants_[1], IntegratorFor(options))),
      bars_(std::move(bars)), o_(options), rng_(options.seed) {
  gyro_bias_ = o_.gyro_bias;
  if (start == StartPose::kCeiling) {
    pivot_ = 0;
    pivot_bar_ = 1;
    held_[0] = 1;
    held_[1] = 0;
    Settle(0);
  } else {
    pivot_ = 0;
    pivot_bar_ = 0;
    held_[0] = 0;
    held_[1] = -1;
    x_.setZero();
  }
}

model::Vector2 SimulatedRobot::FreeGripperPosition() const noexcept {
  return model::AsVector(bars_[static_cast<std::size_t>(pivot_bar_)]) + model::GripperPosition(Plant(), x_.head<2>());
}

bool SimulatedRobot::Truth(RobotTruth& truth) const noexcept {
  for (int i = 0; i < 4; ++i) truth.q[i] = x_[i];
  truth.pivot_arm = pivot_;
  truth.pivot_x = bars_[static_cast<std::size_t>(pivot_bar_)].x;
  truth.pivot_y = bars_[static_cast<std::size_t>(pivot_bar_)].y;
  truth.grasps = grasps_;
  truth.grasp_speed = last_grasp_speed_;
  return true;
}

void SimulatedRobot::Settle(int free_bar) noexcept {
  // Both grippers on bars: the arm is held at the two-bar pose, elbow below, at rest.
  x_ = model::TwoBarPose(Plant(), model::AsVector(bars_[static_cast<std::size_t>(free_bar)] - bars_[static_cast<std::size_t>(pivot_bar_)]));
}

void SimulatedRobot::Flip() noexcept {
  x_ = model::SwapArms(x_);
  // The drive's lagged torque goes on in the other pivot's plant, with θ2' = −θ2 its sign too.
  const double drive = Swing().drive_voltage();
  pivot_ = 1 - pivot_;
  Swing().SetDrive(-drive);
  pivot_bar_ = held_[pivot_];
}

SensorReading SimulatedRobot::Sense() noexcept {
  SensorReading r;
  r.sequence = ++sequence_;
  r.robot_time = t_;
  // Arm A is link 1 when it pivots; otherwise it is link 2 with angle θ1 + θ2.
  const double rate_a = pivot_ == 0 ? x_[2] : x_[2] + x_[3];
  const double elbow = pivot_ == 0 ? x_[1] : -x_[1];  // φ_B − φ_A
  std::normal_distribution<double> noise(0.0, 1.0);
  gyro_bias_ += o_.gyro_drift * std::sqrt(o_.control_period) * noise(rng_);
  r.gyro_rate = rate_a + gyro_bias_ + o_.gyro_noise * noise(rng_);
  r.elbow_counts = static_cast<std::int32_t>(std::lround((elbow + o_.encoder_offset) / o_.encoder_resolution));
  r.gripper_closed[0] = held_[0] >= 0;
  r.gripper_closed[1] = held_[1] >= 0;
  r.echoed_command = last_command_;
  r.status = fallen_ ? protocol::kStatusFallen : 0u;
  return r;
}

bool SimulatedRobot::Exchange(const Command& command, SensorReading& reading) noexcept {
  last_command_ = command.sequence;
  const double dt = o_.control_period;
  // Grippers: an open command starts a release timer, a close command a closing timer.
  for (int arm = 0; arm < 2; ++arm) {
    if (command.gripper_open[arm]) {
      closed_at_[arm] = -1.0;
      if (held_[arm] >= 0 && release_at_[arm] < 0.0) {
        std::uniform_real_distribution<double> delay(o_.release_delay_min, o_.release_delay_max);
        release_at_[arm] = t_ + delay(rng_);
      }
    } else {
      release_at_[arm] = -1.0;
      if (held_[arm] < 0 && closed_at_[arm] < 0.0) closed_at_[arm] = t_ + o_.close_time;
    }
  }
  // The drive: e-stop, saturation along its torque–speed line, and no torque past the speed
  // limit in the direction of motion; its lagged torque follows the command even while the arm
  // cannot move.
  double v = command.enable && std::isfinite(command.voltage) ? command.voltage : 0.0;
  const double elbow_rate = x_[3];
  const model::Limits drive = DriveLimits();
  v = std::clamp(v, -drive.Available(-1.0, elbow_rate), drive.Available(1.0, elbow_rate));
  const bool free_swing = !fallen_ && held_[pivot_] >= 0 && held_[1 - pivot_] < 0;
  if (free_swing) {
    if (std::abs(elbow_rate) >= o_.elbow_speed_limit && v * elbow_rate > 0.0) v = 0.0;
    model::State x = x_;
    if (Swing().Advance(x, v, dt)) x_ = x;
    else fallen_ = true;  // the plant could not be integrated: report a fault
  } else {
    Swing().AdvanceDrive(v, dt);
  }
  t_ += dt;
  // Releases and closings that complete within this tick.
  for (int arm = 0; arm < 2; ++arm) {
    if (release_at_[arm] >= 0.0 && t_ >= release_at_[arm]) {
      release_at_[arm] = -1.0;
      held_[arm] = -1;
      if (arm == pivot_) {
        if (held_[1 - arm] >= 0) {
          Flip();
        } else {
          fallen_ = true;
        }
      }
    }
    if (closed_at_[arm] >= 0.0 && t_ >= closed_at_[arm]) {
      closed_at_[arm] = -1.0;
      if (arm != pivot_ && held_[arm] < 0 && !fallen_) {
        const model::Vector2 g = FreeGripperPosition();
        int nearest = -1;
        double best = o_.grab_radius;
        for (std::size_t k = 0; k < bars_.size(); ++k) {
          const double d = (g - model::AsVector(bars_[k])).norm();
          if (d <= best && static_cast<int>(k) != pivot_bar_) {
            best = d;
            nearest = static_cast<int>(k);
          }
        }
        if (nearest >= 0) {
          ++grasps_;
          last_grasp_speed_ = model::GripperVelocity(Plant(), x_).norm();  // before the bar stops it
          held_[arm] = nearest;
          Settle(nearest);
        }
      }
    }
  }
  reading = Sense();
  return true;
}

}  // namespace brachio::runtime
