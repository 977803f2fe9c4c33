#include "brachio/design/ladder.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "brachio/common/error.h"
#include "brachio/control/voltage_source.h"
#include "brachio/sim/simulator.h"
#include "brachio/world/ladder.h"

namespace brachio::design {

namespace {

using model::State;
using model::Vector2;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One simulation of the ladder swing from the ladder start under the ladder law with ω.
struct Shot {
  sim::SimulationResult result;
  State x = State::Zero();     // state at t_end
  State xdot = State::Zero();  // its time derivative (the q̇ part; q̈ is not needed)
  State dx_domega = State::Zero();  // d x(t_end) / dω at fixed t_end, when asked for and valid
  bool ok = false;
};

class Shooter {
 public:
  Shooter(const LadderProblem& problem, SolverReport& report)
      : problem_(problem), report_(report), x0_(model::TwoBarPose(problem.plant, problem.rear)),
        center_(problem.Center()) {}

  Shot Run(double omega, double t_end, double rtol, double atol, bool sensitivity, double output_rate) {
    control::LawVoltage source(
        control::TargetDynamicsLaw(problem_.controller, control::TargetDynamics::Ladder(omega, center_)));
    sim::SimulationOptions o;
    o.t_final = t_end;
    o.output_rate = output_rate;
    o.integrator.rtol = rtol;
    o.integrator.atol = atol;
    o.stop_at_capture = false;
    o.stop_at_joint_limit = false;
    if (sensitivity) o.sensitivity_parameters = {control::TargetDynamicsLaw::kOmega};
    Shot shot;
    shot.result = sim::Simulate(problem_.plant, source, x0_, o);
    ++report_.simulations;
    report_.rhs_evaluations += shot.result.stats.rhs_evaluations;
    shot.ok = shot.result.ok() && std::abs(shot.result.t_end - t_end) <= 1e-12 * t_end;
    shot.x = shot.result.final_state;
    if (shot.result.sensitivity_valid) shot.dx_domega = shot.result.final_sensitivity[0];
    shot.xdot.setZero();
    shot.xdot.head<2>() = shot.x.tail<2>();  // the event-time terms need only q̇(T)
    return shot;
  }

  Vector2 Bar() const { return problem_.target; }

