// The real-time paths are allocation-free: the dynamics, the control laws, every voltage
// source, the friction-mode logic and the hybrid ODE's right-hand side and guards. Each is
// called many times with the malloc guard (malloc_guard.h) armed, and the count must be zero.
// The first tests prove that the guard does count, so a zero is meaningful.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/friction.h"
#include "brachio/sim/simulator.h"
#include "sim/hybrid_system_internal.h"
#include "sim/integrator_internal.h"
#include "malloc_guard.h"

namespace {

using brachio::model::Parameters;
using brachio::model::State;
using brachio::model::Vector2;
using brachio::testing::AllocationCounter;

// Results are folded into a volatile sink so that the optimiser cannot drop the calls.
volatile double g_sink = 0.0;
void* volatile g_escape = nullptr;

constexpr int kCalls = 2000;  // calls per function under the guard

// Random states, prepared before arming (the RNG itself does not allocate, but keep the armed
// region to the calls under test).
std::vector<State> RandomStates(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-8.0, 8.0);
  std::vector<State> xs(static_cast<std::size_t>(n));
  for (State& x : xs) x << angle(rng), angle(rng), rate(rng), rate(rng);
  return xs;
}

Parameters Table1() { return brachio::model::LoadModel("table1").parameters; }

const std::array<Vector2, 5> kSigns = {Vector2(0, 0), Vector2(1, 1), Vector2(-1, 1),
                                       Vector2(1, -1), Vector2(0, -1)};

TEST(MallocGuard, CountsVectorAllocation) {
  long n = 0;
  {
    AllocationCounter counter;
    std::vector<int> v(100, 7);
    g_escape = v.data();  // the allocation escapes, so it cannot be elided
    n = counter.Stop();
  }
  EXPECT_TRUE(brachio::testing::GuardInstalled());
  EXPECT_GE(n, 1);  // at least the vector's buffer
}

TEST(MallocGuard, CountsEachCAllocatorEntryPointAndNew) {
  AllocationCounter counter;
  void* a = std::malloc(64);
  g_escape = a;
  void* b = std::calloc(4, 16);
  g_escape = b;
  void* c = std::realloc(a, 256);
  g_escape = c;
  int* d = new int(3);
  g_escape = d;
  auto* e = new std::string(200, 'x');  // the string's buffer is a second allocation
  g_escape = e;
  const long n = counter.Stop();
  std::free(b);
  std::free(c);
  delete d;
  delete e;
  EXPECT_EQ(n, 6);  // malloc, calloc, realloc, new int, new string, string buffer
}

TEST(MallocGuard, DisarmedGuardDoesNotCount) {
  const long before = brachio::testing::CountedAllocations();
  std::vector<double> v(1000);
  g_escape = v.data();
  EXPECT_EQ(brachio::testing::CountedAllocations(), before);
}

