// Identification, stage 2 (output error over windows of the logs, Levenberg–Marquardt), the fit errors, and
// Identify() itself. See identify.h.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "brachio/common/error.h"
#include "brachio/control/voltage_source.h"
#include "brachio/ident/identify.h"
#include "brachio/sim/simulator.h"
#include "ident_internal.h"
#include "levenberg_marquardt.h"

namespace brachio::ident {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using internal::Get;
using internal::Member;

// One multiple-shooting window: a stretch of one log segment, simulated from its own initial
// state with the logged input, compared with the logged angles at the log's own sample times.
struct ShootingWindow {
  const MotionLog* log = nullptr;
  std::size_t first = 0, last = 0;  // log samples [first, last] compared (first: the start)
  double t0 = 0.0, t1 = 0.0;        // s
  model::State x0 = model::State::Zero();  // from the smoothed log: as the sensors read it
  int arm = 0;                      // the arm holding the bar (ForArm)
};

// The window's initial state for the robot `p`: the smoothed log's less the sensor offsets of
// the arm that holds the bar.
model::State InitialState(const ShootingWindow& w, const model::Parameters& p) {
  const model::Parameters a = ForArm(p, w.arm);
  model::State x = w.x0;
  x[0] -= a.o1;
  x[1] -= a.o2;
  return x;
}

// Windows of about `length` s tiling each segment's smoothed interior; at most `max_windows`
// (longer windows when there would be more).
std::vector<ShootingWindow> MakeWindows(const std::vector<MotionLog>& logs, double half_width, double length, int max_windows) {
  double total = 0.0;
  for (const MotionLog& log : logs)
    for (const auto& [b, e] : log.segments) total += std::max(0.0, log.t[e - 1] - log.t[b] - 2.0 * half_width);
  if (total <= 0.0) return {};
  length = std::max(length, total / std::max(1, max_windows));
  std::vector<ShootingWindow> windows;
  for (const MotionLog& log : logs) {
    for (const auto& [b, e] : log.segments) {
      const SmoothedSegment s = Smooth(log, b, e, half_width);
      if (s.t.size() < 10) continue;
      const double start = s.t.front(), end = s.t.back();
      const int count = std::max(1, static_cast<int>(std::round((end - start) / length)));
      const double step = (end - start) / count;
      std::size_t k = 0;  // index into the smoothed samples
      for (int w = 0; w < count; ++w) {
        const double ta = start + w * step;
        const double tb = w + 1 == count ? end : start + (w + 1) * step;
        while (k + 1 < s.t.size() && s.t[k] < ta - 1e-12) ++k;
        ShootingWindow win;
        win.log = &log;
        win.arm = SegmentArm(log, b);
        win.t0 = s.t[k];
        win.x0 << s.q[k][0], s.q[k][1], s.qd[k][0], s.qd[k][1];
        win.first = static_cast<std::size_t>(std::lower_bound(log.t.begin(), log.t.end(), win.t0) - log.t.begin());
        std::size_t last = static_cast<std::size_t>(std::upper_bound(log.t.begin(), log.t.end(), tb + 1e-12) - log.t.begin());
        win.last = last == 0 ? 0 : last - 1;
        win.t1 = log.t[win.last];
        if (win.last > win.first + 3) windows.push_back(win);
      }
    }
  }
  return windows;
}

// The window's simulation at its log samples: angles (2 per sample).
struct WindowOutput {
  bool ok = false;
  std::vector<double> angles;  // θ1, θ2 at log samples first..last
};

// The window's input table, times from its start: the log's input held (a command) or linear (a
// measurement) between its samples, NaN inputs bridged by their neighbours, through the drive's
// lag Td (LaggedInput, from rest 10 Td or more before the window; exact at the table's times).
void InputTable(const ShootingWindow& w, double Td, std::vector<double>& times, std::vector<double>& inputs) {
  const MotionLog& log = *w.log;
  std::size_t from = w.first > 0 ? w.first - 1 : 0;
  if (Td > 0.0)
    from = static_cast<std::size_t>(std::lower_bound(log.t.begin(), log.t.end(), log.t[from] - 10.0 * Td) - log.t.begin());
  const std::size_t to = std::min(log.size() - 1, w.last + 1);
  for (std::size_t i = from; i <= to; ++i) {
    if (!std::isfinite(log.input[i])) continue;
    if (log.input_held && !times.empty()) {
      // Held: the previous value up to just before this sample.
      times.push_back(log.t[i] - w.t0 - 1e-9);
      inputs.push_back(inputs.back());
    }
    times.push_back(log.t[i] - w.t0);
    inputs.push_back(log.input[i]);
  }
  if (!(Td > 0.0)) return;
  inputs = LaggedInput(times, inputs, Td);
  // The lag's run-in before the window is not needed by the simulation.
  const double start = log.t[w.first > 0 ? w.first - 1 : 0] - w.t0 - 1e-6;
  const std::size_t keep = static_cast<std::size_t>(std::lower_bound(times.begin(), times.end(), start) - times.begin());
  times.erase(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(keep));
  inputs.erase(inputs.begin(), inputs.begin() + static_cast<std::ptrdiff_t>(keep));
}

// The robot `p` over the window from its physical state x0 (InitialState), held by the window's
// arm (ForArm): the angles as its sensors read them (θ + o) at the log's samples.
WindowOutput SimulateWindow(const ShootingWindow& w, const model::Parameters& p, const model::State& x0) {
  WindowOutput out;
  const MotionLog& log = *w.log;
  const model::Parameters plant = ForArm(p, w.arm);
  std::vector<double> times, inputs;
  InputTable(w, plant.Td, times, inputs);
  if (times.size() < 2) return out;
  std::shared_ptr<control::TableVoltage> source;
  try {
    source = std::make_shared<control::TableVoltage>(times, inputs, log.path);
  } catch (const InputError&) {
    return out;
  }
  sim::SimulationOptions options;
  options.t_final = w.t1 - w.t0;
  options.integrator.rtol = 1e-9;
  options.integrator.atol = 1e-10;
  options.stop_at_capture = false;
  options.stop_at_joint_limit = false;
  options.theta2_limit = 0.0;
  out.angles.reserve(2 * (w.last - w.first + 1));
  out.angles.push_back(x0[0] + plant.o1);
  out.angles.push_back(x0[1] + plant.o2);
  // One simulation over the window with dense samples (0.25 ms), interpolated at the log's own
  // times by cubic Hermite interpolation of each angle with its rate.
  options.output_rate = 4000.0;
  // The table already carries the lag: the simulated plant takes it as its torque.
  model::Parameters rigid = plant;
  rigid.Td = 0.0;
  const sim::SimulationResult r = sim::Simulate(rigid, *source, x0, options);
  if (!r.ok() || r.trajectory.size() < 2) return out;
  std::size_t k = 0;
  for (std::size_t i = w.first + 1; i <= w.last; ++i) {
    const double t = log.t[i] - w.t0;
    while (k + 2 < r.trajectory.size() && r.trajectory[k + 1].t < t) ++k;
    const sim::Sample& a = r.trajectory[k];
    const sim::Sample& b = r.trajectory[k + 1];
    const double h = b.t - a.t;
    const double s = h > 0 ? std::clamp((t - a.t) / h, 0.0, 1.0) : 0.0;
    const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
    const double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
    const double offset[2] = {plant.o1, plant.o2};
    for (int j = 0; j < 2; ++j)
      out.angles.push_back(h00 * a.x[j] + h10 * h * a.x[j + 2] + h01 * b.x[j] + h11 * h * b.x[j + 2] + offset[j]);
  }
  out.ok = true;
  for (double v : out.angles) out.ok = out.ok && std::isfinite(v);
  return out;
}

// Measurement noise of the angles: the RMS of the log about its smoothed curve, per joint.
Eigen::Vector2d AngleNoise(const std::vector<MotionLog>& logs, double half_width) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double count = 0.0;
  for (const MotionLog& log : logs)
    for (const auto& [b, e] : log.segments) {
      const SmoothedSegment s = Smooth(log, b, e, half_width);
      std::size_t i = b;
      for (std::size_t k = 0; k < s.t.size(); ++k) {
        while (i < e && log.t[i] < s.t[k]) ++i;
        if (i >= e) break;
        sum[0] += std::pow(log.theta1[i] - s.q[k][0], 2);
        sum[1] += std::pow(log.theta2[i] - s.q[k][1], 2);
        count += 1.0;
      }
    }
  Eigen::Vector2d sigma = count > 0 ? Eigen::Vector2d((sum / count).cwiseSqrt()) : Eigen::Vector2d(1e-3, 1e-3);
  return sigma.cwiseMax(Eigen::Vector2d(1e-5, 1e-5));
}

