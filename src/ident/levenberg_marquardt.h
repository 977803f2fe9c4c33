#pragma once
// The one Levenberg–Marquardt of the identification (both stages, see identify.h); not installed.

#include <Eigen/Core>
#include <functional>

namespace brachio::ident::internal {

/// A bounded nonlinear least-squares problem: minimise ½‖r(x)‖² over lower ≤ x ≤ upper.
struct LeastSquares {
  /// r(x); false when it cannot be evaluated there (a failed simulation): the step is refused.
  std::function<bool(const Eigen::VectorXd& x, Eigen::VectorXd& r)> residuals;
  /// ∂r/∂x at x, the last point `residuals` accepted; false when it cannot be formed.
  std::function<bool(const Eigen::VectorXd& x, Eigen::MatrixXd& j)> jacobian;
  Eigen::VectorXd lower, upper;  ///< the box; empty: unbounded
};

struct LmOptions {
  int max_iterations = 100;
  /// Steps only along the right singular vectors of the (column-scaled) Jacobian whose singular
  /// value exceeds `relative_cutoff` times the largest and `absolute_cutoff`: the directions the
  /// data determine. 0 and 0: every direction.
  double relative_cutoff = 0.0;
  double absolute_cutoff = 0.0;
  /// Marquardt's scaling: each variable measured by its Jacobian column's norm (variables of
  /// unlike units, parameters beside initial states); else the variables are taken as scaled.
  bool scale_columns = false;
  /// Converged when an iteration lowers the objective by less than this fraction of it ...
  double decrease_tolerance = 1e-9;
  /// ... or the last `stall_iterations` together by less than `stall_tolerance` of it (0: off).
  int stall_iterations = 0;
  double stall_tolerance = 0.0;
};

struct LmReport {
  bool evaluated = false;  ///< r(x0) could be evaluated
  bool converged = false;  ///< stopped by a convergence test, not by max_iterations or a failure
  int iterations = 0;
  double f_start = 0.0, f_end = 0.0;  ///< ½‖r‖² at the start and at the end
};

/// Levenberg–Marquardt from x (moved to the solution) with the bounds as a projection: a
/// variable on a bound that the gradient pushes outwards is held for the step, the others are
/// stepped and clipped to the box; a step is taken only when it lowers the objective.
LmReport LevenbergMarquardt(const LeastSquares& problem, Eigen::VectorXd& x, const LmOptions& options);

}  // namespace brachio::ident::internal
