#pragma once
/// @file The plant under a voltage held over each interval: what a drive does between two
/// commands. The same hybrid ODE and exact stick-slip friction as sim::Simulate (a stuck joint
/// is re-decided at the start of each interval, where the voltage may jump), without bars,
/// limits, samples or events; one integrator kept across intervals, so an interval costs its
/// steps and nothing else. Advance() is noexcept and allocates nothing (the runtime's
/// simulated robot calls it once per control tick).
///
/// The drive's lag (Parameters::Td > 0) is a state the plant carries across intervals: the
/// elbow torque τ, kept as the effective voltage u = τ/K. Over an interval with v held,
/// u(t) = v + (u0 − v) e^{−t/Td} exactly, and the hybrid ODE is driven by u(t); the value at
/// the interval's end is the next interval's u0. With Td = 0 the torque is K v at once and
/// every number is the lag-free plant's, bit for bit.

#include <memory>

#include "brachio/model/dynamics.h"
#include "brachio/sim/integrator_options.h"

namespace brachio::sim {

class HeldVoltagePlant {
 public:
  /// Throws std::runtime_error if the integrator cannot be set up.
  HeldVoltagePlant(const model::Parameters& plant, const IntegratorOptions& integrator);
  ~HeldVoltagePlant();
  HeldVoltagePlant(const HeldVoltagePlant&) = delete;
  HeldVoltagePlant& operator=(const HeldVoltagePlant&) = delete;

  /// Advances x by dt > 0 s with `volts` held. False if the integration failed (the integrator
  /// refused to restart, or a step failed: a non-finite state, tolerances it cannot meet) or the
  /// friction modes chattered; x is then the last state reached. Never throws.
  bool Advance(model::State& x, double volts, double dt) noexcept;

  /// The arm does not move (held at both ends, or fallen): only the drive's torque follows `volts`
  /// over dt s. Never throws, allocates nothing.
  void AdvanceDrive(double volts, double dt) noexcept;
  /// Sets the drive's carried torque to K·u (u in volts): 0 for a drive at rest, −u when the
  /// arms swap roles (the elbow angle, and with it the torque's sign, is reversed).
  void SetDrive(double u) noexcept;
  /// The drive's torque as an effective voltage u = τ/K, V (with Td = 0: the last held voltage).
  double drive_voltage() const noexcept;

  /// Integrator steps and right-hand sides over all intervals so far.
  long steps() const noexcept;
  long rhs_evaluations() const noexcept;

 private:
  struct Impl;
  // One interval with the source set: the hybrid ODE and its friction events.
  static bool Integrate(Impl& s, model::State& x, double dt) noexcept;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brachio::sim
