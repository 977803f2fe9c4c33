#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/control/voltage_source.h"
#include "brachio/design/optimizers.h"
#include "brachio/design/swingup.h"
#include "brachio/sim/simulator.h"

namespace brachio::design {

double SwingUpTimeObjective(const SwingUpProblem& p, const SwingUpEvaluation& e) noexcept {
  if (e.capture_consistent) return e.capture_time;
  double penalty = p.horizon + 1.0 + 10.0 * std::min(e.min_miss, 10.0) / p.spacing;
  if (e.captured) penalty += 1.0;  // captured only by exceeding a limit
  return std::isfinite(penalty) ? penalty : p.horizon + 1e3;
}

namespace {

// ∂ṗ/∂q for ṗ = J(q) q̇ (columns θ1, θ2).
model::Matrix2 VelocityPositionJacobian(const model::Parameters& p, const model::State& x) {
  const double a = x[0] + x[1];
  const double w12 = x[2] + x[3];
  const model::Vector2 v = model::GripperVelocity(p, x);
  model::Matrix2 m;
  m << -v[1], -p.l2 * std::sin(a) * w12, v[0], p.l2 * std::cos(a) * w12;
  return m;
}

}  // namespace

bool EvaluateCaptureConstraint(const SwingUpProblem& p, double ke, double ratio, double t_c, int side,
                               CaptureConstraint& out) {
  if (!(t_c > 0.0) || !(ke > 0.0) || !(ratio > 0.0)) return false;
  const model::Vector2 bar(side >= 0 ? p.spacing : -p.spacing, 0.0);
  // Both sensitivities, ∂x/∂K_e and ∂x/∂Ē*, integrated with the state in one dopri5 solve.
  model::State x0;
  const std::shared_ptr<const control::VoltageSource> source = SwingUpSource(p, ke, ratio, x0);
  sim::SimulationOptions o;
  o.t_final = t_c;
  o.output_rate = 0.0;
  o.integrator.rtol = o.integrator.atol = p.rtol;
  o.stop_at_joint_limit = false;
  o.sensitivity_parameters = {control::TargetDynamicsLaw::kKe, control::TargetDynamicsLaw::kEnergyTarget};
  const sim::SimulationResult r = sim::Simulate(p.plant, *source, x0, o);
  if (!r.ok() || r.t_end < t_c * (1.0 - 1e-12) || !r.sensitivity_valid) return false;
  const model::State& x_end = r.final_state;
  const model::State& s_ke = r.final_sensitivity[0];
  const model::State& s_energy = r.final_sensitivity[1];
  const double voltage_end = source->Voltage(t_c, x_end, model::VelocitySign(x_end));
  const double energy_nominal = control::NominalPseudoEnergy(p.omega);  // dE*/dR
  const model::Matrix2 j = model::GripperJacobian(p.plant, x_end.head<2>());
  const model::Matrix2 dv_dq = VelocityPositionJacobian(p.plant, x_end);
  out.offset = model::GripperPosition(p.plant, x_end.head<2>()) - bar;
  out.d_ke = j * s_ke.head<2>();
  out.d_ratio = j * s_energy.head<2>() * energy_nominal;
  out.velocity = j * x_end.tail<2>();
  out.dvelocity.col(0) = dv_dq * s_ke.head<2>() + j * s_ke.tail<2>();
  out.dvelocity.col(1) = (dv_dq * s_energy.head<2>() + j * s_energy.tail<2>()) * energy_nominal;
  const model::Vector2 qddot = model::ForwardDynamics(p.plant, x_end, voltage_end, model::VelocitySign(x_end));
  out.acceleration = j * qddot + dv_dq * x_end.tail<2>();
  return std::isfinite(out.offset.squaredNorm()) && std::isfinite(out.d_ke.squaredNorm()) &&
         std::isfinite(out.d_ratio.squaredNorm());
}

bool EvaluateRolloutPeaks(const SwingUpProblem& p, double ke, double ratio, double t_c, RolloutPeaks& out) {
  if (!(t_c > 0.0) || !(ke > 0.0) || !(ratio > 0.0)) return false;
  model::State x0;
  const std::shared_ptr<const control::VoltageSource> source = SwingUpSource(p, ke, ratio, x0);
  sim::SimulationOptions o;
  o.t_final = t_c;
  o.output_rate = kPeakSampleRate;
  o.integrator.rtol = o.integrator.atol = p.rtol;
  o.stop_at_joint_limit = false;
  const sim::SimulationResult r = sim::Simulate(p.plant, *source, x0, o);
  if (!r.ok() || r.t_end < t_c * (1.0 - 1e-12) || r.trajectory.size() < 3) return false;
  const std::vector<sim::Sample>& s = r.trajectory;
  // The largest sample, or the vertex of the parabola through a local maximum and its two
  // neighbours on the uniform grid (the last sample, at t_c exactly, is off the grid).
  const auto peak = [&](auto value) {
    double best = std::max(value(s.front()), value(s.back()));
    for (std::size_t k = 1; k + 1 < s.size(); ++k) {
      const double a = value(s[k - 1]), b = value(s[k]), c = value(s[k + 1]);
      best = std::max(best, b);
      const double curvature = 2.0 * b - a - c;
      if (k + 2 < s.size() && b >= a && b >= c && curvature > 0.0) {
        best = std::max(best, b + (c - a) * (c - a) / (8.0 * curvature));
      }
    }
    return best;
  };
  out.voltage = peak([](const sim::Sample& x) { return std::abs(x.voltage); });
  out.elbow_speed = peak([](const sim::Sample& x) { return std::abs(x.x[3]); });
  return std::isfinite(out.voltage) && std::isfinite(out.elbow_speed);
}

namespace {

// (K_e, R, t_c) with gripper(t_c) = bar; minimise t_c, or |ṗ(t_c)|² for a soft catch; subject
// to the drive limits with the problem's margin, g = peak / (margin · limit) − 1 ≤ 0 for the
// voltage and the elbow speed over [0, t_c] (EvaluateRolloutPeaks), their gradients by central
// differences in K_e and R and t_c (7 rollouts without sensitivities per evaluation).
class CaptureNlp final : public SmallNlp {
 public:
  CaptureNlp(const SwingUpProblem& p, int side, bool minimise_speed)
      : p_(p), side_(side), minimise_speed_(minimise_speed) {}
  int variables() const override { return 3; }
  int constraints() const override { return 4; }
  int inequality_constraints() const override { return 2; }
  bool Evaluate(const double* x, double& f, double* grad_f, double* g, double* jac) override {
    CaptureConstraint c;
    ++evaluations;
    if (!EvaluateCaptureConstraint(p_, x[0], x[1], x[2], side_, c)) return false;
    if (minimise_speed_) {
      f = c.velocity.squaredNorm();
      grad_f[0] = 2.0 * c.velocity.dot(c.dvelocity.col(0));
      grad_f[1] = 2.0 * c.velocity.dot(c.dvelocity.col(1));
      grad_f[2] = 2.0 * c.velocity.dot(c.acceleration);
    } else {
      f = x[2];
      grad_f[0] = grad_f[1] = 0.0;
      grad_f[2] = 1.0;
    }
    for (int k = 0; k < 2; ++k) {
      g[k] = c.offset[k];
      jac[3 * k + 0] = c.d_ke[k];
      jac[3 * k + 1] = c.d_ratio[k];
      jac[3 * k + 2] = c.velocity[k];
    }
    double limit[2];
    if (!LimitConstraints(x, limit)) return false;
    g[2] = limit[0];
    g[3] = limit[1];
    for (int i = 0; i < 3; ++i) {
      double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
      xp[i] += kDifferenceStep[i];
      xm[i] -= kDifferenceStep[i];
      double gp[2], gm[2];
      if (!LimitConstraints(xp, gp) || !LimitConstraints(xm, gm)) return false;
      for (int k = 0; k < 2; ++k) jac[3 * (2 + k) + i] = (gp[k] - gm[k]) / (2.0 * kDifferenceStep[i]);
    }
    return true;
  }
  // g of the two limits at x: peak / (margin · limit) − 1.
  bool LimitConstraints(const double* x, double* g) {
    RolloutPeaks peaks;
    ++rollouts;
    if (!EvaluateRolloutPeaks(p_, x[0], x[1], x[2], peaks)) return false;
    g[0] = peaks.voltage / (p_.limit_margin * p_.limits.voltage) - 1.0;
    g[1] = peaks.elbow_speed / (p_.limit_margin * p_.limits.elbow_speed) - 1.0;
    return true;
  }
  int evaluations = 0;
  int rollouts = 0;  ///< of the limit constraints

