#include "brachio/sim/friction.h"

#include <cmath>

namespace brachio::sim {

ModeDynamics ConstrainedDynamics(const model::Parameters& plant, const State& x, double voltage,
                                 const FrictionMode& mode) noexcept {
  const model::DynamicsTerms terms = model::Terms(plant, x);
  const Vector2 h = terms.passive_force + Vector2(0.0, plant.K * voltage);
  const Vector2 slip_friction = model::CoulombFriction(plant, mode.sign);
  ModeDynamics out;
  if (!mode.stuck[0] && !mode.stuck[1]) {
    out.qddot = terms.inverse_mass * (h - slip_friction);
    out.coulomb = slip_friction;
    return out;
  }
  if (mode.stuck[0] && mode.stuck[1]) {
    out.qddot.setZero();
    out.coulomb = h;
    return out;
  }
  const model::Matrix2& m = terms.mass;
  const int j = mode.stuck[0] ? 0 : 1;  // stuck joint
  const int i = 1 - j;                  // moving joint
  out.qddot[j] = 0.0;
  out.qddot[i] = (h[i] - slip_friction[i]) / m(i, i);
  out.coulomb[i] = slip_friction[i];
  out.coulomb[j] = h[j] - m(j, i) * out.qddot[i];
  return out;
}

std::array<bool, 2> FrictionRelevantJoints(const model::Parameters& plant,
                                           const control::VoltageSource& source) noexcept {
  return {{plant.c1 > 0.0 || source.ReadsFrictionSign(0), plant.c2 > 0.0 || source.ReadsFrictionSign(1)}};
}

FrictionMode StartingMode(const State& x, const std::array<bool, 2>& relevant, std::array<bool, 2>& undecided) noexcept {
  FrictionMode mode;
  for (int i = 0; i < 2; ++i) {
    const double rate = x[2 + i];
    mode.sign[i] = relevant[i] ? (rate > 0.0 ? 1.0 : (rate < 0.0 ? -1.0 : 0.0)) : 0.0;
    undecided[i] = relevant[i] && rate == 0.0;
  }
  return mode;
}

namespace {

// Tests one candidate mode; undecided joints' choices are in `mode`.
bool Consistent(const model::Parameters& plant, const control::VoltageSource& source, double t,
                const State& x, const FrictionMode& mode, const std::array<bool, 2>& undecided) noexcept {
  const double v = source.Voltage(t, x, mode.sign);
  const ModeDynamics d = ConstrainedDynamics(plant, x, v, mode);
  const double cone[2] = {plant.c1, plant.c2};
  for (int i = 0; i < 2; ++i) {
    if (!undecided[i]) continue;
    if (mode.stuck[i]) {
      if (!(std::abs(d.coulomb[i]) <= cone[i])) return false;
    } else if (!(d.qddot[i] * mode.sign[i] > 0.0)) {
      return false;
    }
  }
  return true;
}

}  // namespace

ModeResolution ResolveMode(const model::Parameters& plant, const control::VoltageSource& source,
                           double t, const State& x, const std::array<bool, 2>& relevant,
                           const FrictionMode& current, const std::array<bool, 2>& undecided,
                           const std::array<bool, 2>& no_stick) noexcept {
  FrictionMode base = current;
  std::array<bool, 2> open{{false, false}};
  for (int i = 0; i < 2; ++i) {
    open[i] = relevant[i] && undecided[i];
    if (!relevant[i]) {
      base.sign[i] = 0.0;
      base.stuck[i] = false;
    }
  }
  // Choices per undecided joint: 0 = stick, 1 = slip +, 2 = slip −. Fewer slipping joints first.
  static constexpr double kChoiceSign[3] = {0.0, 1.0, -1.0};
  int best_order = 99;
  ModeResolution best;
  best.consistent = false;
  for (int a = 0; a < (open[0] ? 3 : 1); ++a) {
    for (int b = 0; b < (open[1] ? 3 : 1); ++b) {
      const int choice[2] = {a, b};
      FrictionMode mode = base;
      bool allowed = true;
      int slipping = 0;
      for (int i = 0; i < 2; ++i) {
        if (!open[i]) continue;
        mode.stuck[i] = choice[i] == 0;
        mode.sign[i] = kChoiceSign[choice[i]];
        if (mode.stuck[i] && no_stick[i]) allowed = false;
        slipping += choice[i] != 0;
      }
      if (!allowed || slipping >= best_order) continue;
      if (Consistent(plant, source, t, x, mode, open)) {
        best_order = slipping;
        best.mode = mode;
        best.consistent = true;
      }
    }
  }
  if (!best.consistent) {
    best.mode = base;
    for (int i = 0; i < 2; ++i) {
      if (open[i]) {
        best.mode.stuck[i] = true;
        best.mode.sign[i] = 0.0;
      }
    }
  }
  return best;
}

}  // namespace brachio::sim
