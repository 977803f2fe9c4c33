#include "brachio/control/target_dynamics.h"

#include <fmt/format.h>

#include <cmath>

namespace brachio::control {

RestLinearisation LinearisationAtRest(double omega, double ke, double energy_target) noexcept {
  RestLinearisation r;
  r.pumping_rate = ke * energy_target;
  const double discriminant = r.pumping_rate * r.pumping_rate - 4.0 * omega * omega;
  r.oscillates = discriminant < 0.0;
  if (r.oscillates) {
    r.growth_rate = 0.5 * r.pumping_rate;
  } else {
    const double root = std::sqrt(discriminant);
    r.fast_root = 0.5 * (r.pumping_rate + root);
    r.slow_root = 0.5 * (r.pumping_rate - root);
  }
  return r;
}

double NominalPseudoEnergy(double omega) noexcept {
  const double half_pi = 0.5 * M_PI;
  return 0.5 * omega * omega * half_pi * half_pi;
}

TargetDynamics TargetDynamics::Ladder(double omega, double center) noexcept {
  TargetDynamics t;
  t.omega = omega;
  t.center = center;
  return t;
}

TargetDynamics TargetDynamics::SwingUp(double omega, double ke, double energy_ratio,
                                       EnergyPumping pumping) noexcept {
  TargetDynamics t;
  t.omega = omega;
  t.ke = ke;
  t.energy_target = energy_ratio * NominalPseudoEnergy(omega);
  t.pumping = pumping;
  return t;
}

double TargetDynamics::Acceleration(double theta, double theta_dot) const noexcept {
  const double deviation = theta - center;
  double accel = -omega * omega * deviation;
  if (ke != 0.0) {
    const double excess = PseudoEnergy(omega, deviation, theta_dot) - energy_target;
    accel -= ke * excess * (pumping == EnergyPumping::kVelocity ? theta_dot : deviation);
  }
  return accel;
}

double VoltageForPolarAcceleration(const model::Parameters& p, const State& x,
                                   const Vector2& friction_sign, double theta_ddot) noexcept {
  const model::DynamicsTerms terms = model::Terms(p, x);
  const model::Matrix2& n = terms.inverse_mass;
  // Drift of θ̈ with zero voltage: a M⁻¹ (h − C s), a = (1, 1/2).
  const Vector2 accel = n * (terms.passive_force - model::CoulombFriction(p, friction_sign));
  const double drift = accel[0] + 0.5 * accel[1];
  const double gain = p.K * (n(0, 1) + 0.5 * n(1, 1));  // K (n12 + n22/2), eq. (6)
  return (theta_ddot - drift) / gain;
}

TargetDynamicsLaw::TargetDynamicsLaw(const model::Parameters& controller_model,
                                     const TargetDynamics& target)
    : model_(controller_model), target_(target) {
  parameters_.size = 4;
  parameters_[kOmega] = target.omega;
  parameters_[kKe] = target.ke;
  parameters_[kEnergyTarget] = target.energy_target;
  parameters_[kCenter] = target.center;
}

const char* TargetDynamicsLaw::ParameterName(int i) const noexcept {
  switch (i) {
    case kOmega: return "omega";
    case kKe: return "ke";
    case kEnergyTarget: return "energy_target";
    case kCenter: return "center";
    default: return "";
  }
}

std::string TargetDynamicsLaw::Describe() const {
  const TargetDynamics& t = target_;
  if (t.ke == 0.0) {
    return t.center == 0.0 ? fmt::format("ladder law, omega = {} rad/s", t.omega)
                           : fmt::format("ladder law, omega = {} rad/s about theta_c = {} rad", t.omega, t.center);
  }
  return fmt::format("swing-up law, omega = {} rad/s, K_e = {}, E* = {} rad^2/s^2{}", t.omega, t.ke, t.energy_target,
                     t.pumping == EnergyPumping::kPrintedEq10 ? " (printed eq. 10 form)" : "");
}

int Law::ParameterIndex(const std::string& name) const noexcept {
  for (int i = 0; i < parameters().size; ++i) {
    if (name == ParameterName(i)) return i;
  }
  return -1;
}

}  // namespace brachio::control