 private:
  const LadderProblem& problem_;
  SolverReport& report_;
  State x0_;
  double center_ = 0.0;
};

// Time of the scalar conditions and the residual with its ω-derivative.
double ConditionTime(LadderCondition c, double omega) {
  return c == LadderCondition::kSymmetric ? 0.5 * M_PI / omega : M_PI / omega;
}

struct Residual {
  bool ok = false;
  double value = kNaN;
  double derivative = kNaN;
  State x = State::Zero();
};

Residual EvaluateResidual(Shooter& shooter, const LadderProblem& p, double omega, double rtol, double atol,
                          bool with_derivative) {
  const double t = ConditionTime(p.condition, omega);
  const Shot shot = shooter.Run(omega, t, rtol, atol, with_derivative, 0.0);
  Residual r;
  r.x = shot.x;
  if (!shot.ok) return r;
  r.ok = true;
  const double dt_domega = -t / omega;  // T = c/ω
  const double dtheta2 = shot.dx_domega[1] + shot.xdot[1] * dt_domega;
  const bool derivative_ok = with_derivative && shot.result.sensitivity_valid;
  switch (p.condition) {
    case LadderCondition::kSymmetric:
      r.value = shot.x[1];
      r.derivative = derivative_ok ? dtheta2 : kNaN;
      break;
    case LadderCondition::kReach:
      r.value = model::PolarRadius(p.plant, shot.x[1]) - p.Distance();
      r.derivative = derivative_ok ? model::PolarRadiusSlope(p.plant, shot.x[1]) * dtheta2 : kNaN;
      break;
    case LadderCondition::kCapture: {
      const Vector2 offset = model::GripperPosition(p.plant, shot.x.head<2>()) - shooter.Bar();
      r.value = offset.norm();
      if (derivative_ok && r.value > 0.0) {
        const State total = shot.dx_domega + shot.xdot * dt_domega;
        const Vector2 dp = model::GripperJacobian(p.plant, shot.x.head<2>()) * total.head<2>();
        r.derivative = offset.dot(dp) / r.value;
      }
      break;
    }
  }
  return r;
}

// Brent's method (zeroin) on [a, b] with f(a), f(b) of opposite signs.
template <typename F>
bool Brent(F&& f, double a, double b, double fa, double fb, double xtol, double ftol, int max_iter,
           double& root, double& froot, int& iterations) {
  double c = a, fc = fa, d = b - a, e = d;
  for (iterations = 0; iterations < max_iter; ++iterations) {
    if ((fb > 0.0) == (fc > 0.0)) {
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb)) {
      a = b; b = c; c = a;
      fa = fb; fb = fc; fc = fa;
    }
    const double tol = 2.0 * std::numeric_limits<double>::epsilon() * std::abs(b) + 0.5 * xtol;
    const double m = 0.5 * (c - b);
    if (std::abs(m) <= tol || std::abs(fb) <= ftol) {
      root = b;
      froot = fb;
      return true;
    }
    if (std::abs(e) >= tol && std::abs(fa) > std::abs(fb)) {
      double p, q, r;
      const double s = fb / fa;
      if (a == c) {
        p = 2.0 * m * s;
        q = 1.0 - s;
      } else {
        q = fa / fc;
        r = fb / fc;
        p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0));
        q = (q - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0.0) q = -q; else p = -p;
      if (2.0 * p < std::min(3.0 * m * q - std::abs(tol * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = m;
        e = m;
      }
    } else {
      d = m;
      e = m;
    }
    a = b;
    fa = fb;
    b += std::abs(d) > tol ? d : (m > 0.0 ? tol : -tol);
    bool ok = true;
    fb = f(b, ok);
    if (!ok) return false;
  }
  root = b;
  froot = fb;
  return false;
}

struct Refined {
  bool converged = false;
  double omega = kNaN;
  double residual = kNaN;
  int iterations = 0;
};

// Safeguarded Newton in [lo, hi] (f(lo), f(hi) of opposite signs), Brent when Newton stalls.
Refined RefineInBracket(Shooter& shooter, const LadderProblem& p, const LadderOptions& o, double lo, double hi,
                        double flo, double fhi, double guess) {
  Refined out;
  double omega = guess;
  int newton_failures = 0;
  double previous = std::numeric_limits<double>::infinity();
  bool expect_convergence = false;
  for (int it = 1; it <= o.max_iterations; ++it) {
    out.iterations = it;
    // The first step, from the bracket's secant estimate, needs no more accuracy than the
    // scan's; the tight tolerance is spent on the steps that decide convergence.
    const bool coarse = it == 1 && o.scan_rtol > o.rtol;
    // After a small step in the quadratic regime the next point is expected to pass: confirm it
    // without sensitivities, and only pay for them if it does not.
    Residual r = EvaluateResidual(shooter, p, omega, coarse ? o.scan_rtol : o.rtol, coarse ? o.scan_rtol : o.atol,
                                  !expect_convergence);
    if (r.ok && expect_convergence) {
      const bool passes = std::abs(r.value) <= o.residual_tolerance ||
                          (std::abs(r.value) <= 100.0 * o.rtol && std::abs(r.value) > 0.5 * previous);
      if (!passes) r = EvaluateResidual(shooter, p, omega, o.rtol, o.atol, true);
    }
    expect_convergence = false;
    if (!r.ok) break;
    out.omega = omega;
    out.residual = r.value;
    const bool at_noise_floor = std::abs(r.value) <= 100.0 * o.rtol && std::abs(r.value) > 0.5 * previous;
    if (!coarse && (std::abs(r.value) <= o.residual_tolerance || at_noise_floor)) {
      out.converged = true;
      return out;
    }
    previous = std::abs(r.value);
    // A loose residual may have the wrong sign near the root: only accurate ones shrink the
    // bracket, else the root could fall outside it.
    if (!coarse) {
      if ((r.value > 0.0) == (fhi > 0.0)) {
        hi = omega;
        fhi = r.value;
      } else {
        lo = omega;
        flo = r.value;
      }
    }
    double next = std::isfinite(r.derivative) && r.derivative != 0.0 ? omega - r.value / r.derivative : kNaN;
    if (!(next > std::min(lo, hi) && next < std::max(lo, hi))) {
      if (++newton_failures >= 2) break;
      next = 0.5 * (lo + hi);
    }
    if (!coarse && std::abs(next - omega) <= o.omega_tolerance * omega) {
      out.omega = next;
      out.converged = true;  // the step is below the tolerance; the residual is at its noise floor
      return out;
    }
    expect_convergence = !coarse && std::abs(next - omega) <= 1e-5 * omega;
    omega = next;
  }
  // Fallback: Brent on the current bracket (derivative-free).
  auto f = [&](double w, bool& ok) {
    const Residual r = EvaluateResidual(shooter, p, w, o.rtol, o.atol, false);
    ok = r.ok;
    return r.value;
  };
  bool ok_lo = true, ok_hi = true;
  flo = f(lo, ok_lo);
  fhi = f(hi, ok_hi);
  if (!ok_lo || !ok_hi || (flo > 0.0) == (fhi > 0.0)) return out;
  int brent_iterations = 0;
  double root = kNaN, froot = kNaN;
  out.converged = Brent(f, lo, hi, flo, fhi, o.omega_tolerance * hi, o.residual_tolerance, o.max_iterations, root,
                        froot, brent_iterations);
  out.iterations += brent_iterations;
  out.omega = root;
  out.residual = froot;
  return out;
}

// Capture condition: Newton on (ω, t_c) with p(t_c; ω) = bar.
Refined RefineCapture(Shooter& shooter, const LadderProblem& p, const LadderOptions& o, double omega_guess,
                      double& capture_time) {
  Refined out;
  double omega = omega_guess;
  double t_c = M_PI / omega;
  double previous_norm = std::numeric_limits<double>::infinity();
  double damping = 1.0;
  Vector2 last_step = Vector2::Zero();
  for (int it = 1; it <= o.max_iterations; ++it) {
    out.iterations = it;
    const Shot shot = shooter.Run(omega, t_c, o.rtol, o.atol, true, 0.0);
    if (!shot.ok || !shot.result.sensitivity_valid) break;
    const Vector2 offset = model::GripperPosition(p.plant, shot.x.head<2>()) - shooter.Bar();
    const double norm = offset.norm();
    if (norm > previous_norm && damping > 1.0 / 64.0) {
      // Backtrack: halve the last step from the last accepted point.
      damping *= 0.5;
      omega = out.omega + damping * last_step[0];
      t_c = capture_time + damping * last_step[1];
      continue;
    }
    out.omega = omega;
    out.residual = norm;
    capture_time = t_c;
    previous_norm = norm;
    damping = 1.0;
    if (norm <= o.residual_tolerance) {
      out.converged = true;
      return out;
    }
    const model::Matrix2 jp = model::GripperJacobian(p.plant, shot.x.head<2>());
    model::Matrix2 jac;
    jac.col(0) = jp * shot.dx_domega.head<2>();  // ∂p/∂ω at fixed t
    jac.col(1) = jp * shot.x.tail<2>();                          // ∂p/∂t = gripper velocity
    const double det = jac(0, 0) * jac(1, 1) - jac(0, 1) * jac(1, 0);
    if (!(std::abs(det) > 0.0)) break;
    const Vector2 step(-(jac(1, 1) * offset[0] - jac(0, 1) * offset[1]) / det,
                       -(-jac(1, 0) * offset[0] + jac(0, 0) * offset[1]) / det);
    if (!std::isfinite(step[0]) || !std::isfinite(step[1])) break;
    last_step = step;
    omega += step[0];
    t_c += step[1];
    if (!(omega > 0.0) || !(t_c > 0.0)) break;
    if (std::abs(step[0]) <= o.omega_tolerance * omega && std::abs(step[1]) <= o.omega_tolerance * t_c) {
      out.converged = true;
      out.omega = omega;
      capture_time = t_c;
      return out;
    }
  }
  return out;
}

// Runs the whole swing with a root and fills in the physical checks and the arrival report.
LadderRoot CheckRoot(Shooter& shooter, const LadderProblem& p, const LadderOptions& o, double omega,
                     double arrival_time, double tolerance, Shot* keep) {
  LadderRoot root;
  root.omega = omega;
  // 250 samples per second resolve the elbow's zero crossings (it passes straight in ~0.1 s).
  Shot shot = shooter.Run(omega, arrival_time, tolerance, tolerance, false, 250.0);
  if (!shot.ok) {
    root.verdict = RootVerdict::kSimulationFailed;
    root.rejection = "the swing simulation failed";
    return root;
  }
  int crossings = 0;
  double max_theta2 = 0.0;
  const auto& traj = shot.result.trajectory;
  for (std::size_t i = 0; i < traj.size(); ++i) {
    max_theta2 = std::max(max_theta2, std::abs(traj[i].x[1]));
    if (i > 0 && (traj[i].x[1] > 0.0) != (traj[i - 1].x[1] > 0.0)) ++crossings;
  }
  const Vector2 gripper = model::GripperPosition(p.plant, shot.x.head<2>());
  root.capture_error = (gripper - shooter.Bar()).norm();
  root.arrival_speed = model::GripperVelocity(p.plant, shot.x).norm();
  if (max_theta2 >= M_PI) {
    root.verdict = RootVerdict::kElbowWraps;
    root.rejection = fmt::format("the elbow wraps round (|theta2| reaches {:.3f} rad)", max_theta2);
  } else if (crossings != 1) {
    root.verdict = RootVerdict::kElbowCrossings;
    root.rejection = fmt::format("the elbow passes straight {} times, not once", crossings);
  } else if (!(shot.x[1] > 0.0)) {
    root.verdict = RootVerdict::kNotMirrored;
    root.rejection = "the swing does not end with the elbow mirrored (theta2 <= 0)";
  } else if (root.arrival_speed > p.max_arrival_speed) {
    root.verdict = RootVerdict::kFastArrival;
    root.rejection = fmt::format("the gripper arrives at {:.3f} m/s, faster than it catches (capture.max_speed {} m/s)",
                                 root.arrival_speed, p.max_arrival_speed);
  } else if (o.require_within_limits &&
             (shot.result.peak_voltage > p.limits.voltage || shot.result.peak_elbow_speed > p.limits.elbow_speed)) {
    root.verdict = RootVerdict::kBeyondLimits;
    root.rejection = fmt::format("the swing needs |v_r| {:.3g} V and |theta2_dot| {:.3g} rad/s, beyond the drive's limits "
                                 "({} V, {:.4g} rad/s)",
                                 shot.result.peak_voltage, shot.result.peak_elbow_speed, p.limits.voltage,
                                 p.limits.elbow_speed);
  } else {
    root.verdict = RootVerdict::kPhysical;
    root.physical = true;
  }
  if (keep) *keep = std::move(shot);
  return root;
}

}  // namespace

ShootingEvaluation EvaluateLadderResidual(const LadderProblem& problem, double omega, double rtol, double atol,
                                          bool with_derivative) {
  SolverReport scratch;
  Shooter shooter(problem, scratch);
  const Residual r = EvaluateResidual(shooter, problem, omega, rtol, atol, with_derivative);
  ShootingEvaluation e;
  e.ok = r.ok;
  e.residual = r.value;
  e.derivative = r.derivative;
  e.state = r.x;
  return e;
}

LadderProblem LadderProblemFor(const model::RobotModel& robot, double spacing, LadderCondition condition) {
  model::ValidateForTargetDynamics(robot.parameters, robot.source);
  LadderProblem p;
  p.plant = p.controller = robot.parameters;
  p.limits = robot.limits;
  p.SetLevel(spacing);
  p.condition = condition;
  return p;
}

double LadderProblem::Center() const noexcept {
  return world::SwingCenter(world::Swing::FromOffsets({}, {rear[0], rear[1]}, {target[0], target[1]}));
}

namespace {

// "d = 0.6 m" for the paper's ladder, else both bars relative to the pivot.
std::string DescribeBars(const LadderProblem& p) {
  if (p.Mirrored() && p.target[1] == 0.0) return fmt::format("d = {} m", FormatNumber(p.target[0]));
  return fmt::format("the bar at ({:.4g}, {:+.4g}) m from the pivot, starting from the bar at ({:.4g}, {:+.4g}) m",
                     p.target[0], p.target[1], p.rear[0], p.rear[1]);
}

// One solve of DesignLadder: a scan of a geometric ω grid, outward from the expected root (or
// across it all), each bracket pre-checked for being physical and refined, the best physical
// root kept with its swing.
class LadderSolver {
 public:
  LadderSolver(const LadderProblem& problem, const LadderOptions& options)
      : problem_(problem), options_(options), shooter_(problem, design_.report), scalar_(problem) {
    // The scalar condition used to bracket: capture brackets on the reach condition.
    if (problem.condition == LadderCondition::kCapture) scalar_.condition = LadderCondition::kReach;
    const double pendulum = model::StraightArmPendulumFrequency(problem.plant);
    omega_min_ = options.omega_min > 0.0 ? options.omega_min : 0.4 * pendulum;
    omega_max_ = options.omega_max > 0.0 ? options.omega_max : 2.5 * pendulum;
    if (!(omega_max_ > omega_min_)) throw InputError(kLadderProblemSource, "options.omega_max", "must exceed omega_min");
    n_ = options.scan_points;
    ratio_ = std::pow(omega_max_ / omega_min_, 1.0 / (n_ - 1));
    grid_value_.assign(static_cast<std::size_t>(n_), kNaN);
    grid_done_.assign(static_cast<std::size_t>(n_), 0);
    expected_ = options.omega_guess > 0.0 ? options.omega_guess : 0.85 * pendulum;
  }

