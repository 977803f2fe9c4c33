#include "brachio/study/robust.h"

#include <fmt/format.h>
#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "brachio/common/error.h"

namespace brachio::study {
namespace {

struct Evaluated {
  RobustCandidate candidate;
  std::optional<config::ControllerConfig> config;
  VerifyResult verified;
};

class Search {
 public:
  Search(const design::DesignProblem& problem, const design::ProblemModels& models, const Uncertainty& u,
         const RobustLadderOptions& options, const std::string& command)
      : problem_(problem), models_(models), u_(u), options_(options), command_(command) {
    verify_.samples = options.samples;
    verify_.start = options.start;
    verify_.rungs = options.rungs;
    verify_.threads = options.threads;
  }

  // The design with the elbow's compensated Coulomb friction s·c2, verified on the samples.
  Evaluated Evaluate(double scale) {
    Evaluated e;
    e.candidate.scale = scale;
    design::ProblemModels m = models_;
    m.controller.parameters.c2 = models_.controller.parameters.c2 * scale;
    // The orbit is designed on the compensated model as the plant too: the law then assumes the
    // friction it compensates, and ω makes that model's swing symmetric.
    m.plant = m.controller;
    if (scale != 1.0) {
      m.controller.name = fmt::format("{}-c2x{:.4g}", models_.controller.name, scale);
      m.controller.description = fmt::format("{}; elbow Coulomb friction compensated as {:.4g} x {} N*m (robust design)",
                                             models_.controller.description, scale, models_.controller.parameters.c2);
      m.plant = m.controller;
    }
    const design::LadderSolution s = design::SolveLadder(problem_, m, design::LadderOptions{});
    if (!s.converged()) {
      e.candidate.designed = false;
      candidates_.push_back(e.candidate);
      return e;
    }
    e.config = design::ToControllerConfig(problem_, m, s, command_);
    e.candidate.designed = true;
    e.candidate.omega = e.config->rungs.front().omega;
    e.verified = Verify(*e.config, models_.plant.parameters, u_, verify_);
    e.candidate.successes = e.verified.successes;
    e.candidate.probability = e.verified.success_probability;
    candidates_.push_back(e.candidate);
    return e;
  }

  std::vector<RobustCandidate> candidates_;

 private:
  const design::DesignProblem& problem_;
  const design::ProblemModels& models_;
  const Uncertainty& u_;
  const RobustLadderOptions& options_;
  const std::string& command_;
  VerifyOptions verify_;
};

struct NloptData {
  Search* search;
  std::vector<Evaluated>* evaluated;
};

double Objective(unsigned, const double* x, double*, void* data) {
  auto* d = static_cast<NloptData*>(data);
  d->evaluated->push_back(d->search->Evaluate(x[0]));
  const Evaluated& e = d->evaluated->back();
  // Maximise successes; a design that did not converge is the worst.
  return e.candidate.designed ? -static_cast<double>(e.candidate.successes) : 1.0;
}

}  // namespace

RobustLadderResult DesignRobustLadder(const design::DesignProblem& problem, const design::ProblemModels& models,
                                      const Uncertainty& u, const RobustLadderOptions& options, const std::string& command) {
  if (problem.kind != design::ProblemKind::kLadder) throw InputError(problem.Origin(), "kind", "a robust ladder design needs a ladder problem");
  if (!(options.scale_min > 0.0 && options.scale_min < options.scale_max && options.scale_max <= 10.0)) {
    throw InputError("robust options", "scale", "expected 0 < scale_min < scale_max <= 10");
  }
  if (options.evaluations < 3 || options.evaluations > 1000) throw InputError("robust options", "evaluations", "expected 3 to 1000");
  const auto start = std::chrono::steady_clock::now();
  Search search(problem, models, u, options, command);
  RobustLadderResult result;
  Evaluated nominal = search.Evaluate(1.0);
  if (!nominal.config) throw InputError(problem.Origin(), "spacing", "the nominal ladder design did not converge");
  result.nominal = nominal.verified;

  std::vector<Evaluated> evaluated;
  evaluated.push_back(nominal);
  NloptData data{&search, &evaluated};
  nlopt_opt opt = nlopt_create(NLOPT_GN_DIRECT_L, 1);
  const double lo = options.scale_min, hi = options.scale_max;
  nlopt_set_lower_bounds(opt, &lo);
  nlopt_set_upper_bounds(opt, &hi);
  nlopt_set_min_objective(opt, &Objective, &data);
  nlopt_set_maxeval(opt, options.evaluations);
  nlopt_set_stopval(opt, -static_cast<double>(options.samples) - 0.5);  // never: keep exploring the plateau
  double x = 0.5 * (lo + hi), f = 0.0;
  nlopt_optimize(opt, &x, &f);  // its status does not matter: the candidates are kept
  nlopt_destroy(opt);

  // The best count, and the middle of the scales that reached it (a margin both ways).
  long best = -1;
  for (const Evaluated& e : evaluated) {
    if (e.candidate.designed) best = std::max(best, e.candidate.successes);
  }
  // Counts within 1 % of the samples of the best are the same to the sampling's resolution:
  // the plateau is where they lie, and its middle keeps a margin both ways.
  const long slack = std::max<long>(1, std::lround(0.01 * options.samples));
  double plateau_lo = std::numeric_limits<double>::infinity(), plateau_hi = -plateau_lo;
  for (const Evaluated& e : evaluated) {
    if (e.candidate.designed && e.candidate.successes >= best - slack) {
      plateau_lo = std::min(plateau_lo, e.candidate.scale);
      plateau_hi = std::max(plateau_hi, e.candidate.scale);
    }
  }
  const Evaluated* chosen = nullptr;
  if (plateau_hi > plateau_lo) {
    evaluated.push_back(search.Evaluate(0.5 * (plateau_lo + plateau_hi)));
    if (evaluated.back().candidate.designed && evaluated.back().candidate.successes >= best - slack) chosen = &evaluated.back();
  }
  if (!chosen) {
    const double middle = 0.5 * (plateau_lo + plateau_hi);
    for (const Evaluated& e : evaluated) {
      if (!e.candidate.designed || e.candidate.successes < best - slack) continue;
      if (!chosen || std::abs(e.candidate.scale - middle) < std::abs(chosen->candidate.scale - middle)) chosen = &e;
    }
  }
  result.scale = chosen->candidate.scale;
  result.config = *chosen->config;
  result.robust = chosen->verified;
  result.candidates = search.candidates_;
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace brachio::study