model::Parameters WithTorqueInput(model::Parameters p, InputUnit input) {
  if (input == InputUnit::kNewtonMetre) p.K = 1.0;
  return p;
}

// Stage 2's least squares. Variables: the fitted parameters in scaled units, then each window's
// initial state. Residuals: the angle errors over σ_θ at every logged sample of every window,
// plus a stiff penalty holding the directions stage 1 found undetermined. The windows are fitted
// each from its own initial state and not joined by continuity constraints: over a whole swing
// the double pendulum's sensitivity to its state makes a joined fit (single shooting in effect)
// ill-conditioned, and a joined fit from the stage-1 start was measured to end further from the
// truth than it began (tests/identify_test.cc's synthetic logs).
class OutputErrorProblem {
 public:
  OutputErrorProblem(const std::vector<ShootingWindow>& windows, const model::Parameters& base,
                     const std::vector<std::string>& fit, const Eigen::VectorXd& scale, const Eigen::Vector2d& noise,
                     const std::vector<Eigen::VectorXd>& null, const Eigen::VectorXd& z_stage1)
      : windows_(windows), base_(base), fit_(fit), scale_(scale), noise_(noise), null_(null), z1_(z_stage1) {
    np_ = static_cast<int>(fit.size());
    for (const ShootingWindow& w : windows) residuals_ += static_cast<int>(2 * (w.last - w.first + 1));
  }
  int variables() const { return np_ + 4 * static_cast<int>(windows_.size()); }
  /// The centred differences' relative step (in scaled units). The fit takes 1e-3, then 1e-5;
  /// the covariance takes 1e-3, a secant across the friction events (stick–slip switches make the
  /// simulated angles kinked in the parameters, and a tiny step can see a kink's slope only).
  void SetStep(double step) {
    step_ = step;
    valid_ = false;
  }
  /// The priors' rows, weight (p − value)/σ, among the penalty rows.
  void SetPriors(const std::vector<internal::PriorRow>& priors, double weight) {
    priors_ = priors;
    prior_weight_ = weight;
    valid_ = false;
  }

