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

// The stop flag's value: 0 when none is set or no stop was asked.
int StopAsked(const std::atomic<int>* stop) { return stop ? stop->load() : 0; }

// The models a candidate is designed on: the elbow friction compensated as scale × the
// controller model's, and the orbit designed on that model as the plant too, so the law assumes
// the friction it compensates.
design::ProblemModels Compensated(const design::ProblemModels& models, double scale) {
  design::ProblemModels m = models;
  if (scale != 1.0) {
    m.controller.parameters.c2 = models.controller.parameters.c2 * scale;
    m.controller.name = fmt::format("{}-c2x{:.4g}", models.controller.name, scale);
    m.controller.description = fmt::format("{}; elbow Coulomb friction compensated as {:.4g} x {} N*m (robust design)",
                                           models.controller.description, scale, models.controller.parameters.c2);
  }
  m.plant = m.controller;
  return m;
}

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
    verify_.hooks.stop = options.stop;
  }

  // The stop signal's number once a stop was asked, else 0.
  int Stopped() const { return StopAsked(options_.stop); }

  // The design with the elbow's compensated Coulomb friction s·c2, verified on the samples
  // (nothing once a stop was asked: not designed, and not kept as a candidate).
  Evaluated Evaluate(double scale) {
    Evaluated e;
    e.candidate.scale = scale;
    if (Stopped()) return e;
    const design::ProblemModels m = Compensated(models_, scale);
    const design::LadderSolution s = design::SolveLadder(problem_, m, design::LadderOptions{});
    if (!s.converged()) {
      e.candidate.designed = false;
      candidates_.push_back(e.candidate);
      return e;
    }
    e.config = design::ToControllerConfig(problem_, m, s, command_);
    e.candidate.designed = true;
    e.candidate.omega = e.config->rungs.front().omega;
    e.verified = Verify(*e.config, models_.plant, u_, verify_);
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
  nlopt_opt opt;
};