TEST(NoAllocation, ModelDynamicsAndKinematics) {
  for (const char* name : {"table1", "point-mass"}) {
    SCOPED_TRACE(name);
    const Parameters p = brachio::model::LoadModel(name).parameters;
    const std::vector<State> xs = RandomStates(1, kCalls);
    double acc = 0.0;
    AllocationCounter counter;
    for (int i = 0; i < kCalls; ++i) {
      const State& x = xs[static_cast<std::size_t>(i)];
      const Vector2& s = kSigns[static_cast<std::size_t>(i) % kSigns.size()];
      const Vector2 q = x.head<2>();
      acc += brachio::model::ForwardDynamics(p, x, 1.5, s).sum();
      acc += brachio::model::MassMatrix(p, x[1]).sum();
      acc += brachio::model::InverseMassMatrix(p, x[1]).sum();
      acc += brachio::model::CoriolisCentrifugal(p, x).sum();
      acc += brachio::model::Gravity(p, q).sum();
      acc += brachio::model::ViscousFriction(p, x.tail<2>()).sum();
      acc += brachio::model::CoulombFriction(p, s).sum();
      acc += brachio::model::VelocitySign(x).sum();
      acc += brachio::model::NonCoulombForce(p, x, -2.0).sum();
      acc += brachio::model::KineticEnergy(p, x);
      acc += brachio::model::PotentialEnergy(p, q);
      acc += brachio::model::MechanicalEnergy(p, x);
      acc += brachio::model::ElbowPosition(p, q).sum();
      acc += brachio::model::GripperPosition(p, q).sum();
      acc += brachio::model::GripperJacobian(p, q).sum();
      acc += brachio::model::GripperVelocity(p, x).sum();
      const brachio::model::Polar polar = brachio::model::PolarCoordinates(p, x);
      acc += polar.r + polar.theta + polar.r_dot + polar.theta_dot;
      acc += brachio::model::LadderStartState(p, 0.6).sum();
      acc += brachio::sim::ApplyElbowImpulse(p, x, 2.0).sum();
      acc += p.ControllabilityNumerator();
    }
    const long n = counter.Stop();
    g_sink = acc;
    EXPECT_EQ(n, 0);
    EXPECT_TRUE(std::isfinite(acc));
  }
}

TEST(NoAllocation, TargetDynamicsLawVoltage) {
  const Parameters p = Table1();
  const brachio::control::TargetDynamicsLaw ladder(p, brachio::control::TargetDynamics::Ladder(3.36));
  const brachio::control::TargetDynamicsLaw swing(
      p, brachio::control::TargetDynamics::SwingUp(3.36, 0.47, 1.1));
  const brachio::control::TargetDynamicsLaw printed(
      p, brachio::control::TargetDynamics::SwingUp(3.36, 0.47, 1.1,
                                                   brachio::control::EnergyPumping::kPrintedEq10));
  const std::vector<State> xs = RandomStates(2, kCalls);
  double acc = 0.0;
  AllocationCounter counter;
  for (int i = 0; i < kCalls; ++i) {
    const State& x = xs[static_cast<std::size_t>(i)];
    const Vector2& s = kSigns[static_cast<std::size_t>(i) % kSigns.size()];
    acc += ladder.Voltage(x, s) + ladder.Voltage(x);
    acc += swing.Voltage(x, s) + swing.Voltage(x);
    acc += printed.Voltage(x, s);
    acc += brachio::control::VoltageForPolarAcceleration(p, x, s, 1.0);
    acc += swing.target().Acceleration(x[0], x[2]);
    acc += brachio::control::NominalPseudoEnergy(3.36);
  }
  const long n = counter.Stop();
  g_sink = acc;
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(acc));
}

TEST(NoAllocation, EveryVoltageSource) {
  const Parameters p = Table1();
  using namespace brachio::control;
  auto law = std::make_shared<LawVoltage>(TargetDynamicsLaw(p, TargetDynamics::SwingUp(3.36, 0.47, 1.1)));
  std::vector<double> times, volts;
  for (int i = 0; i < 200; ++i) {
    times.push_back(0.01 * i);
    volts.push_back(std::sin(0.1 * i));
  }
  auto table = std::make_shared<TableVoltage>(times, volts, "table");
  const ZeroVoltage zero;
  const StepVoltage step(1.0);
  const SineVoltage sine(2.0, 0.5);
  const PulseThen pulse_law(3.0, 0.1, law);
  const PulseThen pulse_table(3.0, 0.1, table);
  const std::vector<const VoltageSource*> sources = {&zero, &step, &sine, table.get(), law.get(),
                                                     &pulse_law, &pulse_table};
  const std::vector<State> xs = RandomStates(3, kCalls);
  for (const VoltageSource* source : sources) {
    SCOPED_TRACE(source->Describe());
    double acc = 0.0;
    AllocationCounter counter;
    for (int i = 0; i < kCalls; ++i) {
      const double t = 2.5 * i / kCalls;  // before, inside and after the table's nodes
      const Vector2& s = kSigns[static_cast<std::size_t>(i) % kSigns.size()];
      acc += source->Voltage(t, xs[static_cast<std::size_t>(i)], s);
      const double next = source->NextBreakpoint(t);
      acc += std::isfinite(next) ? next : 0.0;
      acc += source->IsFeedback() + source->ReadsFrictionSign(0) + source->ReadsFrictionSign(1);
    }
    const long n = counter.Stop();
    g_sink = acc;
    EXPECT_EQ(n, 0);
    EXPECT_TRUE(std::isfinite(acc));
  }
}