  model::Parameters At(const double* x) const {
    model::Parameters p = base_;
    for (int j = 0; j < np_; ++j) Member(p, fit_[static_cast<std::size_t>(j)]) = x[j] * scale_[j];
    return p;
  }

  const Eigen::MatrixXd& Jacobian() const { return j_; }
  const Eigen::VectorXd& Residuals() const { return r_; }
  const Eigen::VectorXd& Penalty() const { return penalty_; }
  const Eigen::MatrixXd& PenaltyJacobian() const { return jp_; }
  int simulations() const { return simulations_; }

  // The residuals (and the penalty) at x; with `jacobian`, their derivatives too (centred
  // differences of each window's simulation in the parameters and its own initial state). Cached
  // per x: a trial step evaluates the residuals alone, its Jacobian is formed only if it is taken.
  bool Linearise(const double* x, bool jacobian = true) {
    const int n = variables();
    Eigen::Map<const Eigen::VectorXd> xv(x, n);
    if (valid_ && xv == cached_ && (has_jacobian_ || !jacobian)) return ok_;
    cached_ = xv;
    valid_ = true;
    has_jacobian_ = jacobian;
    ok_ = false;
    r_.setZero(residuals_);
    j_.setZero(jacobian ? residuals_ : 0, jacobian ? n : 0);
    int row = 0;
    for (std::size_t w = 0; w < windows_.size(); ++w) {
      const ShootingWindow& win = windows_[w];
      const int xi = np_ + 4 * static_cast<int>(w);
      const auto run = [&](const double* xx) {
        ++simulations_;
        model::State x0;
        for (int i = 0; i < 4; ++i) x0[i] = xx[xi + i];
        return SimulateWindow(win, At(xx), x0);
      };
      const WindowOutput nominal = run(x);
      if (!nominal.ok) return false;
      const int m = static_cast<int>(nominal.angles.size());
      const MotionLog& log = *win.log;
      for (int k = 0; k < m; ++k) {
        const std::size_t sample = win.first + static_cast<std::size_t>(k / 2);
        const double measured = k % 2 == 0 ? log.theta1[sample] : log.theta2[sample];
        r_[row + k] = std::isfinite(measured) ? (nominal.angles[static_cast<std::size_t>(k)] - measured) / noise_[k % 2] : 0.0;
      }
      std::vector<double> xp(x, x + n), xm(x, x + n);
      const auto column = [&](int var) {
        const double h = step_ * std::max(1.0, std::abs(x[var]));
        xp[static_cast<std::size_t>(var)] = x[var] + h;
        xm[static_cast<std::size_t>(var)] = x[var] - h;
        const WindowOutput up = run(xp.data()), down = run(xm.data());
        xp[static_cast<std::size_t>(var)] = xm[static_cast<std::size_t>(var)] = x[var];
        if (!up.ok || !down.ok || up.angles.size() != nominal.angles.size() || down.angles.size() != nominal.angles.size())
          return false;
        for (int k = 0; k < m; ++k) {
          const std::size_t sample = win.first + static_cast<std::size_t>(k / 2);
          const double measured = k % 2 == 0 ? log.theta1[sample] : log.theta2[sample];
          if (std::isfinite(measured))
            j_(row + k, var) = (up.angles[static_cast<std::size_t>(k)] - down.angles[static_cast<std::size_t>(k)]) / (2 * h) / noise_[k % 2];
        }
        return true;
      };
      if (jacobian) {
        for (int var = 0; var < np_; ++var)
          if (!column(var)) return false;
        for (int i = 0; i < 4; ++i)
          if (!column(xi + i)) return false;
      }
      row += m;
    }
    // The undetermined directions stay where stage 1 left them (a stiff quadratic penalty); then
    // the priors' rows.
    const double stiffness = 1e4 * std::sqrt(static_cast<double>(std::max(1, residuals_)));
    const int penalties = static_cast<int>(null_.size() + priors_.size());
    penalty_.setZero(penalties);
    jp_.setZero(penalties, n);
    for (std::size_t k = 0; k < priors_.size(); ++k) {
      const internal::PriorRow& prior = priors_[k];
      const int row_k = static_cast<int>(null_.size() + k);
      const double per_unit = prior_weight_ * scale_[prior.index] / prior.sigma;
      penalty_[row_k] = per_unit * x[prior.index] - prior_weight_ * prior.value / prior.sigma;
      jp_(row_k, prior.index) = per_unit;
    }
    for (std::size_t k = 0; k < null_.size(); ++k) {
      Eigen::VectorXd dz(np_);
      for (int j = 0; j < np_; ++j) dz[j] = x[j] - z1_[j];
      penalty_[static_cast<int>(k)] = stiffness * null_[k].dot(dz);
      jp_.row(static_cast<int>(k)).head(np_) = stiffness * null_[k].transpose();
    }
    ok_ = r_.allFinite() && j_.allFinite();
    return ok_;
  }

