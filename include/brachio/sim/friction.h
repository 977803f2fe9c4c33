#pragma once
/// @file Coulomb friction as a hybrid mode: slip in a fixed direction, or stick.
///
/// Each joint with Coulomb friction is, between events, either slipping with sgn q̇_i = s_i
/// fixed (friction torque c_i s_i, a smooth right-hand side) or stuck (q̇_i = 0, q̈_i = 0, the
/// friction torque F_i is the reaction that holds it, and it stays stuck while |F_i| ≤ c_i:
/// the friction cone). The simulator stops where a slipping joint's velocity reaches zero or a
/// stuck joint's reaction reaches the cone's edge, and picks the next mode with ResolveMode.
///
/// Constrained dynamics, with h = −B − k − D q̇ + (0, K v) and the slipping friction C s:
///   none stuck:    q̈ = M⁻¹ (h − C s)
///   joint j stuck: q̈_j = 0, q̈_i = (h_i − c_i s_i)/M_ii, F_j = h_j − M_ji q̈_i
///   both stuck:    q̈ = 0, F = h

#include <array>

#include "brachio/control/voltage_source.h"
#include "brachio/model/dynamics.h"

namespace brachio::sim {

using model::State;
using model::Vector2;

/// The friction mode of both joints.
struct FrictionMode {
  /// sgn q̇_i as the controller and the friction model see it: −1, 0 or +1. A stuck joint has 0.
  Vector2 sign = Vector2::Zero();
  /// stuck[i]: joint i is held by static friction (q̇_i = 0 exactly).
  std::array<bool, 2> stuck{{false, false}};

  bool operator==(const FrictionMode& o) const noexcept {
    return sign == o.sign && stuck == o.stuck;
  }
};

/// Accelerations and friction torques in a mode.
struct ModeDynamics {
  Vector2 qddot = Vector2::Zero();    ///< rad/s²
  Vector2 coulomb = Vector2::Zero();  ///< Coulomb torque acting against motion (c_i s_i, or the stuck reaction F_i), N·m
};

/// Dynamics of `plant` at x with elbow voltage v in `mode`. noexcept, allocation-free.
ModeDynamics ConstrainedDynamics(const model::Parameters& plant, const State& x, double voltage,
                                 const FrictionMode& mode) noexcept;

/// Which joints need friction modes: those with Coulomb friction in the plant, or whose
/// friction sign the voltage source (a law compensating friction) reads.
std::array<bool, 2> FrictionRelevantJoints(const model::Parameters& plant,
                                           const control::VoltageSource& source) noexcept;

/// The mode a run starts in at state x: the relevant joints that move slip with sgn q̇; those
/// at rest are `undecided` (for ResolveMode to decide). Joints that are not relevant have sign 0.
FrictionMode StartingMode(const State& x, const std::array<bool, 2>& relevant, std::array<bool, 2>& undecided) noexcept;

/// Result of a mode resolution.
struct ModeResolution {
  FrictionMode mode;
  bool consistent = true;  ///< false: no mode satisfied the cone and direction tests; all
                           ///< undecided joints were stuck (a sliding-mode fallback)
};

/// Picks the mode at (t, x) for the joints in `undecided` (whose velocity is zero, or that just
/// broke away); the other joints keep their mode in `current`. A mode is consistent when every
/// stuck joint's reaction lies inside its cone (|F_i| ≤ c_i) and every undecided slipping joint
/// accelerates in its slip direction. Stick is preferred (fewest slipping joints first);
/// `no_stick[i]` excludes sticking for joint i (it just left the cone).
ModeResolution ResolveMode(const model::Parameters& plant, const control::VoltageSource& source,
                           double t, const State& x, const std::array<bool, 2>& relevant,
                           const FrictionMode& current, const std::array<bool, 2>& undecided,
                           const std::array<bool, 2>& no_stick) noexcept;

}  // namespace brachio::sim
