#pragma once
/// @file Robust ladder design: a config that keeps catching the bar when the robot differs
/// from its model.
///
/// The lever (measured, README "Robust design"): the elbow's Coulomb friction the controller
/// compensates. Under-compensated friction (a plant with more friction than the model) takes
/// energy the orbit needs and the gripper stops short of the bar; over-compensated friction
/// adds energy, and the gripper reaches the bar a little early and is caught. So the design
/// compensates ĉ2 = s·c2 and designs ω for that model by shooting (symmetric orbit), and the
/// outer search picks s to maximise the probability of completing the task over the sampled
/// robots, each candidate verified through the runtime stack (study/verify.h) on the same
/// samples (common random numbers). NLopt's DIRECT-L searches s; the candidates whose
/// successes are within 1 % of the samples of the best form the plateau, and its middle (or
/// the plateau's candidate nearest it) is the design, so it keeps a margin on both sides.

#include <string>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/design/problem.h"
#include "brachio/study/uncertainty.h"
#include "brachio/study/verify.h"

namespace brachio::study {

struct RobustLadderOptions {
  int samples = 200;           ///< samples per candidate (indices 0 .. samples − 1, the same for all)
  double scale_min = 0.8;      ///< the range of s = ĉ2 / c2
  double scale_max = 1.8;
  int evaluations = 30;        ///< candidates DIRECT-L may try
  int threads = 1;
  runtime::TaskStart start = runtime::TaskStart::kCeiling;
  int rungs = 3;
};

struct RobustCandidate {
  double scale = 1.0;
  double omega = 0.0;           ///< rad/s, the first rung's
  bool designed = false;        ///< the shooting design converged
  long successes = 0;
  double probability = 0.0;
};

struct RobustLadderResult {
  double scale = 1.0;                 ///< the chosen ĉ2 / c2
  config::ControllerConfig config;    ///< the robust config (its model: the compensated one)
  VerifyResult nominal;               ///< the nominal design (s = 1) on the same samples
  VerifyResult robust;                ///< the chosen design on the same samples
  std::vector<RobustCandidate> candidates;  ///< every candidate tried, in the order tried
  double wall_seconds = 0.0;
};

/// Designs the ladder problem `problem` (kind ladder, one ladder of rungs) robustly over `u`.
/// The plant's nominal model is `models.plant`. Throws InputError for a problem or an
/// uncertainty that cannot be used; a search where no candidate's design converges returns
/// the nominal design with its verification (scale 1).
RobustLadderResult DesignRobustLadder(const design::DesignProblem& problem, const design::ProblemModels& models,
                                      const Uncertainty& u, const RobustLadderOptions& options, const std::string& command);

}  // namespace brachio::study