  LadderDesign Solve() {
    for (const int i : GridOrder()) {
      for (const Bracket& b : EvaluateGrid(i)) Consider(b);
      if (best_ >= 0 && !options_.all_roots) break;
    }
    if (best_ >= 0) {
      Accept();
    } else {
      Reject();
    }
    return std::move(design_);
  }

 private:
  // A bracket [lo, hi] of the scalar condition with its secant estimate of the root.
  struct Bracket {
    double lo, hi, flo, fhi, guess;
  };

  double GridOmega(int i) const { return omega_min_ * std::pow(ratio_, i); }

  // Outward from the expected root, or plain order for all roots.
  std::vector<int> GridOrder() const {
    std::vector<int> order;
    if (options_.all_roots) {
      for (int i = 0; i < n_; ++i) order.push_back(i);
      return order;
    }
    const int center =
        std::clamp(static_cast<int>(std::lround(std::log(expected_ / omega_min_) / std::log(ratio_))), 0, n_ - 1);
    order.push_back(center);
    for (int k = 1; k < n_; ++k) {
      if (center + k < n_) order.push_back(center + k);
      if (center - k >= 0) order.push_back(center - k);
    }
    return order;
  }

  // Evaluates grid point i and returns the brackets it closes with its evaluated neighbours.
  std::vector<Bracket> EvaluateGrid(int i) {
    std::vector<Bracket> found;
    const double w = GridOmega(i);
    const Residual r = EvaluateResidual(shooter_, scalar_, w, options_.scan_rtol, options_.scan_rtol, false);
    const auto at = [](int k) { return static_cast<std::size_t>(k); };
    grid_done_[at(i)] = 1;
    grid_value_[at(i)] = r.ok ? r.value : kNaN;
    design_.scan.emplace_back(w, grid_value_[at(i)]);
    if (!r.ok) return found;
    if (std::abs(r.value) < std::abs(closest_residual_)) {
      closest_residual_ = r.value;
      closest_omega_ = w;
    }
    for (const int j : {i - 1, i + 1}) {
      if (j < 0 || j >= n_ || !grid_done_[at(j)]) continue;
      const double fj = grid_value_[at(j)];
      if (!std::isfinite(fj) || (fj > 0.0) == (r.value > 0.0)) continue;
      const int lo = std::min(i, j), hi = std::max(i, j);
      const double flo = grid_value_[at(lo)], fhi = grid_value_[at(hi)];
      const double wlo = GridOmega(lo), whi = GridOmega(hi);
      found.push_back({wlo, whi, flo, fhi, wlo - flo * (whi - wlo) / (fhi - flo)});
    }
    return found;
  }

