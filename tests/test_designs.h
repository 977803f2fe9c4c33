#pragma once
// The paper's 0.6 m designs made as `brachio design` makes them (design::DesignProblem, the
// library's solve, design::ToControllerConfig), for the tests that need a controller config.

#include <gtest/gtest.h>

#include <string>

#include "brachio/config/controller_config.h"
#include "brachio/design/problem.h"

namespace brachio::testing {

/// The problem of problems/paper-{ladder,swingup}-0.6.yaml on `model`: bars 0.6 m apart, a
/// 0.02 m capture tolerance; a swing-up searches (K_e, R) with the runtime's 3 V × 0.1 s kick
/// toward the bar ahead.
inline design::DesignProblem PaperProblem(design::ProblemKind kind, const std::string& model) {
  design::DesignProblem p;
  p.kind = kind;
  p.plant = model;
  p.spacings.values = {0.6};
  p.capture_tolerance = 0.02;
  if (kind == design::ProblemKind::kSwingUp) {
    p.kick.voltage = 3.0;
    p.kick.duration = 0.1;
    p.side = design::CaptureSide::kFront;
    p.search = true;
  }
  return p;
}

/// The ladder config for `model`.
inline config::ControllerConfig PaperLadderConfig(const std::string& model, const std::string& command) {
  const design::DesignProblem p = PaperProblem(design::ProblemKind::kLadder, model);
  const design::ProblemModels models = design::LoadModels(p);
  const design::LadderSolution s = design::SolveLadder(p, models, {});
  EXPECT_TRUE(s.converged()) << s.rungs.designs.front().report.message;
  return design::ToControllerConfig(p, models, s, command);
}

/// The searched swing-up config for `model`; `solution` receives the design when given.
inline config::ControllerConfig PaperSwingUpConfig(const std::string& model, const std::string& command,
                                                   design::SwingUpSolution* solution = nullptr) {
  const design::DesignProblem p = PaperProblem(design::ProblemKind::kSwingUp, model);
  const design::ProblemModels models = design::LoadModels(p);
  const design::SwingUpSolution s = design::SolveSwingUp(p, models);
  EXPECT_TRUE(s.converged()) << s.design.report.message;
  if (solution) *solution = s;
  return design::ToControllerConfig(p, models, s, command);
}

}  // namespace brachio::testing
