#pragma once
/// @file The controller's state estimate from the robot's sensors, in the robot's time.
///
/// φ_A, the absolute angle of arm A, is the trapezoidal integral of the gyro rate less its
/// estimated bias, over the real interval between two readings: their robot_time stamps, not an
/// assumed control period. e = φ_B − φ_A comes from the elbow encoder, less its known offset.
/// With arm A as the pivot, θ1 = φ_A and θ2 = e; with arm B as the pivot, θ1 = φ_A + e and
/// θ2 = −e (the flipped model).
/// Rates: φ̇_A is the gyro less the bias, ė an α-β tracker of the encoder angle driven by the
/// model's predicted acceleration (a plain low-pass would lag: with arm B as the pivot that lag
/// enters θ̇1 too). Whenever both hands hold bars the geometry fixes the pose, so the integral is
/// re-zeroed there and the bias re-estimated from the gyro's mean while the arm is still: this
/// removes the drift.
///
/// A tick without a reading predicts: the estimate is the last reading's, moved on by its rates
/// (and the predicted elbow acceleration) over the time since that reading. Predictions never
/// accumulate into the integral: when readings come back, the next one is integrated from the
/// last reading over the interval their stamps give, so a lost reading costs no gyro angle.
/// Update() and Predict() are noexcept and allocation-free.

#include "brachio/model/dynamics.h"
#include "brachio/runtime/robot_interface.h"

namespace brachio::runtime {

struct EstimatorOptions {
  double control_period = 0.002;       ///< s
  double encoder_resolution = kElbowEncoderResolution;  ///< rad per count
  /// rad, the elbow encoder's zero as the controller's model knows it (arm A's o2): it reads
  /// φ_B − φ_A + this, and the estimator subtracts it
  double encoder_offset = 0.0;
  double alpha = 0.4;                  ///< α-β tracker gains (Benedict–Bordner: β = α²/(2 − α))
  double beta = 0.1;
};

class StateEstimator {
 public:
  explicit StateEstimator(const EstimatorOptions& options = {});

  /// Starts from a known pose (rest) with arm `pivot` as link 1.
  void Reset(const model::State& x, int pivot) noexcept;
  /// Folds in one reading; returns the estimate (θ1, θ2, θ̇1, θ̇2) for the current pivot. The
  /// interval since the last reading is their robot_time difference (the control period for the
  /// first reading, or when the stamps do not advance). `theta2_accel` is the elbow acceleration
  /// the controller's model predicts (rad/s²; 0 if unknown): the encoder rate is tracked by an
  /// α-β filter whose prediction carries it, so the rate does not lag a swing's accelerations.
  const model::State& Update(const SensorReading& reading, double theta2_accel = 0.0) noexcept;
  /// A tick without a reading (lost, late or rejected): the last reading's state moved on by its
  /// rates over the time since it (one more control period per call).
  const model::State& Predict(double theta2_accel = 0.0) noexcept;
  /// The pivot changed (the arms swapped roles); the estimate follows.
  void SetPivot(int pivot) noexcept { pivot_ = pivot; }
  /// Re-zero at a pose known from the geometry (both hands on bars), averaging the gyro bias
  /// over the readings since BeginStill().
  void BeginStill() noexcept;
  void Rezero(const model::State& x) noexcept;

  const model::State& estimate() const noexcept { return x_; }
  double bias() const noexcept { return bias_; }
  int pivot() const noexcept { return pivot_; }
  /// The interval the last Update integrated over, s (the readings' stamps).
  double last_interval() const noexcept { return last_interval_; }
  /// Time since the last reading, s (0 right after one).
  double since_reading() const noexcept { return since_reading_; }

 private:
  void Compose(double phi_a, double elbow, double rate_a, double elbow_rate) noexcept;

  EstimatorOptions o_;
  model::State x_ = model::State::Zero();
  int pivot_ = 0;
  // The state at the last reading: the integral, the tracked elbow and the rates.
  double phi_a_ = 0.0;
  double bias_ = 0.0;
  double elbow_ = 0.0;       // tracked e
  double elbow_rate_ = 0.0;  // tracked ė
  double previous_rate_ = 0.0;  // last bias-corrected gyro rate
  bool have_previous_ = false;
  double last_time_ = 0.0;   // robot_time of the last reading
  bool have_time_ = false;
  double last_interval_ = 0.0;
  double since_reading_ = 0.0;
  double still_sum_ = 0.0;
  long still_count_ = 0;
  bool still_ = false;
};

}  // namespace brachio::runtime
