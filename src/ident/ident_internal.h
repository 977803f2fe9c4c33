#pragma once
// Pieces of the identification shared by its two stages (not installed).

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "brachio/ident/identify.h"

namespace brachio::ident::internal {

/// The parameter called `name` (one of FittableParameters()). Throws InputError("--fit", name).
double& Member(model::Parameters& p, const std::string& name);
double Get(const model::Parameters& p, const std::string& name);
/// The size a parameter is measured against (its base value, or a physical floor), SI.
double Scale(const model::Parameters& base, const std::string& name);
/// A parameter's physical bounds [lo, hi]: masses and K at least 1e-6, the rest ≥ 0, lc ≤ l.
std::pair<double, double> Bounds(const model::Parameters& p, const std::string& name);
/// Clamps a parameter to its physical bounds (masses and K > 0, the rest ≥ 0, lc ≤ l); a note
/// when it moved.
void Clamp(model::Parameters& p, const std::string& name, std::vector<std::string>* notes);
/// One sentence when `name`'s value in `p` is on its physical bound (within 1e-6 of its scale) or
/// outside the physically possible (FittedParameter::bound); empty otherwise.
/// `on_bound` (may be null) tells which.
std::string PhysicalLimit(const model::Parameters& p, const model::Parameters& base, const std::string& name,
                          bool* on_bound = nullptr);

using BaseJacobianMatrix = Eigen::Matrix<double, BaseVector::RowsAtCompileTime, Eigen::Dynamic>;

/// Stage 1's equations: row · β(ForArm(p, arm)) = rhs, one per joint and usable sample.
struct Equations {
  std::vector<BaseVector> rows;         ///< at `built_at`'s sensor offsets and drive lag
  std::vector<double> rhs;
  std::vector<int> joint;               ///< 0: joint 1's equation, 1: the elbow's
  std::vector<int> arm;                 ///< the arm holding the bar (0: A, 1: B)
  std::vector<double> t;                ///< the sample's time, s
  std::vector<std::size_t> segment_end; ///< one past each segment's last equation
  // What the rows are made of, to make them again at other sensor offsets or drive lag: the
  // smoothed segments, and each equation's segment and sample.
  std::vector<SmoothedSegment> segments;
  std::vector<int> segment_arm;
  std::vector<std::size_t> segment, sample;
  model::Parameters built_at;
};
/// Equation i's residual at β (of the equation's arm), divided by K (the input's unit).
double EquationResidual(const Equations& eq, std::size_t i, const BaseVector& beta);
/// The same for `row` in place of eq.rows[i] (rows made at other offsets or lag, RowsAt).
double EquationResidual(const Equations& eq, std::size_t i, const BaseVector& row, const BaseVector& beta);
/// True when the rows at `p` are eq.rows (the same sensor offsets and drive lag).
bool SameRows(const Equations& eq, const model::Parameters& p) noexcept;
/// The equations' rows at `p`'s sensor offsets and drive lag (each arm's, ForArm).
std::vector<BaseVector> RowsAt(const Equations& eq, const model::Parameters& p);
Equations BuildEquations(const std::vector<MotionLog>& logs, const model::Parameters& base,
                         const std::vector<std::string>& fit, const IdentifyOptions& options);

struct Stage1Result {
  model::Parameters parameters;
  Eigen::VectorXd scale;
  Eigen::MatrixXd covariance;  ///< of the fitted parameters, SI
  std::vector<Eigen::VectorXd> null_directions;  ///< in scaled coordinates, unit length
  std::vector<bool> null_is_structural;
  /// The structural direction that scales the whole model (every base parameter, K among them,
  /// by one factor): what a log without a joint-1 torque cannot see when K is fitted.
  std::vector<bool> null_is_scale;
  BaseJacobianMatrix base_jacobian;  ///< ∂β/∂p (SI)
  std::size_t equations = 0;
  double effective = 0.0;
  double prior_weight = 0.0;  ///< the priors' rows were multiplied by this (the residual standard deviation)
  int iterations = 0;      ///< of the final pass's Levenberg–Marquardt
  bool converged = false;  ///< the final pass converged
  std::vector<std::string> notes;
};
/// A prior on fitted parameter `index` (in `fit`), SI.
struct PriorRow {
  Eigen::Index index = 0;
  double value = 0.0, sigma = 1.0;
};
Stage1Result RunStage1(const Equations& eq, const model::Parameters& base, const std::vector<std::string>& fit,
                       const std::vector<PriorRow>& priors = {});

/// Integrated autocorrelation time of the residuals, per segment and joint, averaged.
double CorrelationTime(const Eigen::VectorXd& r, const std::vector<int>& joint, const std::vector<std::size_t>& segment_end);

/// One sentence for a direction the data did not determine: `structural` (the equations cannot
/// separate it), `scale` (the model's overall scale, a structural one).
std::string DescribeDirection(const Eigen::VectorXd& direction, const std::vector<std::string>& fit, bool structural,
                              bool scale = false);

}  // namespace brachio::ident::internal
