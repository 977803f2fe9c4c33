// The one file that talks to Ipopt (3.11, MUMPS). A C++ exception in a callback would become
// status -101; evaluation failures are returned as false instead (Ipopt cuts its step back).
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <chrono>
#include <cmath>
#include <mutex>

#include "brachio/design/optimizers.h"

namespace brachio::design {
namespace {

std::mutex& IpoptMutex() {
  static std::mutex m;  // MUMPS (sequential) is not thread-safe: one solve at a time
  return m;
}

class Adapter final : public Ipopt::TNLP {
 public:
  Adapter(SmallNlp& nlp, std::vector<double>& x, const std::vector<double>& lower, const std::vector<double>& upper)
      : nlp_(nlp), x_(x), lower_(lower), upper_(upper), n_(nlp.variables()), m_(nlp.constraints()),
        inequalities_(nlp.inequality_constraints()),
        grad_(static_cast<std::size_t>(n_)), g_(static_cast<std::size_t>(m_)),
        jac_(static_cast<std::size_t>(n_ * m_)), cached_(static_cast<std::size_t>(n_)) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& style) override {
    n = n_;
    m = m_;
    nnz_jac_g = n_ * m_;
    nnz_h_lag = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    for (Ipopt::Index i = 0; i < n; ++i) {
      x_l[i] = lower_[static_cast<std::size_t>(i)];
      x_u[i] = upper_[static_cast<std::size_t>(i)];
    }
    for (Ipopt::Index j = 0; j < m; ++j) {
      g_u[j] = 0.0;
      g_l[j] = j < m - inequalities_ ? 0.0 : -1e19;  // Ipopt's nlp_lower_bound_inf: no lower bound
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    if (init_x) {
      for (Ipopt::Index i = 0; i < n; ++i) x[i] = x_[static_cast<std::size_t>(i)];
    }
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj) override {
    if (!Update(x)) return false;
    obj = f_;
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    if (!Update(x)) return false;
    for (Ipopt::Index i = 0; i < n; ++i) grad[i] = grad_[static_cast<std::size_t>(i)];
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
    if (!Update(x)) return false;
    for (Ipopt::Index j = 0; j < m; ++j) g[j] = g_[static_cast<std::size_t>(j)];
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index nele, Ipopt::Index* row,
                  Ipopt::Index* col, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (Ipopt::Index k = 0; k < nele; ++k) {
        row[k] = k / n_;
        col[k] = k % n_;
      }
      return true;
    }
    if (!Update(x)) return false;
    for (Ipopt::Index k = 0; k < nele; ++k) values[k] = jac_[static_cast<std::size_t>(k)];
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index m, const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    for (Ipopt::Index i = 0; i < n; ++i) x_[static_cast<std::size_t>(i)] = x[i];
    violation_ = 0.0;
    final_.values.assign(g, g + m);
    final_.multipliers.assign(lambda, lambda + m);
    for (Ipopt::Index j = 0; j < m; ++j) {
      violation_ = std::max(violation_, j < m - inequalities_ ? std::abs(g[j]) : std::max(g[j], 0.0));
    }
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  double violation_ = 0.0;
  int evaluations_ = 0;
  IpoptConstraints final_;

 private:
  // One model evaluation per distinct x serves f, ∇f, g and the Jacobian.
  bool Update(const Ipopt::Number* x) {
    bool same = valid_;
    for (int i = 0; i < n_ && same; ++i) same = cached_[static_cast<std::size_t>(i)] == x[i];
    if (same) return ok_;
    for (int i = 0; i < n_; ++i) cached_[static_cast<std::size_t>(i)] = x[i];
    ++evaluations_;
    ok_ = nlp_.Evaluate(x, f_, grad_.data(), g_.data(), jac_.data());
    for (double v : grad_) ok_ = ok_ && std::isfinite(v);
    for (double v : g_) ok_ = ok_ && std::isfinite(v);
    for (double v : jac_) ok_ = ok_ && std::isfinite(v);
    ok_ = ok_ && std::isfinite(f_);
    valid_ = true;
    return ok_;
  }

  SmallNlp& nlp_;
  std::vector<double>& x_;
  const std::vector<double>& lower_;
  const std::vector<double>& upper_;
  int n_, m_, inequalities_;
  double f_ = 0.0;
  std::vector<double> grad_, g_, jac_, cached_;
  bool valid_ = false, ok_ = false;
};

}  // namespace

SolverReport SolveWithIpopt(SmallNlp& nlp, std::vector<double>& x, const std::vector<double>& lower,
                            const std::vector<double>& upper, const IpoptOptions& options,
                            IpoptConstraints* constraints) {
  const auto start = std::chrono::steady_clock::now();
  SolverReport report;
  std::lock_guard<std::mutex> lock(IpoptMutex());
  Ipopt::SmartPtr<Adapter> adapter = new Adapter(nlp, x, lower, upper);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", options.tolerance);
  app->Options()->SetNumericValue("constr_viol_tol", options.constraint_tolerance);
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    report.status = SolverStatus::kNumericalFailure;
    report.message = "Ipopt could not be initialised";
    return report;
  }
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(adapter)));
  report.simulations = adapter->evaluations_;
  report.residual = adapter->violation_;
  if (constraints) *constraints = adapter->final_;
  switch (status) {
    case Ipopt::Solve_Succeeded:
      report.status = SolverStatus::kConverged;
      report.message = "Ipopt: optimal solution found";
      break;
    case Ipopt::Solved_To_Acceptable_Level:
      report.status = options.acceptable_is_converged ? SolverStatus::kConverged : SolverStatus::kMaxIterations;
      report.message = "Ipopt: solved to an acceptable level only";
      break;
    case Ipopt::Maximum_Iterations_Exceeded:
      report.status = SolverStatus::kMaxIterations;
      report.message = "Ipopt: maximum iterations exceeded";
      break;
    case Ipopt::Infeasible_Problem_Detected:
      report.status = SolverStatus::kNoSolution;
      report.message = "Ipopt: the constraints look infeasible";
      break;
    default:
      report.status = SolverStatus::kNumericalFailure;
      report.message = "Ipopt: failed (status " + std::to_string(static_cast<int>(status)) + ")";
      break;
  }
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats)) {
    report.iterations = stats->IterationCount();
  }
  report.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace brachio::design
