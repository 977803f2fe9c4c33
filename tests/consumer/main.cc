// Uses brachio through its public API only: designs the paper's 0.6 m ladder for the Table 1
// robot and checks the frequency. Exit status 0 when the design converged to the expected ω.
#include <cmath>
#include <cstdio>

#include "brachio/design/ladder.h"
#include "brachio/model/model_io.h"

int main() {
  const brachio::design::LadderDesign design = brachio::design::DesignLadder(
      brachio::design::LadderProblemFor(brachio::model::LoadModel("table1"), 0.6), {});
  // ω of the symmetric 0.6 m ladder for table1 (tests/config_test.cc carries all its digits);
  // 1e-6 rad/s is the accuracy a design needs (ladder.h), far above the solver's 1e-9.
  const double expected_omega = 3.3587702;  // rad/s
  const double error = std::abs(design.omega - expected_omega);
  std::printf("table1, d = 0.6 m: %s, omega = %.9f rad/s (expected %.7f, |error| = %.1e)\n",
              brachio::design::SolverStatusName(design.report.status), design.omega, expected_omega,
              error);
  if (!design.report.converged() || !(error < 1e-6)) {
    std::fprintf(stderr, "consumer: the ladder design did not converge to the expected omega: %s\n",
                 design.report.message.c_str());
    return 1;
  }
  return 0;
}