  // Refines one bracket if its estimate looks physical; returns the checked root.
  LadderRoot SolveBracket(const Bracket& b, Shot* keep, double* arrival_out) {
    SolverReport& report = design_.report;
    LadderRoot pre = CheckRoot(shooter_, problem_, options_, b.guess, M_PI / b.guess, options_.scan_rtol, nullptr);
    if (!pre.physical) return pre;  // reported with the scan's estimate, not refined
    const Refined refined = RefineInBracket(shooter_, scalar_, options_, b.lo, b.hi, b.flo, b.fhi, b.guess);
    report.iterations += refined.iterations;
    if (!refined.converged) {
      LadderRoot failed;
      failed.omega = refined.omega;
      failed.verdict = RootVerdict::kRefinementFailed;
      failed.rejection = "the refinement did not converge";
      return failed;
    }
    double omega = refined.omega;
    double arrival = M_PI / omega;
    double residual = refined.residual;
    if (problem_.condition == LadderCondition::kCapture) {
      const Refined capture = RefineCapture(shooter_, problem_, options_, omega, arrival);
      report.iterations += capture.iterations;
      if (!capture.converged) {
        LadderRoot failed;
        failed.omega = omega;
        failed.verdict = RootVerdict::kNoCapture;
        failed.rejection = "the capture refinement of (omega, t_c) found no capture near this root";
        return failed;
      }
      omega = capture.omega;
      residual = capture.residual;
    }
    LadderRoot root = CheckRoot(shooter_, problem_, options_, omega, arrival, options_.rtol, keep);
    root.converged = true;
    *arrival_out = arrival;
    if (root.physical) report.residual = residual;
    return root;
  }

