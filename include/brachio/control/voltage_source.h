#pragma once
/// @file What drives the elbow during a simulation: an open-loop voltage or a control law.
///
/// A VoltageSource gives v_r(t, x, s) where s is the friction sign vector the controller sees
/// (sgn q̇). Sources may be discontinuous in time only at their breakpoints, which the
/// simulator stops at, so the right-hand side between breakpoints is smooth. Voltage() is
/// noexcept and allocation-free for every source.
///
/// Open-loop inputs are those of the identification runs (Fig. 4): zero, a step, a sine, and a
/// table read from a CSV file (linear interpolation, the last value held after the end).

#include <memory>
#include <string>
#include <vector>

#include "brachio/control/target_dynamics.h"

namespace brachio::control {

class VoltageSource {
 public:
  virtual ~VoltageSource() = default;
  /// v_r at time t (s) and state x, V.
  virtual double Voltage(double t, const State& x, const Vector2& friction_sign) const noexcept = 0;
  /// v_r with the feedback law's parameter vector `p` in place of its own (control/law.h): the
  /// simulator's sensitivities perturb p. Sources without parameters ignore it.
  virtual double VoltageWith(const LawParameters& p, double t, const State& x, const Vector2& friction_sign) const noexcept {
    (void)p;
    return Voltage(t, x, friction_sign);
  }
  /// The parameters of the feedback law inside, empty (size 0) for an open-loop source.
  virtual LawParameters Parameters() const noexcept { return {}; }
  /// The first time > t at which the source may jump or kink, or +inf.
  virtual double NextBreakpoint(double t) const noexcept;
  /// One line for reports ("sin: 1 V, 0.5 Hz").
  virtual std::string Describe() const = 0;
  /// True when the voltage depends on the state (a feedback law).
  virtual bool IsFeedback() const noexcept { return false; }
  /// True when the voltage depends on sgn q̇_joint (friction compensation), joint 0 or 1.
  virtual bool ReadsFrictionSign(int /*joint*/) const noexcept { return false; }
};

/// v_r = 0.
class ZeroVoltage final : public VoltageSource {
 public:
  double Voltage(double, const State&, const Vector2&) const noexcept override { return 0.0; }
  std::string Describe() const override;
};

/// v_r = V for t ≥ 0.
class StepVoltage final : public VoltageSource {
 public:
  explicit StepVoltage(double volts) : volts_(volts) {}
  double Voltage(double, const State&, const Vector2&) const noexcept override { return volts_; }
  std::string Describe() const override;

 private:
  double volts_;
};

/// v_r = V sin(2π f t). Its breakpoints are the quarter periods (zeros and peaks), so that v is
/// monotonic between two of them: a robot held still by static friction (its state constant,
/// the integrator's steps long) cannot step over the moment the input breaks it loose.
class SineVoltage final : public VoltageSource {
 public:
  SineVoltage(double amplitude, double frequency_hz) : amplitude_(amplitude), frequency_(frequency_hz) {}
  double Voltage(double t, const State&, const Vector2&) const noexcept override;
  double NextBreakpoint(double t) const noexcept override;
  std::string Describe() const override;

 private:
  double amplitude_;
  double frequency_;
};

/// Piecewise-linear voltage through (t_i, v_i); v_0 before t_0, the last value after the end.
class TableVoltage final : public VoltageSource {
 public:
  /// Times strictly increasing, at least one point. Throws InputError naming `source` otherwise.
  TableVoltage(std::vector<double> times, std::vector<double> volts, std::string source);
  /// Reads a CSV file with a header line and columns t (s) and voltage (V).
  static std::unique_ptr<TableVoltage> FromCsv(const std::string& path);

  double Voltage(double t, const State&, const Vector2&) const noexcept override;
  double NextBreakpoint(double t) const noexcept override;
  std::string Describe() const override;

 private:
  std::vector<double> times_;
  std::vector<double> volts_;
  std::string source_;
};

/// The feedback voltage of a control law (control/law.h).
class LawVoltage final : public VoltageSource {
 public:
  explicit LawVoltage(std::shared_ptr<const Law> law) : law_(std::move(law)) {}
  explicit LawVoltage(TargetDynamicsLaw law) : law_(std::make_shared<TargetDynamicsLaw>(std::move(law))) {}
  double Voltage(double, const State& x, const Vector2& s) const noexcept override { return law_->Voltage(x, s); }
  double VoltageWith(const LawParameters& p, double, const State& x, const Vector2& s) const noexcept override {
    return law_->VoltageWith(p, x, s);
  }
  LawParameters Parameters() const noexcept override { return law_->parameters(); }
  std::string Describe() const override;
  bool IsFeedback() const noexcept override { return true; }
  bool ReadsFrictionSign(int joint) const noexcept override { return law_->ReadsFrictionSign(joint); }
  const Law& law() const noexcept { return *law_; }

 private:
  std::shared_ptr<const Law> law_;
};

/// A voltage pulse of V volts for T seconds, then `after` (time continues: `after` sees t ≥ T).
/// This is the paper's impulse-like kick before the controller starts (sec. 4.2.2).
class PulseThen final : public VoltageSource {
 public:
  PulseThen(double volts, double duration, std::shared_ptr<const VoltageSource> after);
  double Voltage(double t, const State& x, const Vector2& s) const noexcept override {
    return t < duration_ ? volts_ : after_->Voltage(t, x, s);
  }
  double VoltageWith(const LawParameters& p, double t, const State& x, const Vector2& s) const noexcept override {
    return t < duration_ ? volts_ : after_->VoltageWith(p, t, x, s);
  }
  LawParameters Parameters() const noexcept override { return after_->Parameters(); }
  double NextBreakpoint(double t) const noexcept override;
  std::string Describe() const override;
  bool IsFeedback() const noexcept override { return after_->IsFeedback(); }
  bool ReadsFrictionSign(int joint) const noexcept override { return after_->ReadsFrictionSign(joint); }

 private:
  double volts_;
  double duration_;
  std::shared_ptr<const VoltageSource> after_;
};

/// Parses an open-loop input spec: `zero`, `step:V`, `sin:V,HZ` or a path to a CSV table.
/// `flag` names the option in errors ("--voltage").
std::unique_ptr<VoltageSource> ParseVoltageSpec(const std::string& spec, const std::string& flag);

}  // namespace brachio::control
