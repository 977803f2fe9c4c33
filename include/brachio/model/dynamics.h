#pragma once
/// @file Dynamics and kinematics of eq. (7): M(q) q̈ + B(q, q̇) + k(q) + D q̇ + C sgn(q̇) = [0, K v_r]ᵀ.
///
/// Free functions of (parameters, state, input). Fixed-size Eigen types; nothing allocates.
/// The state is x = (θ1, θ2, θ̇1, θ̇2) in rad and rad/s; q = (θ1, θ2).
///
///   m11 = m1 lc1² + I1 + m2 (l1² + 2 l1 lc2 cos θ2 + lc2²) + I2
///   m12 = m21 = m2 (lc2² + l1 lc2 cos θ2) + I2
///   m22 = m2 lc2² + I2
///   B   = −m2 l1 lc2 sin θ2 (2 θ̇1 θ̇2 + θ̇2², −θ̇1²)
///   k   = (m1 g lc1 sin θ1 + m2 g (l1 sin θ1 + lc2 sin(θ1+θ2)),  m2 g lc2 sin(θ1+θ2))
///
/// with the optional terms of Parameters (each 0 by default, and then these are the formulas
/// above bit for bit): a centre of mass off its link's axis by e_i (rc_i² = lc_i² + e_i² in
/// place of lc_i², lc2 cos θ2 → lc2 cos θ2 − e2 sin θ2 in m11, m12; lc2 sin θ2 → lc2 sin θ2 +
/// e2 cos θ2 in B; lc_i sin φ → lc_i sin φ + e_i cos φ in k), and the armature Ia added to m22
/// (the rotor turns n θ̇2 relative to its stator: ½ I_m n² θ̇2²; the rotor's smaller terms,
/// I_m n θ̇1 θ̇2 and ½ I_m θ̇1², belong to the links' inertias). The drive's lag Td is a state of
/// the drive, not of eq. (7): sim::HeldVoltagePlant carries it (docs/model.md).
///
/// Coulomb friction enters through an explicit sign vector s ∈ {−1, 0, +1}²: the simulator holds
/// s constant between friction events so that the right-hand side stays smooth, and a stuck
/// joint (s_i = 0) is handled by the constrained dynamics in sim/friction.h.

#include <Eigen/Core>
#include <string>

#include "brachio/model/parameters.h"
#include "brachio/world/ladder.h"

