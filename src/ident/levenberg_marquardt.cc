// The identification's Levenberg–Marquardt (levenberg_marquardt.h).

#include "levenberg_marquardt.h"

#include <Eigen/Dense>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <vector>

namespace brachio::ident::internal {

namespace {

// The damping schedule, one for both stages: λ starts at 1e-3, is divided by 10 after a step that
// lowers the objective (floor 1e-12) and multiplied by 10 after one that does not, up to 30 times
// an iteration. Measured against stage 2's former ÷5/×8 (floor 1e-9, 20 attempts), both with the
// bounds held as here: on AcroMonk's fit (scripts/identify-acromonk) stage 1's four passes took
// 42 iterations against 54 and stage 2 ended 0.5 % lower (2967079 against 2981362); on
// tests/identify_test's synthetic log stage 1 took 8 iterations against 10 and stage 2 ended within
// 0.07 % (1396.4 against 1395.4, 11 iterations against 7). A rejected trial costs one residual
// evaluation, an iteration's Jacobian many, so a fast fall of λ is cheap to correct.
constexpr double kLambdaStart = 1e-3, kLambdaDown = 10.0, kLambdaUp = 10.0, kLambdaFloor = 1e-12;
constexpr int kAttempts = 30;

// The variables the step may move: not on a bound the gradient pushes them through.
std::vector<Eigen::Index> FreeVariables(const LeastSquares& problem, const Eigen::VectorXd& x, const Eigen::VectorXd& gradient) {
  std::vector<Eigen::Index> free;
  const bool bounded = problem.lower.size() == x.size();
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const bool held = bounded && ((x[i] <= problem.lower[i] && gradient[i] > 0.0) ||
                                  (x[i] >= problem.upper[i] && gradient[i] < 0.0));
    if (!held) free.push_back(i);
  }
  return free;
}

// The point x + step clipped to the box.
Eigen::VectorXd Clipped(const LeastSquares& problem, const Eigen::VectorXd& x) {
  if (problem.lower.size() != x.size()) return x;
  return x.cwiseMax(problem.lower).cwiseMin(problem.upper);
}

// The free columns of J, each divided by its scale, and its SVD: the damped steps of one iteration.
struct StepBasis {
  std::vector<Eigen::Index> free;
  Eigen::VectorXd column_scale;  // per free variable
  Eigen::VectorXd singular, projected_residual;  // s_k and u_kᵀ r
  Eigen::MatrixXd v;
  Eigen::Index kept = 0;  // the singular values above the cutoffs (the first `kept`)

  double damping_scale = 1.0;  // λ is relative to this: 1 (the scaled JᵀJ's diagonal) or s_0²

  // -Σ v_k s_k (u_kᵀ r) / (s_k² + λ c) over the kept directions, in x's units, all variables.
  Eigen::VectorXd Step(double lambda, Eigen::Index n) const {
    Eigen::VectorXd scaled = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(free.size()));
    for (Eigen::Index k = 0; k < kept; ++k)
      scaled -= v.col(k) * (singular[k] * projected_residual[k] / (singular[k] * singular[k] + lambda * damping_scale));
    Eigen::VectorXd step = Eigen::VectorXd::Zero(n);
    for (std::size_t i = 0; i < free.size(); ++i)
      step[free[i]] = scaled[static_cast<Eigen::Index>(i)] / column_scale[static_cast<Eigen::Index>(i)];
    return step;
  }
};

