#pragma once
/// @file One status and report type for every design solver (shooting, searches, NLPs).
///
/// A solver never throws for numerical trouble: it returns a status, counters and a message.
/// Only kConverged means the answer meets the requested tolerance.

#include <string>

#include "brachio/common/enum_names.h"

namespace brachio::design {

enum class SolverStatus {
  kConverged,         ///< the residual and step meet the tolerances
  kNoSolution,        ///< no physical solution exists in the searched range (a result)
  kMaxIterations,     ///< the iteration budget ran out before convergence
  kNumericalFailure,  ///< a simulation or linear solve failed
};
inline constexpr ChoiceName<SolverStatus> kSolverStatusNames[] = {
    {"converged", SolverStatus::kConverged},
    {"no_solution", SolverStatus::kNoSolution},
    {"max_iterations", SolverStatus::kMaxIterations},
    {"numerical_failure", SolverStatus::kNumericalFailure}};
constexpr NameList<SolverStatus> Names(SolverStatus) noexcept { return kSolverStatusNames; }
inline const char* SolverStatusName(SolverStatus status) noexcept { return NameOf(status); }

struct SolverReport {
  SolverStatus status = SolverStatus::kNumericalFailure;
  std::string message;
  int iterations = 0;          ///< Newton/Brent iterations of the final refinement
  int simulations = 0;         ///< simulations run in all (scan, refinement, checks)
  long rhs_evaluations = 0;    ///< right-hand-side evaluations over all simulations
  double residual = 0.0;       ///< final residual (units of the condition)
  double solve_seconds = 0.0;  ///< wall time of the solve itself, s

  bool converged() const noexcept { return status == SolverStatus::kConverged; }
};

}  // namespace brachio::design