 private:
  const std::vector<ShootingWindow>& windows_;
  model::Parameters base_;
  const std::vector<std::string>& fit_;
  Eigen::VectorXd scale_;
  Eigen::Vector2d noise_;
  std::vector<Eigen::VectorXd> null_;
  Eigen::VectorXd z1_;
  int np_ = 0, residuals_ = 0, simulations_ = 0;
  double step_ = 1e-5;
  std::vector<internal::PriorRow> priors_;
  double prior_weight_ = 0.0;
  Eigen::VectorXd cached_, r_, penalty_;
  Eigen::MatrixXd j_, jp_;
  bool valid_ = false, has_jacobian_ = false, ok_ = false;
};


// Levenberg–Marquardt (levenberg_marquardt.h) on the stage-2 least squares: the angle residuals
// and the penalty rows stacked, each variable scaled by its Jacobian column (parameters beside
// initial states). Converged: the last step, or the last five together, lowered the objective by
// less than 1e-6, or 1e-3, of it (with a model error the objective flattens into a long shallow
// valley that further iterations cross by fractions of a per mille).
internal::LmReport SolveLeastSquares(OutputErrorProblem& problem, std::vector<double>& x, const std::vector<double>& lower,
                                     const std::vector<double>& upper, int max_iterations) {
  const auto stacked = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    Eigen::VectorXd out(a.size() + b.size());
    out << a, b;
    return out;
  };
  internal::LeastSquares ls;
  ls.residuals = [&](const Eigen::VectorXd& at, Eigen::VectorXd& r) {
    if (!problem.Linearise(at.data(), /*jacobian=*/false)) return false;
    r = stacked(problem.Residuals(), problem.Penalty());
    return true;
  };
  ls.jacobian = [&](const Eigen::VectorXd& at, Eigen::MatrixXd& j) {
    if (!problem.Linearise(at.data())) return false;
    j.resize(problem.Jacobian().rows() + problem.PenaltyJacobian().rows(), problem.variables());
    j << problem.Jacobian(), problem.PenaltyJacobian();
    return true;
  };
  ls.lower = Eigen::Map<const Eigen::VectorXd>(lower.data(), static_cast<Eigen::Index>(lower.size()));
  ls.upper = Eigen::Map<const Eigen::VectorXd>(upper.data(), static_cast<Eigen::Index>(upper.size()));
  internal::LmOptions options;
  options.max_iterations = max_iterations;
  options.scale_columns = true;
  options.decrease_tolerance = 1e-6;
  options.stall_iterations = 5;
  options.stall_tolerance = 1e-3;
  Eigen::VectorXd xv = Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
  const internal::LmReport report = internal::LevenbergMarquardt(ls, xv, options);
  x.assign(xv.data(), xv.data() + xv.size());
  return report;
}

}  // namespace

namespace {

// The log beside `p` (already with K = 1 for a torque input), window by window; `all_ok` is
// false when a window's simulation failed (its samples are then missing).
std::vector<ComparisonSample> Comparison(const MotionLog& log, const model::Parameters& p, const IdentifyOptions& options,
                                         bool& all_ok) {
  std::vector<ComparisonSample> out;
  all_ok = true;
  const std::vector<MotionLog> one = {log};  // the windows point into it: it must outlive them
  for (const ShootingWindow& w : MakeWindows(one, options.smoothing, options.window, 1000000)) {
    const WindowOutput o = SimulateWindow(w, p, InitialState(w, p));
    if (!o.ok) {
      all_ok = false;
      continue;
    }
    for (std::size_t k = 0; k + 1 < o.angles.size(); k += 2) {
      const std::size_t i = w.first + k / 2;
      out.push_back({log.t[i], log.theta1[i], log.theta2[i], o.angles[k], o.angles[k + 1], log.input[i]});
    }
  }
  return out;
}

// RMS of the finite values, NaN when there are none.
double Rms(double sum_of_squares, double count) { return count > 0 ? std::sqrt(sum_of_squares / count) : kNaN; }

}  // namespace

std::vector<ComparisonSample> Compare(const MotionLog& log, const model::Parameters& p, const IdentifyOptions& options) {
  bool all_ok = true;
  return Comparison(log, WithTorqueInput(p, options.input), options, all_ok);
}

std::vector<TorqueSample> TorqueComparison(const MotionLog& log, const model::Parameters& p_in,
                                           const IdentifyOptions& options) {
  const model::Parameters p = WithTorqueInput(p_in, options.input);
  const internal::Equations eq = internal::BuildEquations({log}, p, {}, options);
  const BaseVector betas[2] = {BaseParameters(p), BaseParameters(ForArm(p, 1))};
  std::vector<TorqueSample> out;
  for (std::size_t i = 0; i < eq.rows.size(); ++i) {
    const BaseVector& beta = betas[eq.arm[i]];
    if (eq.joint[i] == 0) {
      if (!out.empty() && out.back().t == eq.t[i]) continue;
      out.push_back({eq.t[i], std::nan(""), std::nan(""), internal::EquationResidual(eq, i, beta) * beta[9]});
      continue;
    }
    const double applied = -eq.rows[i][9] * beta[9];
    const double needed = eq.rows[i].head<9>().dot(beta.head<9>()) + eq.rows[i].tail<4>().dot(beta.tail<4>());
    if (!out.empty() && out.back().t == eq.t[i]) {
      out.back().elbow_log = applied;
      out.back().elbow_model = needed;
    } else {
      out.push_back({eq.t[i], applied, needed, std::nan("")});
    }
  }
  return out;
}