TEST(NoAllocation, ConstrainedDynamicsAndResolveMode) {
  const Parameters p = Table1();
  const brachio::control::LawVoltage law(
      brachio::control::TargetDynamicsLaw(p, brachio::control::TargetDynamics::Ladder(3.36)));
  const brachio::control::StepVoltage step(2.0);
  const std::vector<State> xs = RandomStates(4, kCalls);
  std::vector<brachio::sim::FrictionMode> modes(4);
  modes[1].stuck = {{true, false}};
  modes[1].sign = Vector2(0, 1);
  modes[2].stuck = {{false, true}};
  modes[2].sign = Vector2(-1, 0);
  modes[3].stuck = {{true, true}};
  modes[0].sign = Vector2(1, -1);
  double acc = 0.0;
  long inconsistent = 0;
  AllocationCounter counter;
  for (int i = 0; i < kCalls; ++i) {
    State x = xs[static_cast<std::size_t>(i)];
    const brachio::sim::FrictionMode& mode = modes[static_cast<std::size_t>(i) % modes.size()];
    const brachio::sim::ModeDynamics d = brachio::sim::ConstrainedDynamics(p, x, 1.0, mode);
    acc += d.qddot.sum() + d.coulomb.sum();
    const auto relevant = brachio::sim::FrictionRelevantJoints(p, law);
    acc += relevant[0] + relevant[1];
    x[2] = 0.0;  // joint 1 at rest: undecided
    const std::array<bool, 2> undecided{{true, i % 2 == 0}};
    if (i % 2 == 0) x[3] = 0.0;
    const std::array<bool, 2> no_stick{{i % 3 == 0, false}};
    const brachio::sim::ModeResolution r = brachio::sim::ResolveMode(
        p, i % 2 ? static_cast<const brachio::control::VoltageSource&>(law) : step, 0.01 * i, x,
        relevant, mode, undecided, no_stick);
    acc += r.mode.sign.sum() + r.mode.stuck[0] + r.mode.stuck[1];
    inconsistent += !r.consistent;
  }
  const long n = counter.Stop();
  g_sink = acc + static_cast<double>(inconsistent);
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(acc));
}