double Objective(unsigned, const double* x, double*, void* data) {
  auto* d = static_cast<NloptData*>(data);
  d->evaluated->push_back(d->search->Evaluate(x[0]));
  if (d->search->Stopped()) nlopt_force_stop(d->opt);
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
  const auto stopped = [&] {
    result.stopped_by = search.Stopped();
    result.candidates = search.candidates_;
    return result.stopped();
  };
  Evaluated nominal = search.Evaluate(1.0);
  if (stopped()) return result;
  if (!nominal.config) throw InputError(problem.Origin(), "spacing", "the nominal ladder design did not converge");
  result.nominal = nominal.verified;

  std::vector<Evaluated> evaluated;
  evaluated.push_back(nominal);
  nlopt_opt opt = nlopt_create(NLOPT_GN_DIRECT_L, 1);
  NloptData data{&search, &evaluated, opt};
  const double lo = options.scale_min, hi = options.scale_max;
  nlopt_set_lower_bounds(opt, &lo);
  nlopt_set_upper_bounds(opt, &hi);
  nlopt_set_min_objective(opt, &Objective, &data);
  nlopt_set_maxeval(opt, options.evaluations);
  nlopt_set_stopval(opt, -static_cast<double>(options.samples) - 0.5);  // never: keep exploring the plateau
  double x = 0.5 * (lo + hi), f = 0.0;
  nlopt_optimize(opt, &x, &f);  // its status does not matter: the candidates are kept
  nlopt_destroy(opt);
  if (stopped()) return result;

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
    if (stopped()) return result;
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

namespace {

struct GainsEvaluated {
  RobustGains gains;
  std::optional<config::ControllerConfig> config;
  VerifyResult verified;
};

}  // namespace

RobustSwingUpResult DesignRobustSwingUp(const design::DesignProblem& problem_given, const design::ProblemModels& models,
                                        const Uncertainty& u, const RobustSwingUpOptions& options, const std::string& command) {
  if (problem_given.kind != design::ProblemKind::kSwingUp) {
    throw InputError(problem_given.Origin(), "kind", "a robust swing-up design needs a swing-up problem");
  }
  if (options.grid_ke < 2 || options.grid_ratio < 2 || options.grid_ke * options.grid_ratio > 20000) {
    throw InputError("robust options", "grid", "expected 2 to 20,000 cells in the screening grid");
  }
  if (options.scales.empty()) throw InputError("robust options", "scales", "expected at least one compensation scale");
  const auto start = std::chrono::steady_clock::now();
  // The config's design: aimed at the bar ahead with the runtime's kick.
  const design::DesignProblem problem = design::ForConfig(problem_given);
  design::RequireConfigurable(problem);
  VerifyOptions full;
  full.samples = options.samples;
  full.start = runtime::TaskStart::kHanging;
  full.rungs = options.rungs;
  full.threads = options.threads;
  full.hooks.stop = options.stop;
  VerifyOptions screen = full;
  screen.samples = std::max(10, options.samples / 2);  // the first half of the same samples

  RobustSwingUpResult result;
  const auto stopped = [&] { return (result.stopped_by = StopAsked(options.stop)) != 0; };
  // A candidate's design verified on the samples (nothing once a stop was asked).
  const auto evaluate = [&](const design::ProblemModels& m, double scale, double ke, double ratio,
                            const VerifyOptions& v) {
    GainsEvaluated e;
    e.gains.ke = ke;
    e.gains.energy_ratio = ratio;
    e.gains.scale = scale;
    if (stopped()) return e;
    design::DesignProblem p = problem;
    p.search = false;
    p.ke = ke;
    p.energy_ratio = ratio;
    const design::SwingUpSolution s = design::SolveSwingUp(p, m);
    if (!s.converged()) return e;
    e.config = design::ToControllerConfig(p, m, s, command);
    e.gains.designed = true;
    e.verified = Verify(*e.config, models.plant, u, v);
    e.gains.successes = e.verified.successes;
    e.gains.probability = e.verified.success_probability;
    return e;
  };

  // The problem's own design (its search, or its gains) on the samples.
  const design::SwingUpSolution nominal = design::SolveSwingUp(problem, models);
  if (!nominal.converged()) throw InputError(problem.Origin(), "swingup", "the nominal swing-up design did not converge");
  const config::ControllerConfig nominal_config = design::ToControllerConfig(problem, models, nominal, command);
  result.nominal = Verify(nominal_config, models.plant, u, full);
  if (stopped()) return result;
  GainsEvaluated own;
  own.gains = {nominal.design.ke, nominal.design.energy_ratio, 1.0, true, result.nominal.successes,
               result.nominal.success_probability};
  own.config = nominal_config;
  own.verified = result.nominal;

  // Stage 1: per compensation scale, screen the (K_e, R) grid with one nominal rollout per cell
  // (capture-consistent designs fill only small islands of the box, where a global search
  // rarely lands), and verify each capture-consistent cell on the first half of the samples.
  const double lo[2] = {problem.box.ke_min, problem.box.ratio_min}, hi[2] = {problem.box.ke_max, problem.box.ratio_max};
  std::vector<double> ke_grid, ratio_grid;
  for (int i = 0; i < options.grid_ke; ++i) ke_grid.push_back(lo[0] + (hi[0] - lo[0]) * i / (options.grid_ke - 1));
  for (int j = 0; j < options.grid_ratio; ++j) ratio_grid.push_back(lo[1] + (hi[1] - lo[1]) * j / (options.grid_ratio - 1));
  std::vector<GainsEvaluated> screened;
  for (const double scale : options.scales) {
    if (stopped()) return result;
    const design::ProblemModels m = Compensated(models, scale);
    double ladder_omega = 0.0;
    const design::SwingUpProblem base = design::SwingUpProblemOf(problem, m, ladder_omega);
    const design::CaptureMap map = design::EvaluateCaptureMap(base, ke_grid, ratio_grid, options.threads, nullptr);
    result.screened += static_cast<long>(map.cells.size());
    for (std::size_t i = 0; i < ke_grid.size(); ++i) {
      for (std::size_t j = 0; j < ratio_grid.size(); ++j) {
        if (!map.at(i, j).capture_consistent) continue;
        GainsEvaluated e = evaluate(m, scale, ke_grid[i], ratio_grid[j], screen);
        if (e.gains.designed) screened.push_back(std::move(e));
      }
    }
  }
  // Stage 2: the best few on all the samples, then the best of those (ties: the smaller
  // compensation, then the problem's own design).
  std::sort(screened.begin(), screened.end(),
            [](const GainsEvaluated& a, const GainsEvaluated& b) { return a.gains.successes > b.gains.successes; });
  result.candidates.push_back(own.gains);
  const GainsEvaluated* chosen = &own;
  std::vector<GainsEvaluated> finalists;
  for (std::size_t k = 0; k < screened.size() && k < static_cast<std::size_t>(options.finalists); ++k) {
    const RobustGains& g = screened[k].gains;
    finalists.push_back(evaluate(Compensated(models, g.scale), g.scale, g.ke, g.energy_ratio, full));
  }
  if (stopped()) return result;
  for (const GainsEvaluated& e : screened) result.candidates.push_back(e.gains);
  for (const GainsEvaluated& e : finalists) {
    if (!e.gains.designed) continue;
    if (e.gains.successes > chosen->gains.successes ||
        (e.gains.successes == chosen->gains.successes && chosen != &own && e.gains.scale < chosen->gains.scale)) {
      chosen = &e;
    }
  }
  result.ke = chosen->gains.ke;
  result.energy_ratio = chosen->gains.energy_ratio;
  result.scale = chosen->gains.scale;
  result.config = *chosen->config;
  result.robust = chosen->verified;
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace brachio::study