std::vector<FitErrors> Evaluate(const std::vector<MotionLog>& logs, const model::Parameters& p_in,
                                const IdentifyOptions& options) {
  const model::Parameters p = WithTorqueInput(p_in, options.input);
  std::vector<FitErrors> out;
  for (const MotionLog& log : logs) {
    FitErrors e;
    e.log = log.path;
    // Angles: window by window, each from the smoothed log's state at its start; NaN if a
    // window's simulation failed.
    bool all_ok = true;
    double s1 = 0.0, s2 = 0.0, count = 0.0;
    for (const ComparisonSample& c : Comparison(log, p, options, all_ok)) {
      if (!std::isfinite(c.theta1_log) || !std::isfinite(c.theta2_log)) continue;
      s1 += std::pow(c.theta1_model - c.theta1_log, 2);
      s2 += std::pow(c.theta2_model - c.theta2_log, 2);
      count += 1.0;
    }
    e.samples = static_cast<std::size_t>(count);
    e.theta1_rms = all_ok ? Rms(s1, count) : kNaN;
    e.theta2_rms = all_ok ? Rms(s2, count) : kNaN;
    // Torques: the inverse-dynamics residuals of the smoothed log.
    double r1 = 0.0, r2 = 0.0, u2 = 0.0, n1 = 0.0, n2 = 0.0;
    for (const TorqueSample& t : TorqueComparison(log, p, options)) {
      if (std::isfinite(t.joint1_residual)) {
        r1 += t.joint1_residual * t.joint1_residual;
        n1 += 1.0;
      }
      if (std::isfinite(t.elbow_log)) {
        r2 += std::pow(t.elbow_model - t.elbow_log, 2);
        u2 += t.elbow_log * t.elbow_log;
        n2 += 1.0;
      }
    }
    e.joint1_rms = Rms(r1, n1);
    e.torque_rms = Rms(r2, n2);
    e.torque_rms_measured = Rms(u2, n2);
    out.push_back(e);
  }
  return out;
}

