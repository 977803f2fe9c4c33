#pragma once
/// @file The one interface every control law implements, as design simulations and the runtime
/// step it.
///
/// A law maps the controller's view of the robot, the state estimate x and the friction sign
/// vector s (sgn q̇ as the controller sees it), to an elbow voltage v_r. It is pure: the voltage
/// is a function of (parameters, x, s) alone, so the same object serves the integrators' right-hand side
/// and the 500 Hz control tick. Its tunable parameters form an explicit vector (LawParameters)
/// that a caller may pass in place of the law's own, which is how the simulator takes forward
/// sensitivities with respect to them without mutating the law.
///
/// A law is a small virtual base, not a closed std::variant: laws are built once, when a config
/// is configured (allocation is allowed there), and called through one virtual call per tick or
/// right-hand side, which costs nothing beside the dynamics; and a new law is one new class in
/// control/ plus its config description in config/law_config.h, with no list to edit elsewhere.
///
/// Voltage() is noexcept and allocation-free for every law.

#include <array>
#include <string>

#include "brachio/model/dynamics.h"
#include "brachio/model/parameters.h"

namespace brachio::control {

using model::State;
using model::Vector2;

/// A law's tunable parameters by index, in the law's own order (ParameterName names them).
/// Fixed capacity, so that copying and passing it allocates nothing.
struct LawParameters {
  static constexpr int kCapacity = 4;
  std::array<double, kCapacity> values{};
  int size = 0;

  double operator[](int i) const noexcept { return values[static_cast<std::size_t>(i)]; }
  double& operator[](int i) noexcept { return values[static_cast<std::size_t>(i)]; }
  bool operator==(const LawParameters& o) const noexcept { return size == o.size && values == o.values; }
};

class Law {
 public:
  virtual ~Law() = default;

  /// The elbow voltage v_r (V) at the state x with Coulomb friction compensated for `sign`,
  /// evaluated with the parameter vector `p` (same layout as parameters()).
  virtual double VoltageWith(const LawParameters& p, const State& x, const Vector2& sign) const noexcept = 0;
  /// The same with the law's own parameters.
  double Voltage(const State& x, const Vector2& sign) const noexcept { return VoltageWith(parameters(), x, sign); }
  /// With sgn(q̇) taken from the state itself (sgn 0 = 0).
  double Voltage(const State& x) const noexcept { return Voltage(x, model::VelocitySign(x)); }

  /// The law's own parameter values.
  virtual const LawParameters& parameters() const noexcept = 0;
  /// The name of parameter i ("omega", "ke", "energy_target"), or "" past the end.
  virtual const char* ParameterName(int i) const noexcept = 0;
  /// The index of the parameter called `name`, or −1.
  int ParameterIndex(const std::string& name) const noexcept;

  /// The model whose dynamics the law cancels (the controller's model, not the plant's).
  virtual const model::Parameters& controller_model() const noexcept = 0;
  /// True when the voltage depends on sign[joint] (the law compensates that joint's Coulomb
  /// friction), so a simulator must track the joint's stick-slip mode exactly.
  virtual bool ReadsFrictionSign(int joint) const noexcept = 0;
  /// One line for reports ("ladder law (eq. 8), omega = 3.3588 rad/s").
  virtual std::string Describe() const = 0;
};

}  // namespace brachio::control
