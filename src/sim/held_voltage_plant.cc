#include "brachio/sim/held_voltage_plant.h"

#include <cmath>

#include "brachio/control/voltage_source.h"
#include "brachio/sim/friction.h"
#include "hybrid_system_internal.h"

namespace brachio::sim {
namespace {

// The voltage the drive applies over an interval: the held level, or with a lag (Td > 0) the
// first-order response to it from the carried start, u(t) = v + (u0 − v) e^{−t/Td}.
class HeldVoltage final : public control::VoltageSource {
 public:
  explicit HeldVoltage(double lag) : lag_(lag) {}
  double Voltage(double t, const State&, const Vector2&) const noexcept override { return At(t); }
  std::string Describe() const override { return "held voltage"; }
  double At(double t) const noexcept {
    if (!(lag_ > 0.0)) return volts;
    return volts + (start - volts) * std::exp(-t / lag_);
  }
  double volts = 0.0;  // the level held over the interval
  double start = 0.0;  // the drive's effective voltage τ/K at the interval's start (with a lag)

 private:
  double lag_;
};

}  // namespace

struct HeldVoltagePlant::Impl {
  Impl(const model::Parameters& p, const IntegratorOptions& integrator_options)
      : plant(p), source(p.Td), relevant(FrictionRelevantJoints(plant, source)), system(plant, source, options, relevant),
        integrator(MakeIntegrator(internal::kStateSize, static_cast<int>(system.guards().size()), system,
                                  integrator_options)) {}

  model::Parameters plant;
  HeldVoltage source;
  SimulationOptions options;  // no bars, no θ2 limit: only the joints' friction guards fire
  std::array<bool, 2> relevant;
  internal::HybridSystem system;
  std::unique_ptr<Integrator> integrator;
  std::vector<int> flags = std::vector<int>(system.guards().size(), 0);
};

HeldVoltagePlant::HeldVoltagePlant(const model::Parameters& plant, const IntegratorOptions& integrator)
    : impl_(std::make_unique<Impl>(plant, integrator)) {}

HeldVoltagePlant::~HeldVoltagePlant() = default;

bool HeldVoltagePlant::Advance(model::State& x, double volts, double dt) noexcept {
  Impl& s = *impl_;
  s.source.volts = volts;
  const bool ok = Integrate(s, x, dt);
  s.source.start = s.source.At(dt);  // the drive's torque carries on, whatever the arm did
  return ok;
}

void HeldVoltagePlant::AdvanceDrive(double volts, double dt) noexcept {
  impl_->source.volts = volts;
  impl_->source.start = impl_->source.At(dt);
}

void HeldVoltagePlant::SetDrive(double u) noexcept {
  impl_->source.volts = u;
  impl_->source.start = u;
}

double HeldVoltagePlant::drive_voltage() const noexcept { return impl_->source.start; }

bool HeldVoltagePlant::Integrate(Impl& s, model::State& x, double dt) noexcept {
  double y[internal::kStateSize] = {x[0], x[1], x[2], x[3], 0.0, 0.0};
  // As Simulate starts: joints at rest are undecided, the others slip with sgn q̇.
  std::array<bool, 2> undecided{{false, false}}, no_stick{{false, false}};
  FrictionMode mode = StartingMode(x, s.relevant, undecided);
  double t = 0.0;
  int resets_here = 0;
  for (long guard = 0; guard < 100000; ++guard) {
    if (undecided[0] || undecided[1]) {
      mode = ResolveMode(s.plant, s.source, t, model::State(y[0], y[1], y[2], y[3]), s.relevant, mode, undecided,
                         no_stick)
                 .mode;
      for (int i = 0; i < 2; ++i) {
        if (mode.stuck[i]) y[2 + i] = 0.0;
      }
    }
    s.system.mode = mode;
    if (!s.integrator->Reset(t, y)) return false;
    undecided = {{false, false}};
    no_stick = {{false, false}};
    StepOutcome outcome = StepOutcome::kStep;
    while (outcome == StepOutcome::kStep) outcome = s.integrator->Step(dt, &t, y);
    x = model::State(y[0], y[1], y[2], y[3]);
    if (outcome == StepOutcome::kStopTime) return true;
    if (outcome != StepOutcome::kRoot) return false;
    // Only the joints' guards can fire here (no bars, no θ2 limit).
    s.integrator->RootsFound(s.flags.data());
    const std::vector<internal::GuardSlot>& guards = s.system.guards();
    for (std::size_t k = 0; k < guards.size(); ++k) {
      if (!s.flags[k] || guards[k].kind != internal::GuardKind::kJoint) continue;
      const int i = guards[k].index;
      undecided[i] = true;
      no_stick[i] = mode.stuck[i];  // a stuck joint fired: it left the cone
      y[2 + i] = 0.0;               // a slipping joint fired: its velocity reached zero
    }
    if (++resets_here > 50) return false;  // chattering at one instant
  }
  return false;
}

long HeldVoltagePlant::steps() const noexcept { return impl_->integrator->Steps(); }
long HeldVoltagePlant::rhs_evaluations() const noexcept { return impl_->system.rhs_evaluations; }

}  // namespace brachio::sim
