#pragma once
/// @file Small optimisation problems behind one adapter file per library: NLopt for
/// derivative-free box-constrained searches (src/design/nlopt_adapter.cc) and Ipopt for small
/// smooth NLPs with equality and inequality constraints (src/design/ipopt_adapter.cc). Solvers return a
/// SolverReport; no exception crosses the C callbacks.

#include <functional>
#include <string>
#include <vector>

#include "brachio/design/solver_result.h"

namespace brachio::design {

/// f(x), finite everywhere (a failed evaluation must return a graded penalty, never NaN).
using BoxObjective = std::function<double(const std::vector<double>& x)>;

enum class BoxAlgorithm {
  kGlobalDirect,  ///< NLopt GN_DIRECT_L: deterministic global search of the box
  kLocalSubplex,  ///< NLopt LN_SBPLX: derivative-free local polish, robust to kinks
};

/// Minimises f over the box [lower, upper] from x (updated in place) with at most
/// `max_evaluations` evaluations. NLopt's codes map to kConverged (a stopping tolerance met or
/// the budget used by a global method, which stops only on its budget), kMaxIterations (a local
/// method ran out of budget) and kNumericalFailure.
SolverReport MinimizeBox(const BoxObjective& f, std::vector<double>& x, const std::vector<double>& lower,
                         const std::vector<double>& upper, BoxAlgorithm algorithm, int max_evaluations,
                         unsigned seed, double* best_value);

/// A small dense NLP: min f(x) s.t. g_j(x) = 0 for the first m − k constraints, g_j(x) ≤ 0 for
/// the last k = inequality_constraints(), lower ≤ x ≤ upper. Evaluate returns false when the
/// model cannot be evaluated at x (Ipopt then cuts its step back).
class SmallNlp {
 public:
  virtual ~SmallNlp() = default;
  virtual int variables() const = 0;
  virtual int constraints() const = 0;
  /// How many of the constraints, the last ones, are inequalities g ≤ 0 (0: all equalities).
  virtual int inequality_constraints() const { return 0; }
  /// f, ∇f (n), g (m) and the dense Jacobian of g (m × n, row-major) at x.
  virtual bool Evaluate(const double* x, double& f, double* grad_f, double* g, double* jac_g) = 0;
};

struct IpoptOptions {
  double tolerance = 1e-7;            ///< Ipopt's tol (the optimality error; the objective is in seconds)
  double constraint_tolerance = 1e-9; ///< constr_viol_tol
  int max_iterations = 100;
  bool acceptable_is_converged = false;  ///< "acceptable" counts as converged only if asked
};

/// The constraints at Ipopt's final point: g (m) and their multipliers λ (m; for an inequality
/// g ≤ 0, λ > 0 when it binds).
struct IpoptConstraints {
  std::vector<double> values;
  std::vector<double> multipliers;
};

/// Solves the NLP with Ipopt (MUMPS, limited-memory Hessian) from x (updated in place).
/// The residual reported is the largest constraint violation (|g| of an equality, max(g, 0) of
/// an inequality). `constraints`, when given, receives g and λ at the final point.
/// Serialised by a process-wide mutex: MUMPS is not thread-safe.
SolverReport SolveWithIpopt(SmallNlp& nlp, std::vector<double>& x, const std::vector<double>& lower,
                            const std::vector<double>& upper, const IpoptOptions& options,
                            IpoptConstraints* constraints = nullptr);

}  // namespace brachio::design
