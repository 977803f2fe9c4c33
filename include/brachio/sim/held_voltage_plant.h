#pragma once
/// @file The plant under a voltage held over each interval: what a drive does between two
/// commands. The same hybrid ODE and exact stick-slip friction as sim::Simulate (a stuck joint
/// is re-decided at the start of each interval, where the voltage may jump), without bars,
/// limits, samples or events; one integrator kept across intervals, so an interval costs its
/// steps and nothing else. Advance() is noexcept and allocates nothing (the runtime's
/// simulated robot calls it once per control tick).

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

  /// Integrator steps and right-hand sides over all intervals so far.
  long steps() const noexcept;
  long rhs_evaluations() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brachio::sim