  // How far a root is from an ideal catch: the arrival miss and speed, scaled by d and ω·d.
  double Score(const LadderRoot& r) const {
    return r.capture_error / problem_.Distance() + r.arrival_speed / (r.omega * problem_.Distance());
  }

  void Consider(const Bracket& b) {
    Shot shot;
    double arrival = 0.0;
    const double residual_before = design_.report.residual;
    LadderRoot root = SolveBracket(b, &shot, &arrival);
    design_.roots.push_back(root);
    if (root.physical && (best_ < 0 || Score(root) < Score(design_.roots[static_cast<std::size_t>(best_)]))) {
      best_ = static_cast<int>(design_.roots.size()) - 1;
      best_shot_ = std::move(shot);
      best_arrival_ = arrival;
    } else {
      design_.report.residual = residual_before;
    }
  }

  void Accept() {
    const LadderRoot& chosen = design_.roots[static_cast<std::size_t>(best_)];
    design_.omega = chosen.omega;
    design_.arrival_time = best_arrival_;
    design_.locomotion_time = M_PI / design_.omega;
    design_.capture_error = chosen.capture_error;
    design_.arrival_speed = chosen.arrival_speed;
    design_.arrival_state = best_shot_.x;
    design_.peak_voltage = best_shot_.result.peak_voltage;
    design_.peak_elbow_speed = best_shot_.result.peak_elbow_speed;
    design_.within_limits = design_.peak_voltage <= problem_.limits.voltage &&
                            design_.peak_elbow_speed <= problem_.limits.elbow_speed;
    design_.report.status = SolverStatus::kConverged;
    design_.report.message = fmt::format("{} condition met at omega = {:.10g} rad/s",
                                         LadderConditionName(problem_.condition), design_.omega);
  }

