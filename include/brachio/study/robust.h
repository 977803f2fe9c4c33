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

#include <atomic>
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
  /// When it holds a non-zero value (a stop signal's number, common/stop_signals.h), the
  /// search stops: no more candidates, and the verification in flight ends early.
  const std::atomic<int>* stop = nullptr;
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
  int stopped_by = 0;  ///< the stop flag's value when the search stopped before its end (no design then), else 0
  bool stopped() const noexcept { return stopped_by != 0; }
};

/// Designs the ladder problem `problem` (kind ladder, one ladder of rungs) robustly over `u`.
/// The plant's nominal model is `models.plant`. Throws InputError for a problem or an
/// uncertainty that cannot be used; a search where no candidate's design converges returns
/// the nominal design with its verification (scale 1).
RobustLadderResult DesignRobustLadder(const design::DesignProblem& problem, const design::ProblemModels& models,
                                      const Uncertainty& u, const RobustLadderOptions& options, const std::string& command);

/// Robust swing-up design: the gains (K_e, R) and the elbow friction the laws compensate
/// (s·c2, as for the ladder; one model serves the swing-up and the rungs), chosen for the
/// probability that the whole task from hanging (kick, swing-up, capture, then the rungs)
/// completes over the sampled robots. Capture-consistent designs fill only small islands of the
/// (K_e, R) box, where a global search rarely lands (DIRECT-L with 60 evaluations found none
/// on the paper's swing-up), so for each s a grid is screened with one nominal rollout per cell
/// (the capture map) and every capture-consistent cell is verified through the runtime on the
/// first half of the samples; the best `finalists` are verified on all of them and the best of
/// those is the design (ties: the smaller s). The drive limits hold with the problem's
/// limit_margin in each candidate's nominal rollout.
struct RobustSwingUpOptions {
  int samples = 200;
  int grid_ke = 40;      ///< screening grid over the box
  int grid_ratio = 21;
  std::vector<double> scales = {1.0, 1.15, 1.3, 1.45};  ///< compensation scales s tried
  int finalists = 5;
  int threads = 1;
  int rungs = 3;
  /// As RobustLadderOptions::stop.
  const std::atomic<int>* stop = nullptr;
};

struct RobustGains {
  double ke = 0.0, energy_ratio = 0.0;
  double scale = 1.0;     ///< the compensated elbow friction over the model's
  bool designed = false;  ///< capture-consistent within the limits in the nominal rollout
  long successes = 0;
  double probability = 0.0;
};

struct RobustSwingUpResult {
  double ke = 0.0, energy_ratio = 0.0;
  double scale = 1.0;
  config::ControllerConfig config;
  VerifyResult nominal;  ///< the problem's own design (searched or given) on the same samples
  VerifyResult robust;
  std::vector<RobustGains> candidates;  ///< the problem's own design first, then each screened cell (half the samples)
  long screened = 0;                    ///< grid cells screened by one nominal rollout
  double wall_seconds = 0.0;
  int stopped_by = 0;  ///< as RobustLadderResult::stopped_by
  bool stopped() const noexcept { return stopped_by != 0; }
};

RobustSwingUpResult DesignRobustSwingUp(const design::DesignProblem& problem, const design::ProblemModels& models,
                                        const Uncertainty& u, const RobustSwingUpOptions& options, const std::string& command);

}  // namespace brachio::study
