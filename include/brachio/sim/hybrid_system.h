#pragma once
/// @file The smooth ODE of one hybrid mode, as the simulator hands it to CVODES. Internal to
/// sim/, in a header so that tests can call the right-hand side directly (allocation checks).
///
/// State layout (kStateSize = 6): θ1, θ2, θ̇1, θ̇2, actuator work ∫ K v θ̇2 dt, friction loss.
/// Guards (each positive inside the mode, an event when it turns negative):
///   [0, 4)   per joint i, two slots: slipping → s_i q̇_i (velocity reaches zero);
///            stuck → c_i − F_i and c_i + F_i (reaction reaches the friction cone)
///   [4, 6)   θ2 limit: limit − θ2, limit + θ2
///   then per bar b: |p − bar|² − tol² (capture) and −(p − bar)·ṗ (closest approach)

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "brachio/sim/friction.h"
#include "brachio/sim/simulator.h"

namespace brachio::sim::internal {

constexpr int kStateSize = 6;  // θ1, θ2, θ̇1, θ̇2, actuator work, friction loss
constexpr int kJointGuards = 4;  // two per joint
constexpr int kLimitGuards = 2;
constexpr int kGuardsPerBar = 2;  // capture, closest approach

/// Rhs() and Guards() are noexcept and allocation-free.
class HybridSystem final : public OdeSystem {
 public:
  HybridSystem(const model::Parameters& plant, const control::VoltageSource& source,
               const SimulationOptions& options, std::array<bool, 2> relevant)
      : plant_(plant), source_(source), options_(options), relevant_(relevant),
        tolerance_squared_(options.capture_tolerance * options.capture_tolerance) {}

  int Rhs(double t, const double* y, double* ydot) noexcept override {
    ++rhs_evaluations;
    const Eigen::Map<const State> x(y);
    const double v = source_.Voltage(t, x, mode.sign);
    const ModeDynamics d = ConstrainedDynamics(plant_, x, v, mode);
    ydot[0] = y[2];
    ydot[1] = y[3];
    ydot[2] = d.qddot[0];
    ydot[3] = d.qddot[1];
    ydot[4] = plant_.K * v * y[3];
    ydot[5] = plant_.d1 * y[2] * y[2] + plant_.d2 * y[3] * y[3] + d.coulomb[0] * y[2] +
              d.coulomb[1] * y[3];
    return std::isfinite(ydot[2]) && std::isfinite(ydot[3]) && std::isfinite(ydot[4]) ? 0 : 1;
  }

  void Guards(double t, const double* y, double* g) noexcept override {
    ++guard_evaluations;
    const Eigen::Map<const State> x(y);
    const double cone[2] = {plant_.c1, plant_.c2};
    bool any_stuck = mode.stuck[0] || mode.stuck[1];
    ModeDynamics d;
    if (any_stuck) d = ConstrainedDynamics(plant_, x, source_.Voltage(t, x, mode.sign), mode);
    for (int i = 0; i < 2; ++i) {
      double* slot = g + 2 * i;
      if (!relevant_[i]) {
        slot[0] = slot[1] = 1.0;
      } else if (mode.stuck[i]) {
        slot[0] = cone[i] - d.coulomb[i];  // reaction reaches +c_i: breaks away forward
        slot[1] = cone[i] + d.coulomb[i];  // reaction reaches −c_i: breaks away backward
      } else {
        slot[0] = mode.sign[i] * y[2 + i];  // velocity reaches zero
        slot[1] = 1.0;
      }
    }
    double* limit = g + kJointGuards;
    if (options_.theta2_limit > 0.0) {
      limit[0] = options_.theta2_limit - y[1];
      limit[1] = options_.theta2_limit + y[1];
    } else {
      limit[0] = limit[1] = 1.0;
    }
    if (options_.bars.empty()) return;
    const Vector2 p = model::GripperPosition(plant_, x.head<2>());
    const Vector2 pdot = model::GripperVelocity(plant_, x);
    double* bars = g + kJointGuards + kLimitGuards;
    for (std::size_t b = 0; b < options_.bars.size(); ++b) {
      const Vector2 offset = p - options_.bars[b];
      bars[kGuardsPerBar * b] = offset.squaredNorm() - tolerance_squared_;
      bars[kGuardsPerBar * b + 1] = -offset.dot(pdot);
    }
  }

  FrictionMode mode;
  long rhs_evaluations = 0;
  long guard_evaluations = 0;

 private:
  const model::Parameters& plant_;
  const control::VoltageSource& source_;
  const SimulationOptions& options_;
  std::array<bool, 2> relevant_;
  double tolerance_squared_;
};

}  // namespace brachio::sim::internal
