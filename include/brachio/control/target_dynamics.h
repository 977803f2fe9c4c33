#pragma once
/// @file The "target dynamics" control laws: ladder (eq. 8) and swing-up (eqs. 9–10).
///
/// Input/output linearisation of the output θ = θ1 + θ2/2 (eq. 4). Along the model
/// M q̈ = h(x) − C s + (0, K v)ᵀ with h = −B − k − D q̇, the output's acceleration is
///
///     θ̈ = a M⁻¹ (h − C s) + K (n12 + n22/2) v,      a = (1, 1/2),
///
/// so the voltage that makes θ̈ equal a target θ̈* is
///
///     v = (θ̈* − a M⁻¹ (h − C s)) / (K (n12 + n22/2)).                                 (8)
///
/// Expanding a M⁻¹ gives the paper's form of eq. (8). The printed eq. (5) also carries a term
/// −(D_q h) q̇; since h is linear in q its time derivative of D_q h is zero and the term drops
/// out, as the second line of eq. (5) shows. The law is evaluated with the **controller's
/// model**, which may differ from the plant's.
///
/// Targets:
///  - ladder:   θ̈* = −ω² (θ − θc)                                                    (2)
///    θc = 0 for bars at the pivot's height; a bar at another height, or a start pose that is not
///    the target's mirror, swings θ from the start's angle θs to the bar's θt about the centre
///    θc = (θs + θt)/2 (docs/conventions.md, "Bars at other heights").
///  - swing-up: θ̈* = −ω² θ − K_e (Ē − Ē*) θ̇,  Ē = ½θ̇² + ½ω²θ²                       (9)
///    so dĒ/dt = −K_e (Ē − Ē*) θ̇² and Ē → Ē*. Eq. (10) as printed multiplies the K_e term by θ
///    instead of θ̇ (a misprint: docs/conventions.md, "The swing-up law"); that form does not pump energy toward Ē*. It is kept
///    as EnergyPumping::kPrintedEq10 for comparison only.

#include <string>

#include "brachio/common/enum_names.h"
#include "brachio/control/law.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/parameters.h"

namespace brachio::control {

using model::State;
using model::Vector2;

/// Which factor multiplies the energy-pumping term of the swing-up target.
enum class EnergyPumping {
  kVelocity,     ///< −K_e (Ē − Ē*) θ̇: eq. (9), pumps Ē toward Ē* (the default, correct form)
  kPrintedEq10,  ///< −K_e (Ē − Ē*) θ: eq. (10) as printed; for comparison only
};
inline constexpr ChoiceName<EnergyPumping> kEnergyPumpingNames[] = {{"velocity", EnergyPumping::kVelocity},
                                                                    {"printed-eq10", EnergyPumping::kPrintedEq10}};
constexpr NameList<EnergyPumping> Names(EnergyPumping) noexcept { return kEnergyPumpingNames; }

/// Pseudo-energy Ē = ½θ̇² + ½ω²θ², rad²/s².
inline double PseudoEnergy(double omega, double theta, double theta_dot) noexcept {
  return 0.5 * theta_dot * theta_dot + 0.5 * omega * omega * theta * theta;
}

/// The roots λ of the target's linearisation about rest (θ = θ̇ = 0, so Ē = 0):
/// θ̈ = −ω²θ + K_e Ē* θ̇, i.e. λ² − K_e Ē* λ + ω² = 0. For K_e Ē* < 2ω they are a complex pair
/// (an oscillation growing at K_e Ē*/2); above, two real positive roots (an exponential runaway
/// that never swings). (The printed eq. (10) form has no θ̇ in the K_e term; this is eq. (9).)
struct RestLinearisation {
  double pumping_rate = 0.0;   ///< K_e Ē*, 1/s
  bool oscillates = true;      ///< K_e Ē* < 2ω
  double growth_rate = 0.0;    ///< real part of the roots when it oscillates, 1/s
  double fast_root = 0.0;      ///< the real roots when it does not, 1/s
  double slow_root = 0.0;
};
RestLinearisation LinearisationAtRest(double omega, double ke, double energy_target) noexcept;

/// Ē*_nom = ½ω²(π/2)²: the pseudo-energy of the ladder orbit θ = −(π/2) cos ωt, rad²/s².
double NominalPseudoEnergy(double omega) noexcept;

/// The target dynamical system for θ: a harmonic oscillator, optionally with energy pumping.
struct TargetDynamics {
  double omega = 0.0;          ///< oscillator frequency ω, rad/s
  double ke = 0.0;             ///< energy-pumping gain K_e (0 for the ladder law), s/rad²
  double energy_target = 0.0;  ///< desired pseudo-energy Ē*, rad²/s²
  EnergyPumping pumping = EnergyPumping::kVelocity;
  double center = 0.0;         ///< θc, the oscillator's centre, rad (0 for the swing-up)