 private:
  static constexpr double kDifferenceStep[3] = {1e-5, 1e-5, 1e-5};  // K_e s/rad², R, t_c s
  const SwingUpProblem& p_;
  int side_;
  bool minimise_speed_;
};

struct Searcher {
  const SwingUpProblem& base;
  const SwingUpSearchOptions& options;
  int rollouts = 0;

  SwingUpEvaluation Evaluate(double ke, double ratio) {
    SwingUpProblem p = base;
    p.ke = ke;
    p.energy_ratio = ratio;
    ++rollouts;
    return EvaluateSwingUp(p);
  }
  // Normalised coordinates: the box maps to the unit square.
  double KeOf(double u) const { return options.ke_min + u * (options.ke_max - options.ke_min); }
  double RatioOf(double v) const { return options.ratio_min + v * (options.ratio_max - options.ratio_min); }

  // The smallest normalised distance, over 8 directions, at which a design stops capturing
  // (probed at radii 0.02·2^k up to 0.16, then one bisection). 0.16 when none fails.
  double Margin(double u, double v) {
    static constexpr double kMax = 0.16;
    double radii[8];
    auto probe = [&](int k) {
      const double angle = M_PI * k / 4.0;
      double good = 0.0, bad = -1.0;
      for (double r = 0.02; r <= kMax + 1e-12; r *= 2.0) {
        const double uu = u + r * std::cos(angle), vv = v + r * std::sin(angle);
        const bool inside = uu >= 0.0 && uu <= 1.0 && vv >= 0.0 && vv <= 1.0;
        SwingUpProblem p = base;
        p.ke = KeOf(std::clamp(uu, 0.0, 1.0));
        p.energy_ratio = RatioOf(std::clamp(vv, 0.0, 1.0));
        if (!inside || !EvaluateSwingUp(p).capture_consistent) {
          bad = r;
          break;
        }
        good = r;
      }
      if (bad < 0.0) {
        radii[k] = kMax;
        return;
      }
      const double mid = 0.5 * (good + bad);
      SwingUpProblem p = base;
      p.ke = KeOf(std::clamp(u + mid * std::cos(M_PI * k / 4.0), 0.0, 1.0));
      p.energy_ratio = RatioOf(std::clamp(v + mid * std::sin(M_PI * k / 4.0), 0.0, 1.0));
      radii[k] = EvaluateSwingUp(p).capture_consistent ? mid : good;
    };
    std::vector<std::thread> pool;
    const int workers = std::max(1, std::min(options.threads, 8));
    for (int w = 1; w < workers; ++w) {
      pool.emplace_back([&, w] {
        for (int k = w; k < 8; k += workers) probe(k);
      });
    }
    for (int k = 0; k < 8; k += workers) probe(k);
    for (auto& t : pool) t.join();
    rollouts += 8 * 5;  // an upper bound of the probes' rollouts
    return *std::min_element(radii, radii + 8);
  }