TEST(NoAllocation, HybridSystemRhsAndGuardsInSlipAndStuckModes) {
  const Parameters p = Table1();
  const brachio::control::LawVoltage law(
      brachio::control::TargetDynamicsLaw(p, brachio::control::TargetDynamics::SwingUp(3.36, 0.47, 1.1)));
  brachio::sim::SimulationOptions options;
  options.bars = {Vector2(0.6, 0.0), Vector2(-0.6, 0.0), Vector2(1.2, 0.0)};
  options.theta2_limit = 2.9;
  options.capture_tolerance = 0.02;
  const std::array<bool, 2> relevant = brachio::sim::FrictionRelevantJoints(p, law);
  brachio::sim::internal::HybridSystem system(p, law, options, relevant);
  const int n_guards = static_cast<int>(system.guards().size());
  std::vector<double> guards(static_cast<std::size_t>(n_guards));
  std::vector<brachio::sim::FrictionMode> modes(4);
  modes[0].sign = Vector2(1, -1);
  modes[1].stuck = {{true, false}};
  modes[1].sign = Vector2(0, 1);
  modes[2].stuck = {{false, true}};
  modes[2].sign = Vector2(-1, 0);
  modes[3].stuck = {{true, true}};
  const std::vector<State> xs = RandomStates(5, kCalls);
  double acc = 0.0;
  int failures = 0;
  AllocationCounter counter;
  for (int i = 0; i < kCalls; ++i) {
    system.mode = modes[static_cast<std::size_t>(i) % modes.size()];
    const State& x = xs[static_cast<std::size_t>(i)];
    double y[brachio::sim::internal::kStateSize] = {x[0], x[1], x[2], x[3], 0.1, 0.2};
    if (system.mode.stuck[0]) y[2] = 0.0;
    if (system.mode.stuck[1]) y[3] = 0.0;
    double ydot[brachio::sim::internal::kStateSize];
    failures += system.Rhs(0.001 * i, y, ydot) != 0;
    system.Guards(0.001 * i, y, guards.data());
    for (double v : ydot) acc += v;
    for (double g : guards) acc += g;
  }
  const long n = counter.Stop();
  g_sink = acc;
  EXPECT_EQ(n, 0);
  EXPECT_EQ(failures, 0);
  EXPECT_TRUE(std::isfinite(acc));
  EXPECT_EQ(system.rhs_evaluations, kCalls);
  EXPECT_EQ(system.guard_evaluations, kCalls);
}

// The default integrator's steps, restarts, root location and dense output on the simulator's
// system: a 3 s closed-loop swing with its guards, restarted every 0.2 s as a mode change does.
TEST(NoAllocation, Dopri5StepsRestartsRootsAndDenseOutput) {
  const Parameters p = Table1();
  const brachio::control::LawVoltage law(
      brachio::control::TargetDynamicsLaw(p, brachio::control::TargetDynamics::SwingUp(3.36, 0.47, 1.1)));
  brachio::sim::SimulationOptions options;
  options.bars = {Vector2(0.6, 0.0), Vector2(-0.6, 0.0)};
  const std::array<bool, 2> relevant = brachio::sim::FrictionRelevantJoints(p, law);
  brachio::sim::internal::HybridSystem system(p, law, options, relevant);
  system.mode.sign = Vector2(1, 1);
  brachio::sim::IntegratorOptions o;
  o.method = brachio::sim::OdeMethod::kDopri5;
  const int n_guards = static_cast<int>(system.guards().size());
  const std::unique_ptr<brachio::sim::Integrator> integrator =
      brachio::sim::MakeIntegrator(brachio::sim::internal::kStateSize, n_guards, system, o);
  double y[brachio::sim::internal::kStateSize] = {0.0, 0.0, 0.8, 0.4, 0.0, 0.0};
  double dense[brachio::sim::internal::kStateSize];
  int flags[64] = {};
  double t = 0.0, acc = 0.0;
  long steps = 0, roots = 0;
  AllocationCounter counter;
  integrator->Reset(0.0, y);
  for (int segment = 1; segment <= 15; ++segment) {
    const double t_stop = 0.2 * segment;
    brachio::sim::StepOutcome outcome = brachio::sim::StepOutcome::kStep;
    while (outcome != brachio::sim::StepOutcome::kStopTime && outcome != brachio::sim::StepOutcome::kFailure) {
      const double t_before = t;
      outcome = integrator->Step(t_stop, &t, y);
      ++steps;
      if (outcome == brachio::sim::StepOutcome::kRoot) {
        integrator->RootsFound(flags);
        ++roots;
      }
      if (integrator->Interpolate(0.5 * (t_before + t), dense)) acc += dense[0];
    }
    integrator->Reset(t, y);
  }
  const long n = counter.Stop();
  g_sink = acc;
  EXPECT_EQ(n, 0);
  EXPECT_DOUBLE_EQ(t, 3.0);
  EXPECT_GT(steps, 30);
  EXPECT_GT(roots, 0);  // closest approaches
  EXPECT_TRUE(std::isfinite(acc));
}

}  // namespace
