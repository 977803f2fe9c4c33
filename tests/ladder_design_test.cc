// Tests of the ladder design layer (brachio::design::DesignLadder and friends): the paper's
// published ω for 0.6 m, the neutral orbit of the lossless model (checked by simulating the
// swing independently), the forward sensitivities against central differences, smoothness of
// ω(d) over the project's spacing range for every preset, root selection, input errors and
// the no-solution status, and the capture condition with a mismatched controller model.
//
// Expected values come from the paper (ω = 3.36 rad/s, π/ω = 0.935 s for d = 0.6 m), from
// analytic facts (the mirror pose of a reversible orbit, d < l1 + l2), or from independent
// computations in this file (our own sim::Simulate runs, finite differences, cold solves);
// never from the code under test.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "test_models.h"
#include "brachio/common/error.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/design/ladder.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"

namespace {

using brachio::testing::Load;
using brachio::testing::Presets;

using brachio::InputError;
using brachio::design::DesignLadder;
using brachio::design::DesignLadderFamily;
using brachio::design::EvaluateLadderResidual;
using brachio::design::LadderCondition;
using brachio::design::LadderDesign;
using brachio::design::LadderOptions;
using brachio::design::LadderProblem;
using brachio::design::SolverStatus;
using brachio::model::Parameters;
using brachio::model::State;
using brachio::model::Vector2;

LadderProblem Problem(const std::string& plant, double spacing, LadderCondition condition,
                      const std::string& controller = "") {
  const brachio::model::RobotModel m = brachio::model::LoadModel(plant);
  LadderProblem p;
  p.plant = m.parameters;
  p.controller = controller.empty() ? m.parameters : brachio::model::LoadModel(controller).parameters;
  p.limits = m.limits;
  p.SetLevel(spacing);
  p.condition = condition;
  return p;
}

LadderOptions Tight(double tol) {
  LadderOptions o;
  o.rtol = tol;
  o.atol = tol;
  return o;
}

// Our own run of the ladder swing: plant from the ladder start under the ladder law (the
// controller's model) with ω, to t_end, no bars, no joint-limit stop, at tolerance tol.
brachio::sim::SimulationResult Swing(const LadderProblem& p, double omega, double t_end, double tol) {
  brachio::control::LawVoltage law(
      brachio::control::TargetDynamicsLaw(p.controller, brachio::control::TargetDynamics::Ladder(omega)));
  brachio::sim::SimulationOptions o;
  o.t_final = t_end;
  o.output_rate = 0.0;
  o.integrator.rtol = tol;
  o.integrator.atol = tol;
  o.stop_at_capture = false;
  o.stop_at_joint_limit = false;
  return brachio::sim::Simulate(p.plant, law, brachio::model::TwoBarPose(p.plant, p.rear), o);
}

// --- the published number --------------------------------------------------------------------

// Paper, sec. 4.1.1: "ω = 3.36 rad/s ... for the 0.6 m spacing", locomotion time π/ω = 0.935 s.
// Tolerances: half a unit of the last printed digit (the paper gives 3 significant figures).
TEST(LadderDesign, Table1SymmetricReproducesPaperOmega) {
  const LadderProblem p = Problem("table1", 0.6, LadderCondition::kSymmetric);
  const LadderDesign d = DesignLadder(p, LadderOptions{});
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  std::printf("table1 symmetric d=0.6: omega = %.10f rad/s, pi/omega = %.10f s\n", d.omega, d.locomotion_time);
  EXPECT_LT(std::abs(d.omega - 3.36), 0.005);
  EXPECT_LT(std::abs(d.locomotion_time - 0.935), 0.0005);
  // π/ω is π/ω: an analytic identity, to rounding.
  EXPECT_NEAR(d.locomotion_time, M_PI / d.omega, 1e-12);
}

// The reach condition r(π/ω) = d is a different equation once friction breaks the symmetry:
// its root rounds to 3.37, not to the paper's 3.36. That is why symmetric is the condition that
// reproduces the paper. Not pinned: only "converged and > 0.005 away from 3.36" is asserted.
TEST(LadderDesign, Table1ReachDiffersFromPaperOmega) {
  const LadderProblem p = Problem("table1", 0.6, LadderCondition::kReach);
  const LadderDesign d = DesignLadder(p, LadderOptions{});
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  std::printf("table1 reach d=0.6: omega = %.10f rad/s\n", d.omega);
  EXPECT_GT(std::abs(d.omega - 3.36), 0.005);
  // And the reach condition is met: the gripper's distance from the pivot at π/ω is d,
  // checked by our own simulation (1e-7 m: a tight run of a design solved to 1e-9).
  const auto run = Swing(p, d.omega, M_PI / d.omega, 1e-11);
  ASSERT_TRUE(run.ok()) << run.message;
  const double r = brachio::model::GripperPosition(p.plant, run.final_state.head<2>()).norm();
  EXPECT_NEAR(r, 0.6, 1e-7);
}

// --- the neutral orbit of the lossless model ---------------------------------------------------

// The point-mass model has no friction, so the closed loop is time-reversible and the symmetric
// condition θ2(π/(2ω)) = 0 gives an orbit that ends at rest at the mirror pose (θ1, θ2) →
// (−θ1, −θ2) at t = π/ω (docs/conventions.md, derived). We simulate the whole swing ourselves at
// rtol = atol = 1e-11. The design is also solved at 1e-11: with the default 1e-9 the error in ω
// (~1e-9 relative) times dθ2(T)/dω (~1 rad per rad/s) would already be near the 1e-7 budget.
// Tolerance 1e-7 rad, rad/s: ~1e4 × the integration tolerance, for the ω error propagated over
// the swing and the integration error of the check itself.
TEST(LadderDesign, PointMassSymmetricEndsAtRestAtMirrorPose) {
  for (const double spacing : {0.6, 0.45}) {
    SCOPED_TRACE(spacing);
    const LadderProblem p = Problem("point-mass", spacing, LadderCondition::kSymmetric);
    const LadderDesign d = DesignLadder(p, Tight(1e-11));
    ASSERT_TRUE(d.report.converged()) << d.report.message;
    const State x0 = brachio::model::LadderStartState(p.plant, spacing);
    const auto run = Swing(p, d.omega, M_PI / d.omega, 1e-11);
    ASSERT_TRUE(run.ok()) << run.message;
    const State& x = run.final_state;
    std::printf("point-mass d=%.2f: omega = %.12f, mirror errors %.3g %.3g, rates %.3g %.3g\n", spacing, d.omega,
                std::abs(x[0] + x0[0]), std::abs(x[1] + x0[1]), std::abs(x[2]), std::abs(x[3]));
    EXPECT_LE(std::abs(x[0] + x0[0]), 1e-7);
    EXPECT_LE(std::abs(x[1] + x0[1]), 1e-7);
    EXPECT_LE(std::abs(x[2]), 1e-7);
    EXPECT_LE(std::abs(x[3]), 1e-7);
    // At the mirror pose the gripper is on the bar (analytic: the mirror of the start pose).
    EXPECT_LE((brachio::model::GripperPosition(p.plant, x.head<2>()) - Vector2(spacing, 0.0)).norm(), 1e-7);
  }
}

// --- sensitivities ---------------------------------------------------------------------------

// dF/dω from the forward sensitivity (dopri5's, the default integrator; plus the event-time
// term T = c/ω) against a central difference (F(ω+h) − F(ω−h))/(2h), h = 1e-5, of residuals
// integrated at rtol = atol = 1e-11.
// FD error: truncation ~h²·F''' ~ 1e-10, noise ~1e-11/h = 1e-6 absolute; hence the 1e-6 absolute
// part of every bound. (Checked separately: h = 1e-4, 1e-5, 1e-6 agree to ~1e-8 relative.)
//  - At the design's tolerance (1e-9) the sensitivity must agree to 1e-5 relative: Newton's
//    quadratic convergence in DesignLadder relies on it.
//  - At 1e-11 the difference-quotient sensitivity right-hand side loses accuracy: its step is
//    sqrt(rtol) relative (clamped to [1e-8, 1e-3]), so it shrinks with the tolerance and the
//    quotient's round-off grows. Measured up to 1.9e-4 relative, so the bound there is 1e-3
//    (1e-4 fails on the point-mass model; see the report).
TEST(LadderDesign, ResidualDerivativeMatchesCentralDifference) {
  const double fd_tol = 1e-11, h = 1e-5;
  double worst_design = 0.0, worst_tight = 0.0;
  for (const std::string model : {"table1", "point-mass"}) {
    for (const LadderCondition c : {LadderCondition::kSymmetric, LadderCondition::kReach}) {
      for (const double omega : {2.8, 3.36, 3.9}) {
        SCOPED_TRACE(model + " " + brachio::design::LadderConditionName(c) + " omega " + std::to_string(omega));
        const LadderProblem p = Problem(model, 0.6, c);
        const auto plus = EvaluateLadderResidual(p, omega + h, fd_tol, fd_tol, false);
        const auto minus = EvaluateLadderResidual(p, omega - h, fd_tol, fd_tol, false);
        ASSERT_TRUE(plus.ok && minus.ok);
        const double fd = (plus.residual - minus.residual) / (2.0 * h);
        const auto design = EvaluateLadderResidual(p, omega, 1e-9, 1e-9, true);
        const auto tight = EvaluateLadderResidual(p, omega, fd_tol, fd_tol, true);
        ASSERT_TRUE(design.ok && tight.ok);
        ASSERT_TRUE(std::isfinite(design.derivative) && std::isfinite(tight.derivative));
        const double rel_design = std::abs(design.derivative - fd) / std::abs(fd);
        const double rel_tight = std::abs(tight.derivative - fd) / std::abs(fd);
        worst_design = std::max(worst_design, rel_design);
        worst_tight = std::max(worst_tight, rel_tight);
        std::printf("%s %s omega %.2f: FD %.10g, dF/domega at 1e-9 %.10g (rel %.2g), at 1e-11 %.10g (rel %.2g)\n",
                    model.c_str(), brachio::design::LadderConditionName(c), omega, fd, design.derivative,
                    rel_design, tight.derivative, rel_tight);
        EXPECT_NEAR(design.derivative, fd, 1e-5 * std::abs(fd) + 1e-6);
        EXPECT_NEAR(tight.derivative, fd, 1e-3 * std::abs(fd) + 1e-6);
        // Asking for the derivative does not change the residual (1e-9: the sensitivity run
        // may take different steps; both are integrated to 1e-11).
        const auto plain = EvaluateLadderResidual(p, omega, fd_tol, fd_tol, false);
        EXPECT_NEAR(plain.residual, tight.residual, 1e-9);
      }
    }
  }
  std::printf("worst relative sensitivity-vs-FD disagreement: %.3g at rtol 1e-9, %.3g at rtol 1e-11\n",
              worst_design, worst_tight);
}

// --- smoothness of ω(d) ----------------------------------------------------------------------

// ω(d) on 0.3–0.95 m (66 spacings, step 0.01 m) for every preset: all converged, no branch
// jumps. Bounds: ω changes by ~0.01–0.03 rad/s per 0.01 m over this range and its curvature is
// gentle, so a step above 0.05 rad/s or a second difference above 0.01 rad/s means the solver
// jumped to another root. Then continuation must agree with independent cold solves (no warm
// start) at a few spacings to 1e-6 rad/s: both solve the same root to ~1e-9.
// Known failure (a bug, reported): swingup-tuned returns ω ≈ 1.70 rad/s instead of ≈ 2.95 at
// d = 0.31 m, and continuation carries that branch on to 0.34 m (max |dw| = 1.35 rad/s).
// RefineInBracket shrinks the bracket with the first Newton step's residual, which is evaluated
// at the scan tolerance (1e-5) and has the wrong sign there (+7.1e-6 where the tight value is
// −1.0e-5); the root falls outside the bracket, Brent finds no sign change, the refinement
// "did not converge" and the outward search accepts the next physical root, 1.70 rad/s.
TEST(LadderDesign, OmegaOfSpacingIsSmoothForEveryPreset) {
  std::vector<double> spacings;
  for (int i = 0; i < 66; ++i) spacings.push_back(0.3 + 0.65 * i / 65.0);
  for (const std::string& model : brachio::testing::PaperPresets()) {
    SCOPED_TRACE(model);
    const LadderProblem p = Problem(model, 0.6, LadderCondition::kSymmetric);
    const std::vector<LadderDesign> family = DesignLadderFamily(p, spacings, LadderOptions{});
    ASSERT_EQ(family.size(), spacings.size());
    std::vector<double> w;
    for (std::size_t i = 0; i < family.size(); ++i) {
      EXPECT_TRUE(family[i].report.converged()) << "d = " << spacings[i] << ": " << family[i].report.message;
      w.push_back(family[i].omega);
    }
    double max_first = 0.0, max_second = 0.0;
    for (std::size_t i = 0; i + 1 < w.size(); ++i) max_first = std::max(max_first, std::abs(w[i + 1] - w[i]));
    for (std::size_t i = 1; i + 1 < w.size(); ++i) {
      max_second = std::max(max_second, std::abs(w[i + 1] - 2.0 * w[i] + w[i - 1]));
    }
    std::printf("%s: omega(0.3) = %.6f, omega(0.95) = %.6f, max |dw| = %.4g, max |d2w| = %.4g\n", model.c_str(),
                w.front(), w.back(), max_first, max_second);
    EXPECT_LT(max_first, 0.05);
    EXPECT_LT(max_second, 0.01);
    for (const std::size_t i : {std::size_t{0}, std::size_t{30}, std::size_t{65}}) {
      LadderProblem cold = p;
      cold.SetLevel(spacings[i]);
      LadderOptions flagged;  // as the family solves: designs beyond the limits are flagged, not dropped
      flagged.require_within_limits = false;
      const LadderDesign d = DesignLadder(cold, flagged);
      ASSERT_TRUE(d.report.converged()) << d.report.message;
      EXPECT_NEAR(family[i].omega, d.omega, 1e-6) << "d = " << spacings[i];
    }
  }
}

// The root DesignLadder returns, cold and warm-started (from the neighbouring spacing's ω, as
// DesignLadderFamily does), against our own bisection of θ2(π/(2ω); ω) = 0 on [2.4, 3.6] rad/s
// with our own simulations at 1e-11 (the physical root is the only sign change there: the
// residual rises through it at ~1–2 rad per rad/s and the other roots are below 2 rad/s).
// Tolerance 1e-6 rad/s: the design converges to ~1e-9 and the bisection to 1e-10.
// d = 0.31 m on swingup-tuned is where the family jumps branch: this currently fails there
// (cold and warm both return 1.702 rad/s; the bisection gives 2.9464720 rad/s), the bug
// described above OmegaOfSpacingIsSmoothForEveryPreset.
double BisectSymmetricRoot(const LadderProblem& p, double lo, double hi) {
  auto f = [&](double w) {
    const auto run = Swing(p, w, 0.5 * M_PI / w, 1e-11);
    EXPECT_TRUE(run.ok()) << run.message;
    return run.final_state[1];
  };
  double flo = f(lo);
  const double fhi = f(hi);
  EXPECT_LT(flo, 0.0);
  EXPECT_GT(fhi, 0.0);
  while (hi - lo > 1e-10) {
    const double mid = 0.5 * (lo + hi);
    const double fm = f(mid);
    if ((fm > 0.0) == (flo > 0.0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

TEST(LadderDesign, SolveMatchesIndependentBisection) {
  for (const std::string& model : brachio::testing::PaperPresets()) {
    for (const double d : {0.31, 0.6, 0.9}) {
      SCOPED_TRACE(model + " d = " + std::to_string(d));
      const LadderProblem p = Problem(model, d, LadderCondition::kSymmetric);
      const double root = BisectSymmetricRoot(p, 2.4, 3.6);
      LadderOptions options;  // the numerics, beyond the drive's limits too (0.31 m on the tuned models)
      options.require_within_limits = false;
      const LadderDesign cold = DesignLadder(p, options);
      ASSERT_TRUE(cold.report.converged()) << cold.report.message;
      EXPECT_NEAR(cold.omega, root, 1e-6) << "cold solve";
      const LadderDesign neighbour = DesignLadder(Problem(model, d - 0.01, LadderCondition::kSymmetric), options);
      ASSERT_TRUE(neighbour.report.converged());
      LadderOptions warm_options = options;
      warm_options.omega_guess = neighbour.omega;
      const LadderDesign warm = DesignLadder(p, warm_options);
      ASSERT_TRUE(warm.report.converged()) << warm.report.message;
      EXPECT_NEAR(warm.omega, root, 1e-6) << "warm start from " << neighbour.omega;
      std::printf("%s d=%.2f: bisection %.10f, cold %.10f, warm %.10f\n", model.c_str(), d, root, cold.omega,
                  warm.omega);
      for (const auto& r : cold.roots) {
        if (!r.physical) std::printf("   cold: rejected root %.9f: %s\n", r.omega, r.rejection.c_str());
      }
    }
  }
}

// --- root selection ----------------------------------------------------------------------------

// With all_roots the whole scan range is searched: at 0.6 m on table1 more than one root of
// the condition exists (docs/conventions.md: others wrap the elbow round or arrive fast), exactly one is
// physical, that one is chosen, and every other root says why it was rejected.
TEST(LadderDesign, AllRootsChoosesTheOnePhysicalRoot) {
  const LadderProblem p = Problem("table1", 0.6, LadderCondition::kSymmetric);
  LadderOptions o;
  o.all_roots = true;
  const LadderDesign d = DesignLadder(p, o);
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  ASSERT_GT(d.roots.size(), 1u);
  int physical = 0;
  for (const auto& r : d.roots) {
    std::printf("root omega %.6f physical %d: %s\n", r.omega, r.physical ? 1 : 0, r.rejection.c_str());
    if (r.physical) {
      ++physical;
      EXPECT_EQ(r.omega, d.omega);
      EXPECT_TRUE(r.rejection.empty());
    } else {
      EXPECT_FALSE(r.rejection.empty()) << "root at " << r.omega;
    }
  }
  EXPECT_EQ(physical, 1);
  // The chosen orbit, simulated by us: ends with the elbow mirrored, θ2(T) close to −θ2(0)
  // (0.05 rad: friction makes the orbit only nearly symmetric), and the gripper arriving slowly:
  // below 0.1·ω·d (the swing's speed scale ω·d ≈ 2 m/s; a fast crossing is ~1 m/s).
  const auto run = Swing(p, d.omega, M_PI / d.omega, 1e-10);
  ASSERT_TRUE(run.ok()) << run.message;
  const double theta2_0 = brachio::model::LadderStartState(p.plant, 0.6)[1];
  EXPECT_GT(run.final_state[1], 0.0);
  EXPECT_NEAR(run.final_state[1], -theta2_0, 0.05);
  const double speed = brachio::model::GripperVelocity(p.plant, run.final_state).norm();
  EXPECT_LT(speed, 0.1 * d.omega * 0.6);
  // The design reports the same arrival (its own check run, 1e-6: both at tight tolerance).
  EXPECT_NEAR(d.arrival_state[1], run.final_state[1], 1e-6);
  EXPECT_NEAR(d.arrival_speed, speed, 1e-6);
  // Without all_roots the same root comes out (the default search stops at the first physical).
  const LadderDesign first = DesignLadder(p, LadderOptions{});
  ASSERT_TRUE(first.report.converged());
  EXPECT_NEAR(first.omega, d.omega, 1e-7);
}

// --- input errors and no solution --------------------------------------------------------------

// d ≤ 0 or d ≥ l1 + l2 = 1 m cannot be reached by a robot of two 0.5 m links: bad input.
TEST(LadderDesign, UnreachableSpacingThrowsInputError) {
  for (const double d : {0.0, -0.1, 1.0, 1.2, std::numeric_limits<double>::quiet_NaN()}) {
    SCOPED_TRACE(d);
    const LadderProblem p = Problem("table1", d, LadderCondition::kSymmetric);
    EXPECT_THROW(DesignLadder(p, LadderOptions{}), InputError);
  }
  // A family with one unreachable spacing throws too.
  EXPECT_THROW(DesignLadderFamily(Problem("table1", 0.6, LadderCondition::kSymmetric), {0.5, 1.1}, LadderOptions{}),
               InputError);
}

// Restricting the ω scan to a band with no root (7–9 rad/s, more than twice the physical
// 3.36 rad/s) is a setting with no physical solution: a status, not an exception, with the
// scan's closest sample reported inside the band.
TEST(LadderDesign, NoRootInRangeIsNoSolutionStatus) {
  const LadderProblem p = Problem("table1", 0.6, LadderCondition::kSymmetric);
  LadderOptions o;
  o.omega_min = 7.0;
  o.omega_max = 9.0;
  LadderDesign d;
  ASSERT_NO_THROW(d = DesignLadder(p, o));
  std::printf("no solution: %s\n", d.report.message.c_str());
  EXPECT_EQ(d.report.status, SolverStatus::kNoSolution);
  EXPECT_FALSE(d.report.converged());
  EXPECT_NE(d.report.message.find("no physical solution"), std::string::npos) << d.report.message;
  EXPECT_GE(d.closest_omega, 7.0 - 1e-12);
  EXPECT_LE(d.closest_omega, 9.0 + 1e-12);
  EXPECT_TRUE(std::isfinite(d.closest_residual));
  EXPECT_FALSE(d.scan.empty());
}

// --- the capture condition -----------------------------------------------------------------------

// Capture solves (ω, t_c) with gripper(t_c) = bar. Checked by our own simulation to the
// reported arrival time: the gripper is on the bar to 1e-6 m (the solve's residual tolerance
// is 1e-9 m; 1e-6 leaves room for the independent run's integration error). Cases: the matched
// Table 1 model, and a mismatched controller (plant table1, controller swingup-tuned: the
// tuned masses m1 = 3.39, m2 = 1.30 kg against Table 1's 3.499, 1.232 kg, same friction).
TEST(LadderDesign, CaptureConditionPutsGripperOnBar) {
  struct Case {
    const char* plant;
    const char* controller;
  };
  for (const Case c : {Case{"table1", "table1"}, Case{"table1", "swingup-tuned"}}) {
    SCOPED_TRACE(std::string(c.plant) + " / controller " + c.controller);
    const LadderProblem p = Problem(c.plant, 0.6, LadderCondition::kCapture, c.controller);
    const LadderDesign d = DesignLadder(p, LadderOptions{});
    ASSERT_TRUE(d.report.converged()) << d.report.message;
    EXPECT_LE(d.capture_error, 1e-6);
    EXPECT_GT(d.arrival_time, 0.0);
    const auto run = Swing(p, d.omega, d.arrival_time, 1e-11);
    ASSERT_TRUE(run.ok()) << run.message;
    const double miss = (brachio::model::GripperPosition(p.plant, run.final_state.head<2>()) - Vector2(0.6, 0.0)).norm();
    std::printf("capture %s/%s: omega %.9f, t_c %.9f (pi/omega %.9f), miss %.3g m, speed %.3g m/s\n", c.plant,
                c.controller, d.omega, d.arrival_time, M_PI / d.omega, miss, d.arrival_speed);
    EXPECT_LE(miss, 1e-6);
  }
  // Analytic fact for a matched model: the law makes θ(t) = −(π/2)cos ωt exactly, so at π/ω the
  // gripper is at polar angle π/2 and r = d puts it on the bar. Capture and reach then have the
  // same root and t_c = π/ω (1e-7: both are solved to ~1e-9).
  const LadderDesign capture = DesignLadder(Problem("table1", 0.6, LadderCondition::kCapture), LadderOptions{});
  const LadderDesign reach = DesignLadder(Problem("table1", 0.6, LadderCondition::kReach), LadderOptions{});
  ASSERT_TRUE(capture.report.converged() && reach.report.converged());
  EXPECT_NEAR(capture.omega, reach.omega, 1e-7);
  EXPECT_NEAR(capture.arrival_time, M_PI / capture.omega, 1e-7);
}

// The brief's example mismatch, plant ladder-tuned (c2 = 0.73 N·m, d2 = 0.33 N·m·s) under a law
// cancelling Table 1 (c2 = 0.45, d2 = 0.14), leaves ~0.3 N·m + 0.19 N·m·s·θ̇2 of elbow friction
// uncompensated: the swing falls far short of the bar for every ω near 3.36 rad/s. Shown by our
// own runs (closest approach to the bar over 1.6 π/ω > 0.3 m for ω in 2.5–4.2 rad/s), so the
// capture condition has no solution there and the design must say so with a status, not throw.
TEST(LadderDesign, CaptureWithLargeFrictionMismatchIsNoSolution) {
  const LadderProblem p = Problem("ladder-tuned", 0.6, LadderCondition::kCapture, "table1");
  for (const double omega : {2.5, 3.0, 3.36, 3.8, 4.2}) {
    brachio::control::LawVoltage law(
        brachio::control::TargetDynamicsLaw(p.controller, brachio::control::TargetDynamics::Ladder(omega)));
    brachio::sim::SimulationOptions o;
    o.t_final = 1.6 * M_PI / omega;
    o.output_rate = 0.0;
    o.stop_at_capture = false;
    o.stop_at_joint_limit = false;
    o.bars = {Vector2(0.6, 0.0)};
    const auto run = brachio::sim::Simulate(p.plant, law, brachio::model::LadderStartState(p.plant, 0.6), o);
    ASSERT_TRUE(run.ok()) << run.message;
    EXPECT_GT(run.closest_approach[0], 0.3) << "omega " << omega;
  }
  LadderDesign d;
  ASSERT_NO_THROW(d = DesignLadder(p, LadderOptions{}));
  std::printf("ladder-tuned plant / table1 controller, capture: %s\n", d.report.message.c_str());
  EXPECT_FALSE(d.report.converged());
  // No root is physical: each is rejected outright, or (a reach root slow enough to be caught)
  // its capture refinement finds no (omega, t_c), the gripper never coming within 0.3 m.
  EXPECT_EQ(d.report.status, SolverStatus::kNoSolution) << SolverStatusName(d.report.status);
  for (const auto& r : d.roots) EXPECT_FALSE(r.rejection.empty()) << r.omega;
}

}  // namespace