  void Reject() {
    bool refinement_failed = false;
    for (const LadderRoot& r : design_.roots) refinement_failed = refinement_failed || r.verdict == RootVerdict::kRefinementFailed;
    design_.report.status = refinement_failed ? SolverStatus::kMaxIterations : SolverStatus::kNoSolution;
    design_.closest_omega = closest_omega_;
    design_.closest_residual = closest_residual_;
    design_.report.message = fmt::format(
        "no physical solution for {} with omega in [{:.4g}, {:.4g}] rad/s ({} roots, none physical); "
        "the scan came closest at omega = {:.4g} rad/s with residual {:.3g}",
        DescribeBars(problem_), omega_min_, omega_max_, design_.roots.size(), closest_omega_, closest_residual_);
  }

  const LadderProblem& problem_;
  const LadderOptions& options_;
  LadderDesign design_;
  Shooter shooter_;
  LadderProblem scalar_;
  double omega_min_ = 0.0, omega_max_ = 0.0, ratio_ = 1.0, expected_ = 0.0;
  int n_ = 0;
  std::vector<double> grid_value_;
  std::vector<char> grid_done_;
  double closest_omega_ = kNaN, closest_residual_ = std::numeric_limits<double>::infinity();
  Shot best_shot_;
  double best_arrival_ = 0.0;
  int best_ = -1;
};

}  // namespace

LadderDesign DesignLadder(const LadderProblem& problem, const LadderOptions& options) {
  if (!model::Reachable(problem.plant, problem.target) || !(problem.target[0] > 0.0)) {
    throw InputError(kLadderProblemSource, "target",
                     fmt::format("({}, {}) m: expected a bar ahead (x > 0) within l1 + l2 = {} m of the pivot",
                                 FormatNumber(problem.target[0]), FormatNumber(problem.target[1]),
                                 FormatNumber(problem.plant.l1 + problem.plant.l2)));
  }
  if (!model::Reachable(problem.plant, problem.rear) || !(problem.rear[0] < 0.0)) {
    throw InputError(kLadderProblemSource, "rear",
                     fmt::format("({}, {}) m: expected a bar behind (x < 0) within l1 + l2 = {} m of the pivot",
                                 FormatNumber(problem.rear[0]), FormatNumber(problem.rear[1]),
                                 FormatNumber(problem.plant.l1 + problem.plant.l2)));
  }
  if (problem.condition == LadderCondition::kSymmetric && !problem.Mirrored()) {
    throw InputError(kLadderProblemSource, "condition",
                     "the symmetric orbit needs the rear bar to mirror the bar ahead; use reach or capture");
  }
  if (!(problem.max_arrival_speed > 0.0)) {
    throw InputError(kLadderProblemSource, "max_arrival_speed", "must be > 0 m/s");
  }
  if (!(options.rtol > 0.0) || !(options.atol > 0.0) || !(options.scan_rtol > 0.0) || options.scan_points < 2 ||
      options.max_iterations < 1) {
    throw InputError(kLadderProblemSource, "options", "tolerances must be > 0, scan_points >= 2, max_iterations >= 1");
  }
  const auto start = std::chrono::steady_clock::now();
  LadderDesign design = LadderSolver(problem, options).Solve();
  design.report.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return design;
}

std::vector<LadderDesign> DesignLadderFamily(const LadderProblem& problem, const std::vector<double>& spacings,
                                             const LadderOptions& options, const FamilyProgress& progress) {
  std::vector<LadderDesign> out;
  out.reserve(spacings.size());
  LadderProblem p = problem;
  LadderOptions o = options;
  o.require_within_limits = false;  // a curve of ω(d): designs beyond the limits are flagged, not dropped
  for (const double d : spacings) {
    p.SetLevel(d);
    out.push_back(DesignLadder(p, o));
    if (out.back().report.converged()) o.omega_guess = out.back().omega;
    if (progress) progress(out.size() - 1, out.back());
  }
  return out;
}

}  // namespace brachio::design
