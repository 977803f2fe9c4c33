#pragma once
/// @file The smooth ODE of one hybrid mode and its guards, as the simulator hands them to its
/// integrator (integrator_internal.h). Internal to sim/ (not installed), in a header so that
/// tests and benchmarks can call the right-hand side directly (allocation checks).
///
/// State layout (kStateSize = 6): θ1, θ2, θ̇1, θ̇2, actuator work ∫ K v θ̇2 dt, friction loss.
/// The guards are data: one GuardSlot per guard function, each positive inside the mode and an
/// event when it turns negative (root direction −1 in SUNDIALS's terms; dopri5 finds the same
/// crossings). The slots, in order:
///   per joint i, two slots (kJoint): slipping → s_i q̇_i (velocity reaches zero);
///                                     stuck → c_i − F_i and c_i + F_i (reaction reaches the cone)
///   two slots (kTheta2Limit):         limit − θ2, limit + θ2
///   per bar b, two slots:             kClosestApproach −(p − bar)·ṗ (the distance stops
///                                     decreasing), then kCapture |p − bar|² − tol²
/// The simulator (simulator.cc) handles a fired slot by its kind, in slot order.
///
/// The right-hand side reads the voltage source's feedback-law parameters from a vector the
/// system owns (parameters()); forward sensitivities perturb its entries
/// (integrator_internal.h).

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "brachio/sim/friction.h"
#include "brachio/sim/simulator.h"
#include "integrator_internal.h"

namespace brachio::sim::internal {

constexpr int kStateSize = 6;  // θ1, θ2, θ̇1, θ̇2, actuator work, friction loss

enum class GuardKind { kJoint, kTheta2Limit, kClosestApproach, kCapture };

/// One guard function: what it watches, for which joint (0, 1) or bar, and which of a pair it is
/// (a joint's first or second slot; the θ2 limit's upper (0) or lower (1) side).
struct GuardSlot {
  GuardKind kind = GuardKind::kJoint;
  int index = 0;
  int side = 0;
};

/// The guard table for a run with `bars` bars.
std::vector<GuardSlot> MakeGuardTable(int bars);

/// Rhs() and Guards() are noexcept and allocation-free.
class HybridSystem final : public OdeSystem {
 public:
  HybridSystem(const model::Parameters& plant, const control::VoltageSource& source,
               const SimulationOptions& options, std::array<bool, 2> relevant)
      : plant_(plant), source_(source), options_(options), relevant_(relevant),
        guards_(MakeGuardTable(static_cast<int>(options.bars.size()))),
        tolerance_squared_(options.capture_tolerance * options.capture_tolerance),
        parameters_(source.Parameters()) {}

  /// v_r at (t, y) in the current mode with the system's parameter vector. The last
  /// right-hand side's voltage is remembered: the explicit integrator's last stage is at the
  /// step's end, where the simulator asks again (peak voltage), and a feedback law costs about
  /// half a right-hand side.
  double Voltage(double t, const double* y) const noexcept {
    if (t == memo_t_ && y[0] == memo_y_[0] && y[1] == memo_y_[1] && y[2] == memo_y_[2] && y[3] == memo_y_[3] &&
        mode.sign == memo_sign_ && parameters_.values == memo_parameters_) {
      return memo_v_;
    }
    return source_.VoltageWith(parameters_, t, Eigen::Map<const State>(y), mode.sign);
  }

  int Rhs(double t, const double* y, double* ydot) noexcept override {
    ++rhs_evaluations;
    const Eigen::Map<const State> x(y);
    const double v = source_.VoltageWith(parameters_, t, x, mode.sign);
    memo_t_ = t;
    for (int i = 0; i < 4; ++i) memo_y_[i] = y[i];
    memo_sign_ = mode.sign;
    memo_parameters_ = parameters_.values;
    memo_v_ = v;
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
    ModeDynamics d;  // the stuck joints' reactions, needed only when one is stuck
    if (mode.stuck[0] || mode.stuck[1]) d = ConstrainedDynamics(plant_, x, Voltage(t, y), mode);
    Vector2 p = Vector2::Zero(), pdot = Vector2::Zero();
    if (!options_.bars.empty()) {
      p = model::GripperPosition(plant_, x.head<2>());
      pdot = model::GripperVelocity(plant_, x);
    }
    const double cone[2] = {plant_.c1, plant_.c2};
    for (std::size_t k = 0; k < guards_.size(); ++k) {
      const GuardSlot& s = guards_[k];
      switch (s.kind) {
        case GuardKind::kJoint: {
          const int i = s.index;
          if (!relevant_[i]) {
            g[k] = 1.0;
          } else if (mode.stuck[i]) {
            g[k] = s.side == 0 ? cone[i] - d.coulomb[i]    // reaction reaches +c_i: breaks away forward
                               : cone[i] + d.coulomb[i];   // reaction reaches −c_i: breaks away backward
          } else {
            g[k] = s.side == 0 ? mode.sign[i] * y[2 + i] : 1.0;  // velocity reaches zero
          }
          break;
        }
        case GuardKind::kTheta2Limit:
          g[k] = options_.theta2_limit > 0.0 ? options_.theta2_limit + (s.side == 0 ? -y[1] : y[1]) : 1.0;
          break;
        case GuardKind::kClosestApproach:
          g[k] = -(p - options_.bars[static_cast<std::size_t>(s.index)]).dot(pdot);
          break;
        case GuardKind::kCapture:
          g[k] = (p - options_.bars[static_cast<std::size_t>(s.index)]).squaredNorm() - tolerance_squared_;
          break;
      }
    }
  }

  double* parameters() noexcept override { return parameters_.values.data(); }
  int parameter_count() const noexcept override { return parameters_.size; }

  const std::vector<GuardSlot>& guards() const noexcept { return guards_; }

  FrictionMode mode;
  long rhs_evaluations = 0;
  long guard_evaluations = 0;

 private:
  const model::Parameters& plant_;
  const control::VoltageSource& source_;
  const SimulationOptions& options_;
  std::array<bool, 2> relevant_;
  std::vector<GuardSlot> guards_;
  double tolerance_squared_;
  control::LawParameters parameters_;
  double memo_t_ = std::numeric_limits<double>::quiet_NaN();  // the last right-hand side's (t, x, sign, p) and v
  double memo_y_[4] = {};
  Vector2 memo_sign_ = Vector2::Zero();
  decltype(control::LawParameters::values) memo_parameters_{};
  double memo_v_ = 0.0;
};

}  // namespace brachio::sim::internal
