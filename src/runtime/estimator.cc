#include "brachio/runtime/estimator.h"

#include <cmath>

namespace brachio::runtime {

StateEstimator::StateEstimator(const EstimatorOptions& options) : o_(options) {}

void StateEstimator::Reset(const model::State& x, int pivot) noexcept {
  pivot_ = pivot;
  x_ = x;
  phi_a_ = pivot == 0 ? x[0] : x[0] + x[1];
  elbow_ = pivot == 0 ? x[1] : -x[1];
  elbow_rate_ = 0.0;
  previous_rate_ = 0.0;
  have_previous_ = true;
  have_time_ = false;
  since_reading_ = 0.0;
}

void StateEstimator::Compose(double phi_a, double elbow, double rate_a, double elbow_rate) noexcept {
  if (pivot_ == 0) {
    x_ << phi_a, elbow, rate_a, elbow_rate;
  } else {
    x_ << phi_a + elbow, -elbow, rate_a + elbow_rate, -elbow_rate;
  }
}

const model::State& StateEstimator::Update(const SensorReading& r, double theta2_accel) noexcept {
  // The real interval since the last reading, from the robot's stamps.
  double dt = o_.control_period;
  if (have_time_ && r.robot_time > last_time_ && std::isfinite(r.robot_time)) dt = r.robot_time - last_time_;
  if (std::isfinite(r.robot_time)) {
    last_time_ = r.robot_time;
    have_time_ = true;
  }
  last_interval_ = dt;
  since_reading_ = 0.0;
  const double elbow = o_.encoder_resolution * static_cast<double>(r.elbow_counts) - o_.encoder_offset;
  // e = θ2 with arm A as the pivot, −θ2 with arm B.
  const double accel = pivot_ == 0 ? theta2_accel : -theta2_accel;
  if (have_previous_) {
    const double predicted = elbow_ + elbow_rate_ * dt + 0.5 * accel * dt * dt;
    const double predicted_rate = elbow_rate_ + accel * dt;
    const double residual = elbow - predicted;
    elbow_ = predicted + o_.alpha * residual;
    elbow_rate_ = predicted_rate + (o_.beta / dt) * residual;
  } else {
    elbow_ = elbow;
  }
  have_previous_ = true;
  const double rate_a = r.gyro_rate - bias_;
  // Trapezoidal integration over the real interval: when arm A swings as link 2 its rate changes
  // by ~10 rad/s over a swing, and a rectangle rule would be off by (dt/2)·Δrate ≈ 0.01 rad.
  phi_a_ += 0.5 * (rate_a + previous_rate_) * dt;
  previous_rate_ = rate_a;
  if (still_) {
    still_sum_ += r.gyro_rate;
    ++still_count_;
  }
  Compose(phi_a_, elbow, rate_a, elbow_rate_);
  return x_;
}

const model::State& StateEstimator::Predict(double theta2_accel) noexcept {
  since_reading_ += o_.control_period;
  const double s = since_reading_;
  const double accel = pivot_ == 0 ? theta2_accel : -theta2_accel;
  Compose(phi_a_ + previous_rate_ * s, elbow_ + elbow_rate_ * s + 0.5 * accel * s * s, previous_rate_,
          elbow_rate_ + accel * s);
  return x_;
}

void StateEstimator::BeginStill() noexcept {
  still_ = true;
  still_sum_ = 0.0;
  still_count_ = 0;
}

void StateEstimator::Rezero(const model::State& x) noexcept {
  if (still_ && still_count_ > 10) bias_ = still_sum_ / static_cast<double>(still_count_);
  still_ = false;
  phi_a_ = pivot_ == 0 ? x[0] : x[0] + x[1];
  elbow_ = pivot_ == 0 ? x[1] : -x[1];
  elbow_rate_ = 0.0;
  previous_rate_ = 0.0;
  since_reading_ = 0.0;
  x_ = x;
}

}  // namespace brachio::runtime