  double Objective(const std::vector<double>& z) {
    const double ke = KeOf(z[0]), ratio = RatioOf(z[1]);
    const SwingUpEvaluation e = Evaluate(ke, ratio);
    const double time = SwingUpTimeObjective(base, e);
    if (options.objective == SwingUpObjective::kTime || !e.capture_consistent) {
      return options.objective == SwingUpObjective::kTime ? time : 1.0 + time / base.horizon;
    }
    return -Margin(z[0], z[1]);  // capture-consistent designs all score below 0
  }
};

double ObjectiveTrampoline(void* searcher, const std::vector<double>& z) {
  return static_cast<Searcher*>(searcher)->Objective(z);
}

}  // namespace

SwingUpDesign EvaluateSwingUpDesign(const SwingUpProblem& p) {
  const auto start = std::chrono::steady_clock::now();
  SwingUpDesign d;
  d.ke = p.ke;
  d.energy_ratio = p.energy_ratio;
  d.evaluation = EvaluateSwingUp(p);
  d.rollouts = 1;
  d.report.status = d.evaluation.capture_consistent ? SolverStatus::kConverged : SolverStatus::kNoSolution;
  d.report.message = d.evaluation.capture_consistent ? "the design captures the bar within the limits"
                                                     : "the design is not capture-consistent";
  d.report.residual = d.evaluation.min_miss;
  d.report.simulations = 1;
  d.report.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return d;
}

namespace {

// The Ipopt refinement of a capture-consistent design of the search, in place (d.ke,
// d.energy_ratio and d.evaluation are the searched design; d.refinement and, when Ipopt's design
// is kept, the exact capture and the limit constraints are filled in).
void Refine(const SwingUpProblem& base, const SwingUpSearchOptions& options, Searcher& searcher, SwingUpDesign& d) {
  d.refinement.status = SolverStatus::kNumericalFailure;
  d.refinement.message = "not run";
  if (!d.evaluation.capture_consistent || !options.refine) return;
  // Start at the closest approach that follows the capture (the gripper entered the tolerance
  // circle there and is about to pass the bar).
  double t_guess = d.evaluation.capture_time + base.tolerance / std::max(d.evaluation.capture_speed, 1e-3);
  t_guess = std::min(t_guess, base.horizon);
  const bool soft = options.objective == SwingUpObjective::kMargin;
  // Stay near the searched design: the NLP carries the capture constraint and the drive limits
  // with the problem's margin, but not which swing first touches the tolerance, which the
  // search's rollouts respected. Boxes of ±5 %, ±1.5 % and ±0.5 % of the ranges are tried in
  // turn; the first whose exact-capture design is still capture-consistent on the same side
  // is kept.
  for (const double fraction : {0.05, 0.015, 0.005}) {
    CaptureNlp nlp(base, d.evaluation.side, soft);
    std::vector<double> x = {d.ke, d.energy_ratio, t_guess};
    const double ke_span = fraction * (options.ke_max - options.ke_min);
    const double r_span = fraction * (options.ratio_max - options.ratio_min);
    const std::vector<double> lo = {std::max(options.ke_min, d.ke - ke_span),
                                    std::max(options.ratio_min, d.energy_ratio - r_span), std::max(0.05, 0.5 * t_guess)};
    const std::vector<double> hi = {std::min(options.ke_max, d.ke + ke_span),
                                    std::min(options.ratio_max, d.energy_ratio + r_span), std::min(base.horizon, 1.5 * t_guess)};
    IpoptConstraints final_constraints;
    d.refinement = SolveWithIpopt(nlp, x, lo, hi, IpoptOptions{}, &final_constraints);
    searcher.rollouts += 2 * nlp.evaluations + nlp.rollouts;
    if (!d.refinement.converged()) continue;
    CaptureConstraint c;
    if (!EvaluateCaptureConstraint(base, x[0], x[1], x[2], d.evaluation.side, c)) continue;
    const SwingUpEvaluation refined = searcher.Evaluate(x[0], x[1]);
    if (refined.capture_consistent && refined.side == d.evaluation.side) {
      d.ke = x[0];
      d.energy_ratio = x[1];
      d.evaluation = refined;
      d.refined = true;
      d.exact_capture_time = x[2];
      d.exact_capture_error = c.offset.norm();
      if (final_constraints.values.size() == 4 && final_constraints.multipliers.size() == 4) {
        for (int k = 0; k < 2; ++k) {
          LimitConstraint& l = k == 0 ? d.voltage_constraint : d.elbow_speed_constraint;
          l.value = final_constraints.values[2 + static_cast<std::size_t>(k)];
          l.multiplier = final_constraints.multipliers[2 + static_cast<std::size_t>(k)];
          l.active = l.value > -kActiveConstraint;
        }
      }
      d.refinement.message += fmt::format(" (box ±{:g} % of the ranges)", 100.0 * fraction);
      break;
    }
    d.refinement.message += fmt::format(
        "; but the rollout with the refined gains (K_e {:.6g}, R {:.6g}) {}", x[0], x[1],
        !refined.captured ? fmt::format("does not capture (closest {:.3g} m)", refined.min_miss)
        : refined.side != d.evaluation.side ? "first captures the other bar"
                                             : "exceeds a limit");
  }
  if (!d.refined) d.refinement.message += "; the search's design is kept";
}

// Polished designs this close to the best polished one in capture time (relative) are refined too.
constexpr double kRefineWindow = 0.01;

// Whether candidate a is a better result of the search than b: capture-consistent first, then
// the objective (the time objective's score of the returned rollout; the margin).
bool Better(const SwingUpProblem& base, const SwingUpSearchOptions& options, const SwingUpDesign& a,
            const SwingUpDesign& b) {
  if (a.evaluation.capture_consistent != b.evaluation.capture_consistent) return a.evaluation.capture_consistent;
  if (options.objective == SwingUpObjective::kMargin && a.evaluation.capture_consistent) return a.margin > b.margin;
  return SwingUpTimeObjective(base, a.evaluation) < SwingUpTimeObjective(base, b.evaluation);
}

// The screen's starts: the fastest capture-consistent cells, none next to (8 neighbours) one
// already taken, so that each start lies in its own part of the feasible set.
std::vector<std::pair<std::size_t, std::size_t>> ScreenStarts(const CaptureMap& map, int count) {
  std::vector<std::pair<std::size_t, std::size_t>> cells;
  for (std::size_t i = 0; i < map.ke.size(); ++i) {
    for (std::size_t j = 0; j < map.energy_ratio.size(); ++j) {
      if (map.at(i, j).capture_consistent) cells.emplace_back(i, j);
    }
  }
  std::stable_sort(cells.begin(), cells.end(), [&](const auto& a, const auto& b) {
    return map.at(a.first, a.second).capture_time < map.at(b.first, b.second).capture_time;
  });
  std::vector<std::pair<std::size_t, std::size_t>> starts;
  for (const auto& c : cells) {
    if (static_cast<int>(starts.size()) >= count) break;
    const bool adjacent = std::any_of(starts.begin(), starts.end(), [&](const auto& s) {
      const auto far = [](std::size_t x, std::size_t y) { return (x > y ? x - y : y - x) > 1; };
      return !far(c.first, s.first) && !far(c.second, s.second);
    });
    if (!adjacent) starts.push_back(c);
  }
  return starts;
}

}  // namespace

namespace {

// The search's settings with the objective's defaults filled in: the screen's grid (0 × 0: no
// screen) and the evaluation budgets of the global pass and of each polish.
struct SearchPlan {
  bool margin = false;  // the margin objective (else time)
  int screen_ke = 0, screen_ratio = 0;
  bool screening = false;
  int global_budget = 0, local_budget = 0;
};

// Checks the search's bounds and screen and fills in the defaults. Throws InputError.
SearchPlan PlanSearch(const SwingUpSearchOptions& options) {
  if (!(options.ke_min > 0.0 && options.ke_max > options.ke_min && options.ratio_min > 0.0 &&
        options.ratio_max > options.ratio_min)) {
    throw InputError(kSwingUpProblemSource, "search bounds", "bounds must satisfy 0 < min < max");
  }
  SearchPlan plan;
  plan.margin = options.objective == SwingUpObjective::kMargin;
  plan.screen_ke = options.screen_ke >= 0 ? options.screen_ke : (plan.margin ? 0 : kScreenKe);
  plan.screen_ratio = options.screen_ratio >= 0 ? options.screen_ratio : (plan.margin ? 0 : kScreenRatio);
  plan.screening = plan.screen_ke > 0 || plan.screen_ratio > 0;
  if (plan.screening && (plan.screen_ke < 2 || plan.screen_ratio < 2 || plan.screen_ke * plan.screen_ratio > 20000 ||
                         options.screen_starts < 1)) {
    throw InputError(kSwingUpProblemSource, "screen", "expected 2 to 20,000 cells on each axis's grid and at least one start");
  }
  plan.global_budget = options.global_evaluations > 0 ? options.global_evaluations : (plan.margin ? 120 : 400);
  plan.local_budget = options.local_evaluations > 0 ? options.local_evaluations : (plan.margin ? 30 : 80);
  return plan;
}

// Where the polishes start, in the unit box, with the names the report gives them: the global
// pass's point first, then the screen's cells.
struct SearchStarts {
  std::vector<std::vector<double>> points;
  std::vector<std::string> names;
  double cell_u = 0.0, cell_v = 0.0;  // a screen cell's size in the unit box (0: no screen)
};

const std::vector<double> kUnitLower = {0.0, 0.0}, kUnitUpper = {1.0, 1.0};

// The global pass (DIRECT-L over the whole unit box from its centre): the first start.
SolverReport GlobalPass(const BoxObjective& f, const SearchPlan& plan, const SwingUpSearchOptions& options,
                        SearchStarts& starts) {
  std::vector<double> z_global = {0.5, 0.5};
  double value = 0.0;
  SolverReport global =
      MinimizeBox(f, z_global, kUnitLower, kUnitUpper, BoxAlgorithm::kGlobalDirect, plan.global_budget, options.seed, &value);
  starts.points.push_back(z_global);
  starts.names.push_back("the global pass");
  return global;
}

// The screen: a capture map of the box (capture-consistent designs fill small islands of it,
// which DIRECT-L's evaluations can miss), its fastest cells the further starts. "not run"
// without a screen.
SolverReport Screen(const SwingUpProblem& base, const SwingUpSearchOptions& options, const SearchPlan& plan,
                    Searcher& searcher, SearchStarts& starts) {
  SolverReport screen;
  screen.status = SolverStatus::kNumericalFailure;
  screen.message = "not run";
  if (!plan.screening) return screen;
  const auto screen_start = std::chrono::steady_clock::now();
  std::vector<double> ke_grid, ratio_grid;
  for (int i = 0; i < plan.screen_ke; ++i) ke_grid.push_back(searcher.KeOf(static_cast<double>(i) / (plan.screen_ke - 1)));
  for (int j = 0; j < plan.screen_ratio; ++j) {
    ratio_grid.push_back(searcher.RatioOf(static_cast<double>(j) / (plan.screen_ratio - 1)));
  }
  const CaptureMap map = EvaluateCaptureMap(base, ke_grid, ratio_grid, options.threads, nullptr);
  searcher.rollouts += static_cast<int>(map.cells.size());
  starts.cell_u = 1.0 / (plan.screen_ke - 1);
  starts.cell_v = 1.0 / (plan.screen_ratio - 1);
  long consistent = 0;
  for (const SwingUpEvaluation& e : map.cells) consistent += e.capture_consistent ? 1 : 0;
  const auto cells = ScreenStarts(map, options.screen_starts);
  for (const auto& [i, j] : cells) {
    starts.points.push_back({static_cast<double>(i) * starts.cell_u, static_cast<double>(j) * starts.cell_v});
    starts.names.push_back(fmt::format("screen cell K_e {:.4g}, R {:.4g} ({:.4g} s)", ke_grid[i], ratio_grid[j],
                                       map.at(i, j).capture_time));
  }
  screen.status = consistent > 0 ? SolverStatus::kConverged : SolverStatus::kNoSolution;
  screen.iterations = screen.simulations = static_cast<int>(map.cells.size());
  screen.message = consistent > 0 ? fmt::format("{} x {} grid: {} capture-consistent cells, the fastest {:.4g} s; {} start{} from it",
                                                plan.screen_ke, plan.screen_ratio, consistent,
                                                map.at(cells.front().first, cells.front().second).capture_time,
                                                cells.size(), cells.size() == 1 ? "" : "s")
                                  : fmt::format("{} x {} grid: no capture-consistent cell", plan.screen_ke, plan.screen_ratio);
  screen.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - screen_start).count();
  return screen;
}

// From each start the local polish (Subplex over the whole box from the global pass's point,
// over the cells around it from a screen cell), in the order of the starts.
std::vector<SwingUpDesign> Polish(const BoxObjective& f, const SearchPlan& plan, const SwingUpSearchOptions& options,
                                  Searcher& searcher, const SearchStarts& starts) {
  std::vector<SwingUpDesign> polished;
  double value = 0.0;
  for (std::size_t k = 0; k < starts.points.size(); ++k) {
    SwingUpDesign c;
    std::vector<double> z = starts.points[k];
    std::vector<double> lower = kUnitLower, upper = kUnitUpper;
    if (k > 0) {
      lower = {std::max(0.0, z[0] - starts.cell_u), std::max(0.0, z[1] - starts.cell_v)};
      upper = {std::min(1.0, z[0] + starts.cell_u), std::min(1.0, z[1] + starts.cell_v)};
    }
    c.local = MinimizeBox(f, z, lower, upper, BoxAlgorithm::kLocalSubplex, plan.local_budget, options.seed, &value);
    c.ke = searcher.KeOf(z[0]);
    c.energy_ratio = searcher.RatioOf(z[1]);
    c.evaluation = searcher.Evaluate(c.ke, c.energy_ratio);
    if (plan.margin && c.evaluation.capture_consistent) c.margin = searcher.Margin(z[0], z[1]);
    c.start = starts.names[k];
    polished.push_back(std::move(c));
  }
  return polished;
}

// The Ipopt refinement (each costs ~100 times a polish's rollout) of the best polished design
// and of any other capture-consistent within kRefineWindow of its capture time, which the
// refinement's few per cent might reorder; the best result wins (ties: the earlier start).
// Two polishes that ended on the same design (to 0.1 % of the ranges) are refined once.
SwingUpDesign RefineAndChoose(const SwingUpProblem& base, const SwingUpSearchOptions& options, const SearchPlan& plan,
                              Searcher& searcher, std::vector<SwingUpDesign>& polished) {
  std::stable_sort(polished.begin(), polished.end(),
                   [&](const SwingUpDesign& a, const SwingUpDesign& b) { return Better(base, options, a, b); });
  SwingUpDesign d;
  std::vector<std::pair<double, double>> refined_from;
  for (std::size_t k = 0; k < polished.size(); ++k) {
    SwingUpDesign& c = polished[k];
    const bool near = k == 0 || (!plan.margin && c.evaluation.capture_consistent &&
                                 c.evaluation.capture_time <= polished[0].evaluation.capture_time * (1.0 + kRefineWindow));
    if (!near) break;
    const bool same = std::any_of(refined_from.begin(), refined_from.end(), [&](const auto& r) {
      return std::abs(r.first - c.ke) <= 1e-3 * (options.ke_max - options.ke_min) &&
             std::abs(r.second - c.energy_ratio) <= 1e-3 * (options.ratio_max - options.ratio_min);
    });
    if (same) continue;
    refined_from.emplace_back(c.ke, c.energy_ratio);
    Refine(base, options, searcher, c);
    if (k == 0 || Better(base, options, c, d)) d = c;
  }
  return d;
}

// The chosen design's overall report: status, residual and message, the counters summed over
// the search's stages, the wall time since `start`.
void ReportSearch(const SwingUpSearchOptions& options, const Searcher& searcher,
                  std::chrono::steady_clock::time_point start, SwingUpDesign& d) {
  d.rollouts = searcher.rollouts;
  d.report.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  d.report.simulations = searcher.rollouts;
  d.report.iterations = d.global.iterations + d.screen.iterations + d.local.iterations + d.refinement.iterations;
  if (d.evaluation.capture_consistent) {
    d.report.status = SolverStatus::kConverged;
    d.report.residual = d.refined ? d.exact_capture_error : d.evaluation.min_miss;
    d.report.message = d.refined ? "capture-consistent design, capture made exact by Ipopt"
                                 : "capture-consistent design (Ipopt refinement: " + d.refinement.message + ")";
  } else {
    d.report.status = SolverStatus::kNoSolution;
    d.report.residual = d.evaluation.min_miss;
    d.report.message = fmt::format("no capture-consistent design in K_e [{}, {}], R [{}, {}]; the best passes {:.4g} m from the bar",
                                   options.ke_min, options.ke_max, options.ratio_min, options.ratio_max,
                                   d.evaluation.min_miss);
  }
}

}  // namespace

SwingUpDesign SearchSwingUp(const SwingUpProblem& base, const SwingUpSearchOptions& options) {
  ValidateSwingUp(base);
  const SearchPlan plan = PlanSearch(options);
  const auto start = std::chrono::steady_clock::now();
  Searcher searcher{base, options};
  const BoxObjective f = [&searcher](const std::vector<double>& z) { return ObjectiveTrampoline(&searcher, z); };
  SearchStarts starts;
  const SolverReport global = GlobalPass(f, plan, options, starts);
  const SolverReport screen = Screen(base, options, plan, searcher, starts);
  std::vector<SwingUpDesign> polished = Polish(f, plan, options, searcher, starts);
  SwingUpDesign d = RefineAndChoose(base, options, plan, searcher, polished);
  d.global = global;
  d.screen = screen;
  d.starts = static_cast<int>(starts.points.size());
  ReportSearch(options, searcher, start, d);
  return d;
}

}  // namespace brachio::design