namespace {

// The identification's state between its steps: what is fitted, from which base model, stage 1's
// result, and the covariance of the current estimate (SI).
struct FitState {
  std::vector<std::string> fit;
  model::Parameters base;  // with K = 1 for a torque input
  internal::Stage1Result s1;
  Eigen::MatrixXd covariance;
  std::vector<internal::PriorRow> priors;  // on f.fit's parameters
  std::vector<FittedParameter> fixed;      // the rows of the fixed parameters
};

// Stage 2's windows, none when it is not asked for or cannot run (each reason a note).
std::vector<ShootingWindow> Stage2Windows(const std::vector<MotionLog>& logs, const IdentifyOptions& options,
                                          std::vector<std::string>& notes) {
  bool joint1_inputs = false;
  for (const MotionLog& log : logs) joint1_inputs = joint1_inputs || !log.joint1_torque.empty();
  if (options.refine && joint1_inputs)
    notes.push_back("stage 2 (output error) skipped: the simulator has no joint-1 torque input; the result is stage 1's");
  const std::vector<ShootingWindow> windows =
      options.refine && !joint1_inputs ? MakeWindows(logs, options.smoothing, options.window, options.max_windows)
                                       : std::vector<ShootingWindow>{};
  if (options.refine && !joint1_inputs && windows.empty())
    notes.push_back("stage 2 (output error) skipped: no segment is long enough for a window; the result is stage 1's");
  return windows;
}

// Stage 2's start and box: the parameters at stage 1's estimate (scaled), each window's initial
// state from the smoothed log, unbounded.
struct Stage2Start {
  std::vector<double> x, lower, upper;
};
Stage2Start StartAtStage1(const OutputErrorProblem& problem, const std::vector<ShootingWindow>& windows,
                          const FitState& f, const Eigen::VectorXd& z1) {
  const Eigen::Index n = static_cast<Eigen::Index>(f.fit.size());
  Stage2Start start;
  start.x.resize(static_cast<std::size_t>(problem.variables()));
  start.lower.resize(start.x.size());
  start.upper.resize(start.x.size());
  for (Eigen::Index j = 0; j < n; ++j) {
    const std::string& name = f.fit[static_cast<std::size_t>(j)];
    start.x[static_cast<std::size_t>(j)] = z1[j];
    const auto [lo, hi] = internal::Bounds(f.base, name);
    start.lower[static_cast<std::size_t>(j)] = lo / f.s1.scale[j];
    start.upper[static_cast<std::size_t>(j)] = std::isfinite(hi) ? hi / f.s1.scale[j] : 1e19;
  }
  for (std::size_t w = 0; w < windows.size(); ++w)
    for (int i = 0; i < 4; ++i) {
      const std::size_t k = static_cast<std::size_t>(n) + 4 * w + static_cast<std::size_t>(i);
      start.x[k] = InitialState(windows[w], f.s1.parameters)[i];
      start.lower[k] = -1e19;
      start.upper[k] = 1e19;
    }
  return start;
}

// The variance of the angle residuals of a linearised `problem`: ‖r‖² / dof times their
// correlation time (returned in `tau`).
double ResidualVariance(const OutputErrorProblem& problem, const std::vector<ShootingWindow>& windows, double& tau) {
  const Eigen::VectorXd& r = problem.Residuals();
  const double dof = std::max(1.0, static_cast<double>(r.size() - problem.variables()));
  std::vector<int> joint(static_cast<std::size_t>(r.size()));
  for (std::size_t i = 0; i < joint.size(); ++i) joint[i] = static_cast<int>(i % 2);
  std::vector<std::size_t> ends;
  std::size_t row = 0;
  for (const ShootingWindow& w : windows) ends.push_back(row += 2 * (w.last - w.first + 1));
  tau = internal::CorrelationTime(r, joint, ends);
  return r.squaredNorm() / dof * tau;
}

// The covariance of the output-error fit at x: σ² (JᵀJ + σ² P)⁻¹ on the parameters (SI), with the
// windows' initial states as nuisance parameters, σ² inflated by the residuals' correlation time
// (returned in `tau`), and P the priors' information (in scaled units). Linearises `problem` with
// the covariance's step.
Eigen::MatrixXd OutputErrorCovariance(OutputErrorProblem& problem, const std::vector<double>& x,
                                      const std::vector<ShootingWindow>& windows, const internal::Stage1Result& s1,
                                      const std::vector<internal::PriorRow>& priors, Eigen::Index n, double& tau) {
  problem.SetStep(1e-3);
  problem.Linearise(x.data());
  const Eigen::MatrixXd& j = problem.Jacobian();
  const double sigma2 = ResidualVariance(problem, windows, tau);
  Eigen::MatrixXd info = j.transpose() * j;
  for (const internal::PriorRow& prior : priors)
    info(prior.index, prior.index) += sigma2 * std::pow(s1.scale[prior.index] / prior.sigma, 2);
  // Remove the undetermined directions before inverting.
  Eigen::MatrixXd project = Eigen::MatrixXd::Identity(j.cols(), j.cols());
  for (const Eigen::VectorXd& v : s1.null_directions) {
    Eigen::VectorXd full = Eigen::VectorXd::Zero(j.cols());
    full.head(n) = v;
    project -= full * full.transpose();
  }
  const Eigen::MatrixXd reduced = project * info * project;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(reduced);
  Eigen::MatrixXd inverse = Eigen::MatrixXd::Zero(j.cols(), j.cols());
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  for (Eigen::Index k = 0; k < eig.eigenvalues().size(); ++k)
    if (eig.eigenvalues()[k] > 1e-12 * largest)
      inverse += eig.eigenvectors().col(k) * eig.eigenvectors().col(k).transpose() / eig.eigenvalues()[k];
  return s1.scale.asDiagonal() * (sigma2 * inverse.topLeftCorner(n, n)) * s1.scale.asDiagonal();
}

// Stage 2: output error over the windows from stage 1's estimate. Converged: the result's
// parameters, `f.covariance` and a note; otherwise the status says so and stage 1's estimate stays.
void RefineByOutputError(const std::vector<MotionLog>& logs, const std::vector<ShootingWindow>& windows,
                         const IdentifyOptions& options, FitState& f, IdentifyResult& result) {
  const std::vector<internal::PriorRow>& priors = f.priors;
  const Eigen::Index n = static_cast<Eigen::Index>(f.fit.size());
  const Eigen::Vector2d noise = AngleNoise(logs, options.smoothing);
  Eigen::VectorXd z1(n);
  for (Eigen::Index j = 0; j < n; ++j) z1[j] = Get(f.s1.parameters, f.fit[static_cast<std::size_t>(j)]) / f.s1.scale[j];
  OutputErrorProblem problem(windows, f.base, f.fit, f.s1.scale, noise, f.s1.null_directions, z1);
  Stage2Start start = StartAtStage1(problem, windows, f, z1);
  std::vector<double>& x = start.x;
  // The priors weigh as measurements beside angle residuals of the variance they have at the
  // start (stage 1's estimate).
  if (!priors.empty() && problem.Linearise(x.data(), /*jacobian=*/false)) {
    double tau = 1.0;
    problem.SetPriors(priors, std::sqrt(ResidualVariance(problem, windows, tau)));
  }
  // Two passes: the first with the derivatives' secant step (1e-3), which sees across the
  // stick–slip kinks of the simulated angles, the second with the fine step from there. With the
  // fine step alone the fit can stop at a kink: on tests/identify_test's synthetic log it stopped
  // after 4 iterations at 1421 (a step the fine derivatives promise is refused by the simulation)
  // where the two passes reach 1396.
  problem.SetStep(1e-3);
  internal::LmReport report = SolveLeastSquares(problem, x, start.lower, start.upper, options.max_iterations);
  problem.SetStep(1e-5);
  if (report.evaluated) {
    const internal::LmReport fine = SolveLeastSquares(problem, x, start.lower, start.upper, options.max_iterations);
    report.iterations += fine.iterations;
    report.converged = fine.converged;
    report.f_end = fine.f_end;
  }
  result.stage2_iterations = report.evaluated ? report.iterations : -1;
  const double f_start = report.f_start, f_end = report.f_end;
  if (report.converged && std::isfinite(f_end) && !(f_end > f_start)) {
    result.refined = true;
    result.parameters = problem.At(x.data());
    double tau = 1.0;
    f.covariance = OutputErrorCovariance(problem, x, windows, f.s1, priors, n, tau);
    result.notes.push_back(fmt::format("stage 2: {} windows, {} iterations, {} window simulations; angle noise "
                                       "{:.3g} / {:.3g} rad, residual correlation time {:.3g} samples",
                                       windows.size(), report.iterations, problem.simulations(), noise[0], noise[1], tau));
  } else {
    result.status = IdentifyStatus::kNotConverged;
    result.message = fmt::format("stage 2 (output error) did not converge in {} iterations; the stage-1 estimate is "
                                 "returned", report.iterations);
  }
}

// The fitted parameters' table, the undetermined directions and the correlation matrix.
// A parameter is undetermined when more than 1 % of it (of its unit vector, in scaled units)
// lies in the undetermined directions: holding those directions at the base model's values
// would bias it by an amount its standard deviation does not show. The others get the
// standard deviation the determined directions give them.
void ParameterTable(const FitState& f, IdentifyResult& result) {
  const Eigen::Index n = static_cast<Eigen::Index>(f.fit.size());
  const internal::Stage1Result& s1 = f.s1;
  const Eigen::MatrixXd& covariance = f.covariance;
  std::vector<bool> determined(f.fit.size(), true);
  Eigen::VectorXd in_null = Eigen::VectorXd::Zero(n);
  for (std::size_t k = 0; k < s1.null_directions.size(); ++k) {
    in_null += s1.null_directions[k].cwiseAbs2();
    result.undetermined.push_back(internal::DescribeDirection(s1.null_directions[k], f.fit, s1.null_is_structural[k], s1.null_is_scale[k]));
  }
  for (Eigen::Index j = 0; j < n; ++j) determined[static_cast<std::size_t>(j)] = in_null[j] <= 0.01;
  result.correlation = Eigen::MatrixXd::Constant(n, n, kNaN);
  for (Eigen::Index a = 0; a < n; ++a) {
    const std::string& name = f.fit[static_cast<std::size_t>(a)];
    FittedParameter row;
    row.name = name;
    row.base = Get(f.base, name);
    row.value = Get(result.parameters, name);
    row.determined = determined[static_cast<std::size_t>(a)];
    row.sigma = row.determined ? std::sqrt(std::max(0.0, covariance(a, a))) : kNaN;
    result.table.push_back(row);
    for (Eigen::Index b = 0; b < n; ++b)
      if (determined[static_cast<std::size_t>(a)] && determined[static_cast<std::size_t>(b)])
        result.correlation(a, b) = covariance(a, b) / std::sqrt(covariance(a, a) * covariance(b, b));
  }
}

// The base parameters the fit changes, with their standard deviations.
void BaseParameterTable(const FitState& f, IdentifyResult& result) {
  const internal::Stage1Result& s1 = f.s1;
  const BaseVector beta0 = BaseParameters(f.base), beta = BaseParameters(result.parameters);
  const Eigen::MatrixXd base_cov = s1.base_jacobian * f.covariance * s1.base_jacobian.transpose();
  for (int k = 0; k < BaseVector::RowsAtCompileTime; ++k) {
    if (s1.base_jacobian.row(k).norm() == 0.0) continue;
    FittedParameter row;
    row.name = BaseParameterNames()[static_cast<std::size_t>(k)];
    row.base = beta0[k];
    row.value = beta[k];
    // Undetermined, as a parameter is, when more than 1 % of its gradient (in scaled units) lies
    // in the undetermined directions.
    const Eigen::RowVectorXd gradient = s1.base_jacobian.row(k) * s1.scale.asDiagonal();
    double in_null_share = 0.0;
    for (const Eigen::VectorXd& v : s1.null_directions) in_null_share += std::pow(gradient.dot(v), 2);
    row.determined = in_null_share <= 0.01 * gradient.squaredNorm();
    row.sigma = row.determined ? std::sqrt(std::max(0.0, base_cov(k, k))) : kNaN;
    result.base_table.push_back(row);
  }
}

// The fixed parameters: each held at its value in f.base, taken out of f.fit, and its row for the
// table. Throws InputError("--fix", name) for a name that is not fittable, or a value outside its
// physical bounds, and when nothing is left to fit.
void HoldFixed(const IdentifyOptions& options, FitState& f) {
  for (const FixedParameter& fixed : options.fixed) {
    double& member = f.base.*FittableField(fixed.name, "--fix").member;
    const double value = fixed.value.value_or(member);
    const auto [lo, hi] = internal::Bounds(f.base, fixed.name);
    if (!(value >= lo && value <= hi))
      throw InputError("--fix", fixed.name, fmt::format("{}: expected {} to {} (SI)", FormatNumber(value), FormatNumber(lo), FormatNumber(hi)));
    FittedParameter row;
    row.name = fixed.name;
    row.base = member;
    row.value = value;
    row.sigma = 0.0;
    row.fixed = true;
    member = value;
    f.fixed.push_back(row);
    f.fit.erase(std::remove(f.fit.begin(), f.fit.end(), fixed.name), f.fit.end());
  }
  if (f.fit.empty()) throw InputError("--fix", "", "fixes every fitted parameter: nothing is left to fit");
}

// The priors as rows on f.fit's parameters. Throws InputError("--prior", name) for a parameter
// that is not fitted (or fixed) or a standard deviation that is not positive.
std::vector<internal::PriorRow> PriorRows(const IdentifyOptions& options, const FitState& f) {
  std::vector<internal::PriorRow> rows;
  for (const Prior& p : options.priors) {
    const auto it = std::find(f.fit.begin(), f.fit.end(), p.name);
    if (it == f.fit.end())
      throw InputError("--prior", p.name, fmt::format("is not fitted (fitted: {}): a prior is on a fitted parameter",
                                                      fmt::join(f.fit, ",")));
    if (!(p.sigma > 0.0) || !std::isfinite(p.sigma) || !std::isfinite(p.value))
      throw InputError("--prior", p.name, "expected a finite value and a standard deviation above 0");
    rows.push_back({static_cast<Eigen::Index>(it - f.fit.begin()), p.value, p.sigma});
  }
  return rows;
}

// Each fitted parameter on a physical bound or outside what a link whose mass lies on its axis
// can be: its row says so. A parameter on a bound makes a fit that converged "at bound"; an
// inertia above the on-axis most is a note (a motor or a hook past the joint or the link's end
// can give it), the status stays.
void ReportPhysicalLimits(const FitState& f, IdentifyResult& result) {
  std::vector<std::string> limits;
  for (FittedParameter& row : result.table) {
    row.bound = internal::PhysicalLimit(result.parameters, f.base, row.name, &row.on_bound);
    if (row.bound.empty()) continue;
    if (row.on_bound) {
      limits.push_back(row.bound);
    } else {
      result.notes.push_back(row.bound + " (possible only with mass past the joint or the link's end, a motor or a hook)");
    }
  }
  if (limits.empty() || result.status != IdentifyStatus::kConverged) return;
  result.status = IdentifyStatus::kAtBound;
  result.message = fmt::format("converged, but {} fitted parameter(s) end on a physical bound: {}", limits.size(),
                               fmt::join(limits, "; "));
}

}  // namespace