namespace brachio::model {

using Vector2 = Eigen::Vector2d;
using Matrix2 = Eigen::Matrix2d;
/// (θ1, θ2, θ̇1, θ̇2), rad and rad/s.
using State = Eigen::Matrix<double, 4, 1>;

/// A point or offset of the world frame (world/ladder.h: x ahead, y up, m) as a model vector.
inline Vector2 AsVector(const world::Point& p) noexcept { return Vector2(p.x, p.y); }

/// Inertia matrix M(θ2), kg·m². Symmetric positive definite for valid parameters.
Matrix2 MassMatrix(const Parameters& p, double theta2) noexcept;

/// Closed-form inverse of M(θ2); its entries are the n_ij of eq. (5).
Matrix2 InverseMassMatrix(const Parameters& p, double theta2) noexcept;

/// Coriolis and centrifugal vector B(q, q̇), N·m.
Vector2 CoriolisCentrifugal(const Parameters& p, const State& x) noexcept;

/// Gravity vector k(q) = ∂V/∂q, N·m.
Vector2 Gravity(const Parameters& p, const Vector2& q) noexcept;

/// Viscous friction D q̇, N·m.
Vector2 ViscousFriction(const Parameters& p, const Vector2& qdot) noexcept;

/// Coulomb friction C s for a sign vector s (each −1, 0 or +1), N·m.
Vector2 CoulombFriction(const Parameters& p, const Vector2& sign) noexcept;

/// sgn(q̇) componentwise with sgn(0) = 0.
Vector2 VelocitySign(const State& x) noexcept;

/// Generalised force on the joints other than Coulomb friction:
/// h = −B − k − D q̇ + (0, K v_r), N·m.
Vector2 NonCoulombForce(const Parameters& p, const State& x, double voltage) noexcept;

/// Everything eq. (7) needs at one state, from one sine and cosine of θ2 and the sines of θ1
/// and θ1 + θ2: the mass matrix, its inverse, and the passive force −B − k − D q̇ (h without
/// the voltage). The right-hand side and the laws use this instead of the separate functions
/// above (equal to them up to rounding).
struct DynamicsTerms {
  Matrix2 mass;
  Matrix2 inverse_mass;
  Vector2 passive_force;
};
DynamicsTerms Terms(const Parameters& p, const State& x) noexcept;

/// Forward dynamics q̈ = M⁻¹(h − C s) with both joints slipping in the directions s, rad/s².
Vector2 ForwardDynamics(const Parameters& p, const State& x, double voltage,
                        const Vector2& friction_sign) noexcept;

/// Kinetic energy ½ q̇ᵀ M q̇, J.
double KineticEnergy(const Parameters& p, const State& x) noexcept;
/// Potential energy, zero with both links' centres of mass at the pivot height, J.
double PotentialEnergy(const Parameters& p, const Vector2& q) noexcept;
/// Mechanical energy, J.
double MechanicalEnergy(const Parameters& p, const State& x) noexcept;

/// Elbow (joint 2) position relative to the pivot, m.
Vector2 ElbowPosition(const Parameters& p, const Vector2& q) noexcept;
/// Free gripper position relative to the pivot:
/// p = l1 (sin θ1, −cos θ1) + l2 (sin(θ1+θ2), −cos(θ1+θ2)), m.
Vector2 GripperPosition(const Parameters& p, const Vector2& q) noexcept;
/// Jacobian ∂p/∂q of the free gripper position, m/rad.
Matrix2 GripperJacobian(const Parameters& p, const Vector2& q) noexcept;
/// Free gripper velocity, m/s.
Vector2 GripperVelocity(const Parameters& p, const State& x) noexcept;

/// Polar coordinates of the free gripper about the pivot (eq. 3), with l1 = l2 = l:
/// r = l·sqrt(2(1 + cos θ2)) = 2l|cos(θ2/2)|, θ = θ1 + θ2/2 (from the downward vertical).
struct Polar {
  double r = 0.0;          ///< m
  double theta = 0.0;      ///< rad
  double r_dot = 0.0;      ///< m/s
  double theta_dot = 0.0;  ///< rad/s
};
Polar PolarCoordinates(const Parameters& p, const State& x) noexcept;

/// r = 2l|cos(θ2/2)| (eq. 3, l1 = l2 = l), m, and its derivative ∂r/∂θ2 =
/// −l sgn(cos(θ2/2)) sin(θ2/2), m/rad. ṙ = (∂r/∂θ2) θ̇2.
double PolarRadius(const Parameters& p, double theta2) noexcept;
double PolarRadiusSlope(const Parameters& p, double theta2) noexcept;

/// The output of eq. (4), θ = θ1 + θ2/2, rad.
inline double PolarAngle(const State& x) noexcept { return x[0] + 0.5 * x[1]; }
/// Its rate θ̇ = θ̇1 + θ̇2/2, rad/s.
inline double PolarRate(const State& x) noexcept { return x[2] + 0.5 * x[3]; }

/// How strongly the elbow torque drives the output: n12 + n22/2 with n = M⁻¹(θ2), eq. (6),
/// 1/(kg·m²). θ̈ = (drift) + K (n12 + n22/2) v_r, and an elbow impulse J changes θ̇ by
/// (n12 + n22/2) J. Non-zero everywhere for a valid model (Parameters::ControllabilityNumerator).
double PolarControlGain(const Parameters& p, double theta2) noexcept;

/// True when a bar a distance d from the pivot, at its height, is within reach: 0 < d < l1 + l2.
bool Reachable(const Parameters& p, double spacing) noexcept;
/// A bar at `offset` from the pivot (m) is within reach: 0 < |offset| < l1 + l2.
bool Reachable(const Parameters& p, const Vector2& offset) noexcept;
/// Throws InputError(source, field) unless Reachable(p, d): the one message for an unreachable bar.
void RequireReachable(const Parameters& p, double spacing, const std::string& source, const std::string& field);

/// Throws InputError(source, field) unless x is a plausible state: finite, |θ1|, |θ2| ≤ 100 rad,
/// |θ̇1|, |θ̇2| ≤ kMaxSpeed (1000 rad/s).
void RequirePlausibleState(const State& x, const std::string& source, const std::string& field);

/// Small-oscillation frequency of the arm swinging rigidly straight (θ2 locked at 0) about the
/// pivot, sqrt(g (m1 lc1 + m2 (l1 + lc2)) / m11(0)), rad/s: the scale of a ladder's ω.
double StraightArmPendulumFrequency(const Parameters& p) noexcept;

/// The derived quantities `brachio model show` reports, SI units.
struct DerivedQuantities {
  double total_mass = 0.0;           ///< m1 + m2, kg
  double mass_ratio = 0.0;           ///< m1/m2
  double reach = 0.0;                ///< l1 + l2, m
  double m22 = 0.0;                  ///< kg·m² (constant)
  double m11_hanging = 0.0;          ///< m11 at θ2 = 0, kg·m²
  double m12_hanging = 0.0;          ///< m12 at θ2 = 0, kg·m²
  /// The range of det M = m11 m22 − m12² over θ2 (at θ2 = 0 and π/2 for a model without offsets
  /// or armature, else over a 0.1° grid), kg²·m⁴
  double det_min = 0.0, det_max = 0.0;
  double controllability_numerator = 0.0;  ///< m11/2 − m12, constant in θ2 (eq. 6), kg·m²
  double controllability_gain_hanging = 0.0;  ///< n12 + n22/2 at θ2 = 0, 1/(kg·m²)
  /// The pendulum frequency of the whole arm hanging straight: the scale of a ladder's ω
  /// (not the target ω, nor the slow mode of the free double pendulum), rad/s.
  double pendulum_frequency_straight = 0.0;
};
DerivedQuantities Derive(const Parameters& p) noexcept;

/// Rest pose with both hands on bars at the pivot's height and the elbow below them, the free
/// gripper on the bar at horizontal offset `offset` from the pivot (negative: behind, positive:
/// ahead; 0 < |offset| < l1 + l2). With a = acos(|offset|/(2l)): behind, θ1 = −π/2 + a,
/// θ2 = −2a; ahead, the mirror θ1 = π/2 − a, θ2 = 2a (docs/conventions.md).
State TwoBarPose(const Parameters& p, double offset) noexcept;
/// The same for a bar anywhere: the free gripper on the bar at `offset` (x ahead, y up) from the
/// pivot, 0 < |offset| < l1 + l2, the elbow on the lower side of the line between the bars. With
/// θ = atan2(x, −y) the bar's polar angle: ahead (x ≥ 0) θ1 = θ − a, θ2 = 2a; behind θ1 = θ + a,
/// θ2 = −2a, a = acos(|offset|/(2l)) (docs/conventions.md, "The two-bar pose").
State TwoBarPose(const Parameters& p, const Vector2& offset) noexcept;

/// The ladder start: the two-bar pose with the free gripper on the bar `spacing` behind,
/// TwoBarPose(p, −spacing). For d = 0.6 m, l = 0.5 m: θ1 = −0.6435, θ2 = −1.8546 rad.
State LadderStartState(const Parameters& p, double spacing) noexcept;

/// The same robot described from its other hand: when the free gripper takes the bar and the
/// pivot lets go, the old link 2 is the new link 1 (the same model "flipped over", sec. 4.3):
///   θ1' = θ1 + θ2 + π (wrapped to (−π, π]),  θ2' = −θ2,  θ̇1' = θ̇1 + θ̇2,  θ̇2' = −θ̇2.
/// Every point of the arm stays where it is; applying it twice gives the state back.
State SwapArms(const State& x) noexcept;

/// An angle wrapped to (−π, π], rad.
double WrapAngle(double angle) noexcept;

}  // namespace brachio::model
