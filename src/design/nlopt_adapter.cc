// The one file that talks to NLopt (2.7). NLopt 2.7 has no lambda overload: the objective is
// passed through a context pointer that outlives optimize(); exceptions never cross it.
#include <nlopt.hpp>

#include <chrono>
#include <cmath>
#include <limits>

#include "brachio/design/optimizers.h"

namespace brachio::design {
namespace {

struct Context {
  const BoxObjective* f;
  int evaluations = 0;
  bool failed = false;
};

double Trampoline(unsigned n, const double* x, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  (void)grad;  // derivative-free algorithms only
  ++c->evaluations;
  try {
    const double v = (*c->f)(std::vector<double>(x, x + n));
    if (!std::isfinite(v)) {
      c->failed = true;
      return std::numeric_limits<double>::max();
    }
    return v;
  } catch (...) {
    c->failed = true;
    return std::numeric_limits<double>::max();
  }
}

}  // namespace

SolverReport MinimizeBox(const BoxObjective& f, std::vector<double>& x, const std::vector<double>& lower,
                         const std::vector<double>& upper, BoxAlgorithm algorithm, int max_evaluations,
                         unsigned seed, double* best_value) {
  const auto start = std::chrono::steady_clock::now();
  SolverReport report;
  Context context{&f};
  nlopt::srand(seed);
  const bool global = algorithm == BoxAlgorithm::kGlobalDirect;
  nlopt::opt opt(global ? nlopt::GN_DIRECT_L : nlopt::LN_SBPLX, static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  opt.set_min_objective(&Trampoline, &context);
  opt.set_maxeval(max_evaluations);
  if (!global) {
    opt.set_xtol_rel(1e-6);
    opt.set_ftol_abs(1e-9);
  }
  double value = std::numeric_limits<double>::infinity();
  nlopt::result code = nlopt::FAILURE;
  try {
    code = opt.optimize(x, value);
  } catch (const std::exception& e) {
    report.status = SolverStatus::kNumericalFailure;
    report.message = std::string("NLopt failed: ") + e.what();
  }
  report.iterations = context.evaluations;
  report.simulations = context.evaluations;
  report.residual = value;
  if (best_value) *best_value = value;
  if (!report.message.empty()) {
    // status already set
  } else if (code == nlopt::MAXEVAL_REACHED) {
    report.status = global ? SolverStatus::kConverged : SolverStatus::kMaxIterations;
    report.message = global ? "global search used its evaluation budget" : "local polish ran out of evaluations";
  } else if (code > 0) {
    report.status = SolverStatus::kConverged;
    report.message = "stopping tolerance met";
  } else {
    report.status = SolverStatus::kNumericalFailure;
    report.message = "NLopt returned an error code";
  }
  if (context.failed && report.status == SolverStatus::kConverged) report.message += " (some evaluations failed)";
  report.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace brachio::design