  /// θ̈* = −ω²(θ − θc) (eq. 2).
  static TargetDynamics Ladder(double omega, double center = 0.0) noexcept;
  /// θ̈* = −ω²θ − K_e(Ē − R·Ē*_nom)θ̇ (eq. 9).
  static TargetDynamics SwingUp(double omega, double ke, double energy_ratio,
                                EnergyPumping pumping = EnergyPumping::kVelocity) noexcept;

  /// The target acceleration θ̈* at (θ, θ̇), rad/s².
  double Acceleration(double theta, double theta_dot) const noexcept;

  bool operator==(const TargetDynamics& o) const noexcept {
    return omega == o.omega && ke == o.ke && energy_target == o.energy_target && pumping == o.pumping &&
           center == o.center;
  }
};

/// The elbow voltage that gives θ̈ = theta_ddot under model `p` at state x, with Coulomb
/// friction compensated for the sign vector `friction_sign` (sgn q̇ as the controller sees
/// it). Eq. (8) with an arbitrary target acceleration. V.
double VoltageForPolarAcceleration(const model::Parameters& p, const State& x,
                                   const Vector2& friction_sign, double theta_ddot) noexcept;

/// A target-dynamics control law bound to the controller's model: eq. (8) with the target
/// (eq. 2 for the ladder, eq. 9 for the swing-up). Its parameter vector is (ω, K_e, Ē*, θc),
/// rad/s, s/rad², rad²/s², rad; the ladder target has K_e = 0. The pumping form is fixed at
/// construction.
class TargetDynamicsLaw final : public Law {
 public:
  /// @param controller_model the model the law cancels (may differ from the plant's).
  TargetDynamicsLaw(const model::Parameters& controller_model, const TargetDynamics& target);

  double VoltageWith(const LawParameters& p, const State& x, const Vector2& sign) const noexcept override {
    TargetDynamics t = target_;
    t.omega = p[kOmega];
    t.ke = p[kKe];
    t.energy_target = p[kEnergyTarget];
    t.center = p[kCenter];
    return VoltageForPolarAcceleration(model_, x, sign, t.Acceleration(model::PolarAngle(x), model::PolarRate(x)));
  }
  const LawParameters& parameters() const noexcept override { return parameters_; }
  const char* ParameterName(int i) const noexcept override;
  const model::Parameters& controller_model() const noexcept override { return model_; }
  bool ReadsFrictionSign(int joint) const noexcept override {
    return (joint == 0 ? model_.c1 : model_.c2) > 0.0;
  }
  std::string Describe() const override;

  const TargetDynamics& target() const noexcept { return target_; }

  /// Indices into the parameter vector.
  static constexpr int kOmega = 0, kKe = 1, kEnergyTarget = 2, kCenter = 3;

 private:
  model::Parameters model_;
  TargetDynamics target_;
  LawParameters parameters_;
};

}  // namespace brachio::control
