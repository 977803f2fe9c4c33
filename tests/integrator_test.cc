// The integrators behind the simulator (src/sim/integrator_internal.h), checked on problems with
// known solutions: the harmonic oscillator's global error against its tolerance, the dense
// output between steps, roots located on it (two inside one step, in order), the stop time, a
// right-hand side that fails, a non-finite state and tolerances below round-off (failed steps,
// never exceptions); and the methods against each other on a closed-loop rollout with
// stick-slip events.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"
#include "sim/integrator_internal.h"

namespace {

using brachio::sim::Integrator;
using brachio::sim::IntegratorOptions;
using brachio::sim::MakeIntegrator;
using brachio::sim::OdeMethod;
using brachio::sim::OdeSystem;
using brachio::sim::StepOutcome;

// y0 = sin t, y1 = cos t (y0' = y1, y1' = −y0), y2 = t, y3 = e^(−t), y4 = y5 = 0 at rest.
// Guards: 0.5 − sin t (crosses at π/6 + 2πk going up), cos t + 0.9 (crosses near 2.69), and
// a third that never crosses.
class Oscillator final : public OdeSystem {
 public:
  int Rhs(double t, const double* y, double* ydot) noexcept override {
    ++calls;
    if (t > fail_after) {
      ydot[0] = std::nan("");
      return 1;  // as the simulator's system does: a recoverable failure
    }
    ydot[0] = y[1];
    ydot[1] = -y[0];
    ydot[2] = 1.0;
    ydot[3] = -y[3];
    ydot[4] = 0.0;
    ydot[5] = 0.0;
    return 0;
  }
  void Guards(double, const double* y, double* g) noexcept override {
    g[0] = 0.5 - y[0];
    g[1] = y[1] + 0.9;
    g[2] = 2.0 + y[0];
  }
  long calls = 0;
  double fail_after = 1e300;
};

constexpr double kStart[6] = {0.0, 1.0, 0.0, 1.0, 0.0, 0.0};

double ErrorAt(double t, const double* y) {
  return std::max({std::abs(y[0] - std::sin(t)), std::abs(y[1] - std::cos(t)), std::abs(y[2] - t),
                   std::abs(y[3] - std::exp(-t))});
}

class EveryMethod : public ::testing::TestWithParam<OdeMethod> {};

// The global error at t = 20 follows the tolerance: below 1000 × tol, and a hundredfold
// tighter tolerance makes it at least tenfold smaller.
TEST_P(EveryMethod, HarmonicOscillatorErrorFollowsTheTolerance) {
  double error[2] = {0.0, 0.0};
  int i = 0;
  for (const double tol : {1e-7, 1e-9}) {
    Oscillator system;
    IntegratorOptions o;
    o.method = GetParam();
    o.rtol = o.atol = tol;
    const std::unique_ptr<Integrator> integrator = MakeIntegrator(6, 0, system, o);
    integrator->Reset(0.0, kStart);
    double t = 0.0, y[6];
    StepOutcome outcome = StepOutcome::kStep;
    while (outcome == StepOutcome::kStep) outcome = integrator->Step(20.0, &t, y);
    ASSERT_EQ(outcome, StepOutcome::kStopTime) << integrator->LastError();
    EXPECT_EQ(t, 20.0);
    error[i] = ErrorAt(t, y);
    EXPECT_LT(error[i], 1000.0 * tol) << brachio::sim::OdeMethodName(GetParam()) << " tol " << tol;
    ++i;
  }
  EXPECT_LT(error[1], 0.1 * error[0]);
}

// Dense output: ten points inside each step agree with the solution to the step's accuracy.
TEST_P(EveryMethod, DenseOutputInsideEachStepMatchesTheSolution) {
  Oscillator system;
  IntegratorOptions o;
  o.method = GetParam();
  o.rtol = o.atol = 1e-9;
  const std::unique_ptr<Integrator> integrator = MakeIntegrator(6, 0, system, o);
  integrator->Reset(0.0, kStart);
  double t_previous = 0.0, t = 0.0, y[6], z[6], worst = 0.0;
  int steps = 0;
  while (t < 5.0) {
    ASSERT_NE(integrator->Step(5.0, &t, y), StepOutcome::kFailure);
    for (int k = 1; k < 10; ++k) {
      const double s = t_previous + (t - t_previous) * k / 10.0;
      ASSERT_TRUE(integrator->Interpolate(s, z));
      worst = std::max(worst, ErrorAt(s, z));
    }
    t_previous = t;
    ++steps;
  }
  EXPECT_GT(steps, 5);
  EXPECT_LT(worst, 1e-6);
  EXPECT_FALSE(integrator->Interpolate(t + 1.0, z));  // outside the last step
}

// Roots: 0.5 − sin t crosses at π/6, cos t + 0.9 at π − acos(0.9), both found in order, each
// to 1e-7 (Adams's interpolant is the loosest of the three), the state at each on the solution;
// then the stop time is reached exactly.
TEST_P(EveryMethod, RootsAreFoundInOrderOnTheSolution) {
  Oscillator system;
  IntegratorOptions o;
  o.method = GetParam();
  o.rtol = o.atol = 1e-10;
  o.max_step = 4.0;  // lets both roots fall inside one step for the explicit methods
  const std::unique_ptr<Integrator> integrator = MakeIntegrator(6, 3, system, o);
  integrator->Reset(0.0, kStart);
  const double expected[2] = {M_PI / 6.0, M_PI - std::acos(0.9)};
  int found = 0;
  double t = 0.0, y[6];
  for (int guard_steps = 0; guard_steps < 100000; ++guard_steps) {
    const StepOutcome outcome = integrator->Step(3.0, &t, y);
    ASSERT_NE(outcome, StepOutcome::kFailure) << integrator->LastError();
    if (outcome == StepOutcome::kStopTime) break;
    if (outcome != StepOutcome::kRoot) continue;
    int flags[3] = {0, 0, 0};
    integrator->RootsFound(flags);
    ASSERT_LT(found, 2);
    EXPECT_EQ(flags[found], -1) << found;  // crossed downward, as SUNDIALS reports it
    EXPECT_EQ(flags[1 - found], 0);
    EXPECT_EQ(flags[2], 0);
    EXPECT_NEAR(t, expected[found], 1e-7) << found;
    EXPECT_LT(ErrorAt(t, y), 1e-7);
    ++found;
  }
  EXPECT_EQ(found, 2);
  EXPECT_EQ(t, 3.0);
}

// Numerical trouble is a value, never an exception: from a start state with a NaN in it every
// method restarts (Reset has nothing to refuse) and its step then fails with a message, within
// a bounded number of calls.
TEST_P(EveryMethod, NonFiniteStartIsAFailedStepNotAnException) {
  Oscillator system;
  IntegratorOptions o;
  o.method = GetParam();
  const std::unique_ptr<Integrator> integrator = MakeIntegrator(6, 3, system, o);
  const double start[6] = {0.0, std::nan(""), 0.0, 1.0, 0.0, 0.0};
  bool reset = false;
  EXPECT_NO_THROW(reset = integrator->Reset(0.0, start));
  EXPECT_TRUE(reset);
  double t = 0.0, y[6];
  StepOutcome outcome = StepOutcome::kStep;
  int calls = 0;
  for (; calls < 1000 && outcome == StepOutcome::kStep; ++calls) {
    EXPECT_NO_THROW(outcome = integrator->Step(5.0, &t, y));
  }
  EXPECT_EQ(outcome, StepOutcome::kFailure);
  EXPECT_FALSE(integrator->LastError().empty());
}

INSTANTIATE_TEST_SUITE_P(Methods, EveryMethod,
                         ::testing::Values(OdeMethod::kDopri5, OdeMethod::kAdams, OdeMethod::kArkodeDopri5),
                         [](const ::testing::TestParamInfo<OdeMethod>& method) {
                           std::string name = brachio::sim::OdeMethodName(method.param);
                           for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return name;
                         });

// A right-hand side that fails (non-finite) past t = 1: the step shrinks towards t = 1 and the
// integration ends in a failure with a message within a bounded number of steps, never a hang.
// (CVODES and ARKODE creep towards t = 1 with ever smaller steps instead, until the simulator's
// step budget ends the run.)
TEST(Dopri5, FailingRightHandSideIsAFailureNotAHang) {
  Oscillator system;
  system.fail_after = 1.0;
  IntegratorOptions o;
  const std::unique_ptr<Integrator> integrator = MakeIntegrator(6, 0, system, o);
  integrator->Reset(0.0, kStart);
  double t = 0.0, y[6];
  StepOutcome outcome = StepOutcome::kStep;
  int steps = 0;
  for (; steps < 10000 && outcome != StepOutcome::kFailure && outcome != StepOutcome::kStopTime;) {
    outcome = integrator->Step(5.0, &t, y);
    ++steps;
  }
  EXPECT_EQ(outcome, StepOutcome::kFailure);
  EXPECT_LT(steps, 1000);
  EXPECT_FALSE(integrator->LastError().empty());
  EXPECT_LE(t, 1.0 + 1e-6);
}

// Tolerances below round-off: CVODES's first step refuses them (too much accuracy requested,
// u·‖y‖ > 1 in its weighted norm with weights 1/(rtol·|y| + atol) = 1e30 here), which is a
// failed step with CVODES's message, not an exception.
TEST(Cvodes, ToleranceBelowRoundOffIsAFailedStepWithAMessage) {
  for (const OdeMethod method : {OdeMethod::kAdams, OdeMethod::kBdf}) {
    SCOPED_TRACE(brachio::sim::OdeMethodName(method));
    Oscillator system;
    IntegratorOptions o;
    o.method = method;
    o.rtol = o.atol = 1e-30;
    const std::unique_ptr<Integrator> integrator = MakeIntegrator(6, 3, system, o);
    EXPECT_TRUE(integrator->Reset(0.0, kStart));
    double t = -1.0, y[6];
    StepOutcome outcome = StepOutcome::kStep;
    EXPECT_NO_THROW(outcome = integrator->Step(5.0, &t, y));
    EXPECT_EQ(outcome, StepOutcome::kFailure);
    EXPECT_NE(integrator->LastError().find("accuracy"), std::string::npos) << integrator->LastError();
    EXPECT_EQ(t, 0.0);
    // A restart after the failure is accepted, and the same tolerances fail the same way.
    EXPECT_TRUE(integrator->Reset(0.0, kStart));
    EXPECT_EQ(integrator->Step(5.0, &t, y), StepOutcome::kFailure);
  }
}

// The default method against CVODES Adams on a 15 s closed-loop swing-up with 62 events
// (stick, slip, closest approaches): the same events, at the same times to 1e-7 s, and the
// same final state to 1e-7, both at 1e-10.
TEST(Methods, Dopri5AndAdamsAgreeOnAClosedLoopRolloutWithStickSlipEvents) {
  const auto model = brachio::model::LoadModel("swingup-tuned");
  const brachio::control::LawVoltage source(brachio::control::TargetDynamicsLaw(
      model.parameters, brachio::control::TargetDynamics::SwingUp(3.36, 0.47, 1.1)));
  brachio::sim::SimulationOptions o;
  o.t_final = 15.0;
  o.bars = {{0.6, 0.0}, {-0.6, 0.0}};
  o.stop_at_capture = false;
  o.stop_at_joint_limit = false;
  o.output_rate = 0.0;
  o.integrator.rtol = o.integrator.atol = 1e-10;
  const auto x0 = brachio::sim::ApplyElbowImpulse(model.parameters, brachio::model::State::Zero(), 1.0);
  EXPECT_EQ(brachio::sim::IntegratorOptions{}.method, OdeMethod::kDopri5);
  const auto a = brachio::sim::Simulate(model.parameters, source, x0, o);
  o.integrator.method = OdeMethod::kAdams;
  const auto b = brachio::sim::Simulate(model.parameters, source, x0, o);
  ASSERT_EQ(a.status, brachio::sim::SimulationStatus::kCompleted) << a.message;
  ASSERT_EQ(b.status, brachio::sim::SimulationStatus::kCompleted) << b.message;
  ASSERT_EQ(a.events.size(), b.events.size());
  EXPECT_GT(a.events.size(), 30u);
  EXPECT_GT(a.stats.resets, 10);
  for (std::size_t k = 0; k < a.events.size(); ++k) {
    EXPECT_EQ(a.events[k].kind, b.events[k].kind) << k;
    EXPECT_NEAR(a.events[k].t, b.events[k].t, 1e-7) << k;
  }
  EXPECT_LT((a.final_state - b.final_state).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_NEAR(a.actuator_work, b.actuator_work, 1e-8 * std::abs(b.actuator_work));  // ~73 J
  EXPECT_NEAR(a.friction_loss, b.friction_loss, 1e-8 * std::abs(b.friction_loss));
}

// Forward sensitivities with the default method (the state with its sensitivities appended,
// the steps the state's error chooses) against CVODES's and against a centred difference of
// two runs at ω ± 1e-5: d x(T)/dω of a ladder swing to the capture time, to 1e-5 relative.
TEST(Methods, Dopri5SensitivitiesAgreeWithCvodesAndWithFiniteDifferences) {
  const auto model = brachio::model::LoadModel("table1");
  const auto x0 = brachio::model::LadderStartState(model.parameters, 0.6);
  brachio::sim::SimulationOptions o;
  o.t_final = 0.9;
  o.output_rate = 0.0;
  o.integrator.rtol = o.integrator.atol = 1e-10;
  const auto run = [&](double omega, OdeMethod method, bool sensitivity) {
    const brachio::control::LawVoltage source(
        brachio::control::TargetDynamicsLaw(model.parameters, brachio::control::TargetDynamics::Ladder(omega)));
    brachio::sim::SimulationOptions oo = o;
    oo.integrator.method = method;
    if (sensitivity) oo.sensitivity_parameters = {brachio::control::TargetDynamicsLaw::kOmega};
    return brachio::sim::Simulate(model.parameters, source, x0, oo);
  };
  const auto a = run(3.36, OdeMethod::kDopri5, true);
  const auto b = run(3.36, OdeMethod::kAdams, true);
  ASSERT_TRUE(a.sensitivity_valid);
  ASSERT_TRUE(b.sensitivity_valid);
  ASSERT_EQ(a.final_sensitivity.size(), 1u);
  const brachio::model::State difference =
      (run(3.36 + 1e-5, OdeMethod::kDopri5, false).final_state - run(3.36 - 1e-5, OdeMethod::kDopri5, false).final_state) /
      2e-5;
  const double scale = difference.cwiseAbs().maxCoeff();
  EXPECT_GT(scale, 0.1);
  EXPECT_LT((a.final_sensitivity[0] - difference).cwiseAbs().maxCoeff(), 1e-5 * scale);
  EXPECT_LT((a.final_sensitivity[0] - b.final_sensitivity[0]).cwiseAbs().maxCoeff(), 1e-5 * scale);
  // The state itself is the run without sensitivities' to the tolerance: the same steps.
  EXPECT_LT((a.final_state - run(3.36, OdeMethod::kDopri5, false).final_state).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