IdentifyResult Identify(const std::vector<MotionLog>& logs, const model::Parameters& base_in,
                        const IdentifyOptions& options) {
  FitState f;
  f.fit = ResolveFit(options.fit, options.input);
  IdentifyResult result;
  f.base = WithTorqueInput(base_in, options.input);
  HoldFixed(options, f);
  f.priors = PriorRows(options, f);
  for (const Prior& p : options.priors)
    result.notes.push_back(fmt::format("prior: {} = {} +/- {} (SI)", p.name, FormatNumber(p.value), FormatNumber(p.sigma)));
  if (options.input == InputUnit::kNewtonMetre && base_in.K != 1.0)
    result.notes.push_back(fmt::format("the input is a torque: K = 1 N*m per N*m (the base model has {})", FormatNumber(base_in.K)));

  // Stage 1: inverse dynamics.
  const internal::Equations eq = internal::BuildEquations(logs, f.base, f.fit, options);
  if (eq.rows.size() < 20) {
    result.status = IdentifyStatus::kNoInformation;
    result.message = fmt::format("only {} usable equations after smoothing (at least 20 are needed): the logs are too short "
                                 "for a {} s smoothing window, or the joints hardly move",
                                 eq.rows.size(), FormatNumber(options.smoothing));
    result.parameters = f.base;
    return result;
  }
  f.s1 = internal::RunStage1(eq, f.base, f.fit, f.priors);
  result.notes.insert(result.notes.end(), f.s1.notes.begin(), f.s1.notes.end());
  result.equations = f.s1.equations;
  result.effective_samples = f.s1.effective;
  result.parameters = f.s1.parameters;
  f.covariance = f.s1.covariance;
  if (f.s1.null_directions.size() == f.fit.size()) {
    result.status = IdentifyStatus::kNoInformation;
    result.message = "the logs determine none of the fitted parameters";
  }

  // Stage 2: output error, from stage 1's estimate.
  const std::vector<ShootingWindow> windows = Stage2Windows(logs, options, result.notes);
  if (!windows.empty() && result.status == IdentifyStatus::kConverged) RefineByOutputError(logs, windows, options, f, result);

  // The report: the tables and the fit errors of the identified and the base model.
  ParameterTable(f, result);
  BaseParameterTable(f, result);
  ReportPhysicalLimits(f, result);
  for (FittedParameter& row : result.table)
    for (const internal::PriorRow& p : f.priors) row.has_prior = row.has_prior || f.fit[static_cast<std::size_t>(p.index)] == row.name;
  result.table.insert(result.table.end(), f.fixed.begin(), f.fixed.end());
  result.fit_errors = Evaluate(logs, result.parameters, options);
  result.base_errors = Evaluate(logs, f.base, options);
  if (options.input == InputUnit::kNewtonMetre) result.parameters.K = 1.0;
  return result;
}

}  // namespace brachio::ident