StepBasis Basis(const LeastSquares& problem, const Eigen::VectorXd& x, const Eigen::MatrixXd& j, const Eigen::VectorXd& r,
                const LmOptions& options) {
  StepBasis b;
  b.free = FreeVariables(problem, x, j.transpose() * r);
  const Eigen::Index nf = static_cast<Eigen::Index>(b.free.size());
  Eigen::MatrixXd scaled(j.rows(), nf);
  for (Eigen::Index i = 0; i < nf; ++i) scaled.col(i) = j.col(b.free[static_cast<std::size_t>(i)]);
  b.column_scale = Eigen::VectorXd::Ones(nf);
  if (options.scale_columns && nf > 0) {
    b.column_scale = scaled.colwise().norm().transpose();
    const double largest = b.column_scale.maxCoeff();
    b.column_scale = b.column_scale.cwiseMax(largest > 0.0 ? 1e-6 * largest : 1.0);
    scaled = scaled * b.column_scale.cwiseInverse().asDiagonal();
  }
  // The SVD of the R of J's QR factorisation (J = Q R, the same singular values and V; U = Q U_R):
  // as accurate as J's own SVD, and at the cost of one QR for a tall J.
  if (scaled.rows() > nf) {
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(scaled);
    const Eigen::MatrixXd rf = qr.matrixQR().topRows(nf).triangularView<Eigen::Upper>();
    const Eigen::VectorXd qtr = (qr.householderQ().adjoint() * r).head(nf);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(rf, Eigen::ComputeFullU | Eigen::ComputeFullV);
    b.singular = svd.singularValues();
    b.projected_residual = svd.matrixU().transpose() * qtr;
    b.v = svd.matrixV();
  } else {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeThinU | Eigen::ComputeThinV);
    b.singular = svd.singularValues();
    b.projected_residual = svd.matrixU().transpose() * r;
    b.v = svd.matrixV();
  }
  // Marquardt: λ times the diagonal of JᵀJ (1 in scaled variables); Levenberg: λ times its
  // largest eigenvalue, the same in every direction of already scaled variables.
  b.damping_scale = options.scale_columns || b.singular.size() == 0 ? 1.0 : b.singular[0] * b.singular[0];
  while (b.kept < b.singular.size() && b.singular[b.kept] > options.relative_cutoff * b.singular[0] &&
         b.singular[b.kept] > options.absolute_cutoff)
    ++b.kept;
  return b;
}

}  // namespace

LmReport LevenbergMarquardt(const LeastSquares& problem, Eigen::VectorXd& x, const LmOptions& options) {
  LmReport report;
  const Eigen::Index n = x.size();
  Eigen::VectorXd r;
  if (!problem.residuals(x, r) || !r.allFinite()) return report;
  report.evaluated = true;
  double f = 0.5 * r.squaredNorm();
  report.f_start = report.f_end = f;
  if (r.size() == 0) return report;  // nothing to fit: not converged
  double lambda = kLambdaStart;
  std::vector<double> history;
  Eigen::MatrixXd j;
  for (int it = 0; it < options.max_iterations; ++it) {
    report.iterations = it + 1;
    if (!problem.jacobian(x, j) || !j.allFinite()) break;
    const StepBasis basis = Basis(problem, x, j, r, options);
    bool taken = false;
    double decrease = 0.0, step_norm = 0.0;
    for (int attempt = 0; attempt < kAttempts && !taken; ++attempt) {
      const Eigen::VectorXd trial = Clipped(problem, x + basis.Step(lambda, n));
      Eigen::VectorXd r_trial;
      const bool evaluated = trial.allFinite() && problem.residuals(trial, r_trial) && r_trial.allFinite();
      const double f_trial = evaluated ? 0.5 * r_trial.squaredNorm() : 0.0;
      if (evaluated && f_trial < f) {
        decrease = f - f_trial;
        step_norm = (trial - x).norm();
        x = trial;
        r = std::move(r_trial);
        f = f_trial;
        lambda = std::max(lambda / kLambdaDown, kLambdaFloor);
        taken = true;
      } else {
        lambda *= kLambdaUp;
      }
    }
    if (!taken) {
      report.converged = true;  // no step lowers the objective: a (local) minimum to rounding
      break;
    }
    history.push_back(f);
    const std::size_t k = static_cast<std::size_t>(std::max(0, options.stall_iterations));
    const bool stalled = k > 0 && history.size() > k && history[history.size() - 1 - k] - f < options.stall_tolerance * f;
    if (decrease < options.decrease_tolerance * f || step_norm < 1e-10 * (1.0 + x.norm()) || stalled) {
      report.converged = true;
      break;
    }
  }
  report.f_end = f;
  return report;
}

}  // namespace brachio::ident::internal
