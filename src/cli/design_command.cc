// `brachio design FILE.yaml`, `brachio design ladder` and `brachio design swingup`: flags into a
// design::DesignProblem (a problem file's fields, each flag overriding the field of the same
// meaning), the library's solve, and what it prints.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <map>
#include <optional>

#include "brachio/common/exit_status.h"
#include "brachio/common/stop_signals.h"
#include "brachio/common/error.h"
#include "brachio/config/controller_config.h"
#include "brachio/design/ladder_report.h"
#include "brachio/design/problem.h"
#include "brachio/design/swingup_report.h"
#include "brachio/io/csv.h"
#include "brachio/io/plot.h"
#include "brachio/study/robust.h"
#include "cli_util.h"
#include "commands.h"
#include "design_flags.h"

namespace brachio::cli {
namespace {

// Flags that belong to the other kind of problem are refused rather than ignored.
void RefuseOtherKindFlags(const design::DesignProblem& p, const DesignFlags& f) {
  const bool ladder = p.kind == design::ProblemKind::kLadder;
  const std::vector<std::pair<bool, const char*>> swingup_only = {
      {f.omega.has_value(), "--omega"}, {f.ke.has_value(), "--ke"}, {f.energy_ratio.has_value(), "--energy-ratio"},
      {f.kick_speed.has_value(), "--kick-speed"}, {f.kick_voltage.has_value(), "--kick-voltage"},
      {f.kick_duration.has_value(), "--kick-duration"}, {f.horizon.has_value(), "--horizon"},
      {f.side.has_value(), "--side"}, {f.search, "--search"}, {f.objective.has_value(), "--objective"},
      {f.ke_range.has_value(), "--ke-range"}, {f.ratio_range.has_value(), "--ratio-range"},
      {f.seed.has_value(), "--seed"}, {f.limit_margin.has_value(), "--limit-margin"}};
  const std::vector<std::pair<bool, const char*>> ladder_only = {
      {f.condition.has_value(), "--condition"}, {f.all_roots, "--all-roots"}, {!f.table.empty(), "--table"},
      {!f.plot.empty(), "--plot"}};
  for (const auto& [given, flag] : ladder ? swingup_only : ladder_only) {
    if (given) {
      throw InputError(flag, "", fmt::format("only for a {} problem (this one is kind {})", ladder ? "swingup" : "ladder",
                                             design::ProblemKindName(p.kind)));
    }
  }
}

// --- ladder ------------------------------------------------------------------------------------

int PrintLadder(const design::DesignProblem& p, const design::ProblemModels& m, const design::LadderSolution& s,
                const DesignFlags& f) {
  const design::LadderRungs& r = s.rungs;
  const bool converged = s.converged();
  const std::string condition = design::LadderConditionName(p.condition);
  if (s.family) {
    io::Table table;
    table.columns = design::FamilyColumns();
    double total = 0.0;
    for (std::size_t i = 0; i < r.designs.size(); ++i) {
      table.rows.push_back(design::FamilyRow(r.designs[i], r.spacings[i]));
      total += r.designs[i].report.solve_seconds;
    }
    if (!f.plot.empty()) {
      design::PlotFamily({{m.plant.name, table}}, f.plot,
                         fmt::format("ladder omega against bar spacing ({} condition, {})", condition, m.plant.name));
    }
    if (!f.table.empty()) io::WriteCsv(f.table, table);  // after the figure, which can fail
    if (f.json) {
      nlohmann::json rows = nlohmann::json::array();
      for (std::size_t i = 0; i < r.designs.size(); ++i) {
        rows.push_back(design::LadderDesignJson(r.designs[i], r.problems[i], m.plant.name));
      }
      std::cout << nlohmann::json({{"model", m.plant.name}, {"condition", condition}, {"spacings", r.spacings.size()},
                                   {"converged", converged}, {"solve_seconds", total}, {"designs", rows}})
                       .dump(2)
                << "\n";
    } else {
      if (f.table.empty()) std::cout << io::ToCsv(table);
      std::cout << fmt::format("brachio design ladder: {} spacings from {} to {} m on {} ({} condition): {} converged, "
                               "{:.1f} ms in all\n",
                               r.spacings.size(), r.spacings.front(), r.spacings.back(), m.plant.name, condition,
                               converged ? "all" : "not all", 1e3 * total);
      if (!f.table.empty()) std::cout << fmt::format("  wrote {}\n", f.table);
      if (!f.plot.empty()) std::cout << fmt::format("  wrote {}\n", f.plot);
    }
    return converged ? kExitCompleted : kExitTaskFailed;
  }

  if (f.json) {
    if (r.designs.size() == 1 && r.ladder.regular()) {
      nlohmann::json j = design::LadderDesignJson(r.designs[0], r.problems[0], m.plant.name);
      if (!f.output.empty() && converged) j["config"] = f.output;
      std::cout << j.dump(2) << "\n";
    } else {
      nlohmann::json rows = nlohmann::json::array();
      for (std::size_t i = 0; i < r.designs.size(); ++i) {
        rows.push_back(design::LadderDesignJson(r.designs[i], r.problems[i], m.plant.name));
        if (i < r.arms.size() && r.arms[i] != config::RungArm::kEither) rows.back()["arm"] = NameOf(r.arms[i]);
      }
      nlohmann::json bars = nlohmann::json::array();
      for (const world::Point& b : r.ladder.bars()) bars.push_back({{"x", b.x}, {"y", b.y}});
      nlohmann::json j = {{"model", m.plant.name}, {"converged", converged}, {"bars", bars}, {"rungs", rows},
                          {"rungs_designed", converged ? r.designs.size() : r.designs.size() - 1},
                          {"rungs_asked", r.ladder.rungs()}};
      j["stopped"] = r.stopped.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.stopped);
      if (!f.output.empty() && converged) j["config"] = f.output;
      std::cout << j.dump(2) << "\n";
    }
    return converged ? kExitCompleted : kExitTaskFailed;
  }
  for (std::size_t i = 0; i < r.designs.size(); ++i) {
    const design::LadderDesign& d = r.designs[i];
    const design::LadderProblem& rung = r.problems[i];
    const std::string bars =
        rung.Mirrored() && rung.target[1] == 0.0
            ? fmt::format("d = {:.6g} m", r.spacings[i])
            : rung.target[1] == 0.0 && rung.rear[1] == 0.0
                  ? fmt::format("d = {:.6g} m after {:.6g} m", r.spacings[i], -rung.rear[0])
                  : fmt::format("rung {}: the bar ({:.4g}, {:+.4g}) m from the pivot, from the bar ({:.4g}, {:+.4g}) m",
                                i + 1, rung.target[0], rung.target[1], rung.rear[0], rung.rear[1]);
    const config::RungArm arm = i < r.arms.size() ? r.arms[i] : config::RungArm::kEither;
    std::cout << fmt::format("brachio design ladder: {} on {}{} ({} condition, controller model {})\n", bars, m.plant.name,
                             arm == config::RungArm::kEither ? "" : fmt::format(", arm {} on the pivot", NameOf(arm)),
                             design::LadderConditionName(r.conditions[i]), m.controller.name);
    if (d.report.converged()) {
      std::cout << fmt::format("  omega            {:.6f} rad/s (locomotion time pi/omega = {:.4f} s){}\n", d.omega,
                               d.locomotion_time,
                               rung.Center() == 0.0 ? "" : fmt::format(", theta about theta_c = {:.4f} rad", rung.Center()));
      std::cout << fmt::format("  arrival          miss {:.3g} m, gripper speed {:.3g} m/s at t = {:.4f} s\n",
                               d.capture_error, d.arrival_speed, d.arrival_time);
      std::cout << fmt::format("  peaks            |v_r| {:.3f} V (limit {} V), |theta2_dot| {:.3f} rad/s (limit {:.3f}){}\n",
                               d.peak_voltage, m.plant.limits.voltage, d.peak_elbow_speed, m.plant.limits.elbow_speed,
                               d.within_limits ? "" : "  EXCEEDS THE LIMITS");
    } else {
      std::cout << fmt::format("  no design: {}\n", d.report.message);
    }
    std::cout << fmt::format("  solver           {}, {} iterations, {} simulations, residual {:.2g}, {:.2f} ms\n",
                             design::SolverStatusName(d.report.status), d.report.iterations, d.report.simulations,
                             d.report.residual, 1e3 * d.report.solve_seconds);
    for (const auto& root : d.roots) {
      if (f.all_roots || !root.physical) {
        std::cout << fmt::format("  other root       omega {:.6f} rad/s: {}\n", root.omega,
                                 root.physical ? "physical" : root.rejection);
      }
    }
  }
  if (!r.stopped.empty()) {
    std::cout << fmt::format("brachio design ladder: stopped after {} of {} rungs: {}\n", r.designs.size() - 1,
                             r.ladder.rungs(), r.stopped);
  }
  return converged ? kExitCompleted : kExitTaskFailed;
}

// The robust designs' own flags, checked, and the uncertainty file they name. A robust design
// chooses the controller's model itself.
study::Uncertainty RobustInputs(const design::ProblemModels& m, const DesignFlags& f) {
  if (m.plant.parameters != m.controller.parameters) {
    throw InputError("--controller-model", "", "a robust design chooses the controller's model itself: drop --controller-model");
  }
  if (f.robust_samples < 10 || f.robust_samples > 100000) {
    throw InputError("--robust-samples", "", fmt::format("{}: expected 10 to 100,000", f.robust_samples));
  }
  if (f.threads < 1 || f.threads > 256) throw InputError("-j", "", fmt::format("{}: expected 1 to 256 threads", f.threads));
  return study::LoadUncertainty(f.robust);
}

// What a robust config records: the robot's own model, the uncertainty file and its hash, and
// the verified probability beside the nominal design's on the same samples (`task`: what each
// sample ran).
void StampRobust(config::ControllerConfig& cfg, const design::DesignProblem& p, const DesignFlags& f,
                 const study::Uncertainty& u, const study::VerifyResult& robust, const study::VerifyResult& nominal,
                 const std::string& task) {
  cfg.provenance.nominal_robot = p.plant;
  cfg.provenance.uncertainty = f.robust;
  cfg.provenance.uncertainty_sha256 = u.sha256;
  cfg.provenance.verified = fmt::format(
      "p = {:.4f}, 95 % interval [{:.4f}, {:.4f}]: {} of {} samples {} (lock-step, simulated robot); the nominal design: "
      "p = {:.4f} [{:.4f}, {:.4f}] on the same samples",
      robust.success_probability, robust.interval.low, robust.interval.high, robust.successes, robust.samples, task,
      nominal.success_probability, nominal.interval.low, nominal.interval.high);
}

// How a robust design stopped by `signal` (SIGINT, SIGTERM, SIGHUP) ends: one line on stderr,
// nothing written, exit 1.
int RobustStopped(const char* command, int signal) {
  std::cerr << fmt::format("{}: stopped by {} before the search ended; no config written\n", command, StopSignalName(signal));
  return kExitTaskFailed;
}

// The JSON both robust designs print, before their own fields.
nlohmann::json RobustJson(const DesignFlags& f, const study::Uncertainty& u, const study::VerifyResult& robust,
                          const study::VerifyResult& nominal, double wall_seconds) {
  return {{"samples", robust.samples},
          {"success_probability", robust.success_probability},
          {"ci_low", robust.interval.low},
          {"ci_high", robust.interval.high},
          {"nominal_success_probability", nominal.success_probability},
          {"nominal_ci_low", nominal.interval.low},
          {"nominal_ci_high", nominal.interval.high},
          {"uncertainty", f.robust},
          {"uncertainty_sha256", u.sha256},
          {"wall_seconds", wall_seconds},
          {"output", f.output.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.output)}};
}

// `design ladder --robust U.yaml`: the elbow friction the law compensates, chosen for the
// probability of completing the task over the sampled robots (study/robust.h).
int RunRobustLadder(const design::DesignProblem& p, const design::ProblemModels& m, const DesignFlags& f) {
  if (f.all_roots || p.spacings.form == design::Spacings::Form::kFamily) {
    throw InputError("--robust", "", "a robust design is for one ladder: give --spacing D (no family, no --all-roots)");
  }
  const study::Uncertainty u = RobustInputs(m, f);
  study::RobustLadderOptions o;
  o.samples = f.robust_samples;
  o.threads = f.threads;
  StopOnSignals stop;
  o.stop = &stop.flag();
  const study::RobustLadderResult r = study::DesignRobustLadder(p, m, u, o, f.command_line);
  if (r.stopped()) return RobustStopped("brachio design ladder --robust", r.stopped_by);
  config::ControllerConfig cfg = r.config;
  StampRobust(cfg, p, f, u, r.robust, r.nominal, fmt::format("completed {} rungs from the ceiling", o.rungs));
  nlohmann::json candidates = nlohmann::json::array();
  for (const study::RobustCandidate& c : r.candidates) {
    candidates.push_back({{"c2_scale", c.scale}, {"omega", c.designed ? nlohmann::json(c.omega) : nlohmann::json(nullptr)},
                          {"successes", c.successes}, {"success_probability", c.probability}});
  }
  if (f.json) {
    nlohmann::json j = RobustJson(f, u, r.robust, r.nominal, r.wall_seconds);
    j["spacing"] = cfg.ladder.Gap(0);
    j["omega"] = cfg.rungs.front().omega;
    j["c2_scale"] = r.scale;
    j["compensated_c2"] = cfg.model.parameters.c2;
    j["candidates"] = candidates;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << fmt::format("brachio design ladder --robust: d = {} m on {}, over {} ({} samples per candidate, {} candidates)\n",
                             cfg.ladder.Gap(0), m.plant.name, f.robust, o.samples, r.candidates.size());
    std::cout << fmt::format("  nominal          omega {:.6f} rad/s, c2 compensated as modelled: p = {:.3f} [{:.3f}, {:.3f}]\n",
                             r.candidates.front().omega, r.nominal.success_probability, r.nominal.interval.low,
                             r.nominal.interval.high);
    std::cout << fmt::format("  robust           omega {:.6f} rad/s, c2 compensated as {:.3f} x {} = {:.4f} N*m: p = {:.3f} [{:.3f}, {:.3f}]\n",
                             cfg.rungs.front().omega, r.scale, m.plant.parameters.c2, cfg.model.parameters.c2,
                             r.robust.success_probability, r.robust.interval.low, r.robust.interval.high);
    for (const auto& [reason, count] : r.robust.failures) std::cout << fmt::format("  robust failed    {:>5}  {}\n", count, reason);
    std::cout << fmt::format("  search           DIRECT-L over c2 x [{}, {}], {:.1f} s\n", o.scale_min, o.scale_max, r.wall_seconds);
  }
  if (!f.output.empty()) {
    config::SaveConfig(f.output, cfg);
    if (!f.json) std::cout << fmt::format("  wrote            {}\n", f.output);
  }
  return 0;
}

int RunLadder(const design::DesignProblem& p, const design::ProblemModels& m, const DesignFlags& f) {
  const bool family = p.spacings.form == design::Spacings::Form::kFamily;
  if (family && !f.output.empty()) {
    throw InputError("--output", "", "a config is for one ladder: give --spacing D or D1,D2,...; use --table for a family");
  }
  if (!family && (!f.table.empty() || !f.plot.empty())) {
    throw InputError(f.table.empty() ? "--plot" : "--table", "", "only with a family --spacing A:B:N");
  }
  if (!f.plot.empty()) {
    io::TerminalFor(f.plot, "--plot");
    if (!io::GnuplotAvailable()) throw InputError("--plot", "", "gnuplot is not installed (Debian package gnuplot-nox)");
  }
  if (!f.robust.empty()) return RunRobustLadder(p, m, f);
  design::LadderOptions options;
  options.all_roots = f.all_roots;
  const design::LadderSolution s = design::SolveLadder(p, m, options);
  const int code = PrintLadder(p, m, s, f);
  if (code != 0 || f.output.empty()) return code;
  config::SaveConfig(f.output, design::ToControllerConfig(p, m, s, f.command_line));
  if (!f.json) std::cout << fmt::format("  wrote            {}\n", f.output);
  return 0;
}

// --- swing-up ------------------------------------------------------------------------------------

void PrintEvaluation(const design::SwingUpEvaluation& e, const model::Limits& limits) {
  if (e.captured) {
    std::cout << fmt::format("  capture          {} bar at t = {:.4f} s after {} swing{}, gripper speed {:.3f} m/s{}\n",
                             e.side > 0 ? "front" : "rear", e.capture_time, e.swings, e.swings == 1 ? "" : "s",
                             e.capture_speed, e.capture_consistent ? "" : "  (NOT capture-consistent: a limit is exceeded)");
  } else {
    std::cout << fmt::format("  capture          none within {:.3g} s{}; closest approach {:.4f} m at t = {:.3f} s\n", e.t_end,
                             e.joint_limit_reached ? " (stopped at the theta2 limit)" : "", e.min_miss, e.min_miss_time);
  }
  std::cout << fmt::format("  peaks            |v_r| {:.3f} V (limit {}{}), |theta2_dot| {:.3f} rad/s (limit {:.3f}{})\n",
                           e.peak_voltage, limits.voltage, e.voltage_exceeded ? ", EXCEEDED" : "", e.peak_elbow_speed,
                           limits.elbow_speed, e.elbow_speed_exceeded ? ", EXCEEDED" : "");
}

// The peaks against margin · limit: what a capture-consistent design must keep.
nlohmann::json LimitsJson(const design::SwingUpEvaluation& e, const design::SwingUpProblem& sp) {
  const auto one = [&](double peak, double limit) {
    return nlohmann::json{{"peak", peak}, {"limit", limit}, {"allowed", sp.limit_margin * limit},
                          {"fraction_of_limit", peak / limit}, {"headroom", sp.limit_margin * limit - peak}};
  };
  return {{"margin", sp.limit_margin}, {"voltage", one(e.peak_voltage, sp.limits.voltage)},
          {"elbow_speed", one(e.peak_elbow_speed, sp.limits.elbow_speed)}};
}

void PrintLimitMargins(const design::SwingUpEvaluation& e, const design::SwingUpProblem& sp) {
  std::cout << fmt::format("  limit margin     {:g}: |v_r| {:.3f} of {:.3f} V allowed ({:.1f} % of the limit), |theta2_dot| "
                           "{:.3f} of {:.3f} rad/s allowed ({:.1f} %)\n",
                           sp.limit_margin, e.peak_voltage, sp.limit_margin * sp.limits.voltage,
                           100.0 * e.peak_voltage / sp.limits.voltage, e.peak_elbow_speed,
                           sp.limit_margin * sp.limits.elbow_speed, 100.0 * e.peak_elbow_speed / sp.limits.elbow_speed);
}

void PrintSwingUp(const design::DesignProblem& p, const design::ProblemModels& m, const design::SwingUpSolution& s,
                  const DesignFlags& f) {
  const design::SwingUpDesign& d = s.design;
  const design::SwingUpProblem& sp = s.problem;
  const std::string objective = NameOf(p.box.objective);
  if (f.json) {
    nlohmann::json j = design::SwingUpEvaluationJson(d.evaluation);
    j["ke"] = d.ke;
    j["energy_ratio"] = d.energy_ratio;
    j["omega"] = sp.omega;
    j["ladder_omega"] = s.ladder_omega;
    if (design::ArmsDiffer(m)) j["ladder_omega_b"] = s.ladder_omega_b;
    j["spacing"] = sp.spacing;
    j["model"] = m.plant.name;
    j["status"] = design::SolverStatusName(d.report.status);
    j["message"] = d.report.message;
    j["solve_seconds"] = d.report.solve_seconds;
    j["rollouts"] = d.rollouts;
    j["limits"] = LimitsJson(d.evaluation, sp);
    if (p.search) {
      j["objective"] = objective;
      j["refined"] = d.refined;
      j["exact_capture_time"] = d.refined ? nlohmann::json(d.exact_capture_time) : nlohmann::json(nullptr);
      j["exact_capture_error"] = d.refined ? nlohmann::json(d.exact_capture_error) : nlohmann::json(nullptr);
      j["margin"] = d.margin;
      j["global"] = {{"status", design::SolverStatusName(d.global.status)}, {"evaluations", d.global.iterations}, {"message", d.global.message}};
      j["screen"] = {{"status", design::SolverStatusName(d.screen.status)}, {"cells", d.screen.iterations}, {"message", d.screen.message}};
      j["local"] = {{"status", design::SolverStatusName(d.local.status)}, {"evaluations", d.local.iterations}, {"message", d.local.message},
                    {"starts", d.starts}, {"start", d.start}};
      j["refinement"] = {{"status", design::SolverStatusName(d.refinement.status)}, {"iterations", d.refinement.iterations}, {"message", d.refinement.message}};
      if (d.refined) {
        const auto constraint = [](const design::LimitConstraint& c) {
          return nlohmann::json{{"g", c.value}, {"multiplier", c.multiplier}, {"active", c.active}};
        };
        j["refinement"]["limit_constraints"] = {{"voltage", constraint(d.voltage_constraint)},
                                                {"elbow_speed", constraint(d.elbow_speed_constraint)}};
      }
    }
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << fmt::format("brachio design swingup: d = {} m on {} ({}), omega {:.6f} rad/s, kick {}\n", sp.spacing, m.plant.name,
                           p.search ? "search, objective " + objective : "one design", sp.omega,
                           sp.kick.IsPulse() ? fmt::format("{} V for {} s", sp.kick.voltage, sp.kick.duration)
                                             : fmt::format("theta_dot = {} rad/s", sp.kick.speed));
  std::cout << fmt::format("  gains            K_e = {:.6g} s/rad^2, R = {:.6g} (E* = {:.4f} rad^2/s^2)\n", d.ke, d.energy_ratio,
                           d.energy_ratio * control::NominalPseudoEnergy(sp.omega));
  if (design::ArmsDiffer(m)) {
    std::cout << fmt::format("  ladder           omega {:.6f} rad/s with arm A on the pivot, {:.6f} rad/s with arm B\n",
                             s.ladder_omega, s.ladder_omega_b);
  }
  PrintEvaluation(d.evaluation, m.plant.limits);
  PrintLimitMargins(d.evaluation, sp);
  if (p.search) {
    std::cout << fmt::format("  search           global {} evaluations, screen {} cells, {} local search{}, {} rollouts in all\n",
                             d.global.iterations, d.screen.iterations, d.starts, d.starts == 1 ? "" : "es", d.rollouts);
    if (d.screen.iterations > 0) std::cout << fmt::format("  screen           {}\n", d.screen.message);
    std::cout << fmt::format("  kept             the local search from {} ({} evaluations)\n", d.start, d.local.iterations);
    std::cout << fmt::format("  refinement       {}\n", d.refinement.message);
    if (d.refined) {
      std::cout << fmt::format("  exact capture    t_c = {:.6f} s, gripper {:.2e} m from the bar\n", d.exact_capture_time,
                               d.exact_capture_error);
      const auto state = [](const design::LimitConstraint& c) {
        return fmt::format("{} (g = {:.3g}, multiplier {:.3g})", c.active ? "active" : "inactive", c.value, c.multiplier);
      };
      std::cout << fmt::format("  limit constraints voltage {}, elbow speed {}\n", state(d.voltage_constraint),
                               state(d.elbow_speed_constraint));
    }
    if (p.box.objective == design::SwingUpObjective::kMargin) {
      std::cout << fmt::format("  margin           {:.3f} of the (K_e, R) box to the nearest failing design probed\n", d.margin);
    }
  }
  std::cout << fmt::format("  status           {}: {} ({:.3f} s)\n", design::SolverStatusName(d.report.status), d.report.message,
                           d.report.solve_seconds);
}

// `design swingup --robust U.yaml`: the gains chosen for the probability of completing the
// whole task from hanging over the sampled robots (study/robust.h).
int RunRobustSwingUp(const design::DesignProblem& p, const design::ProblemModels& m, const DesignFlags& f) {
  const study::Uncertainty u = RobustInputs(m, f);
  study::RobustSwingUpOptions o;
  o.samples = f.robust_samples;
  o.threads = f.threads;
  StopOnSignals stop;
  o.stop = &stop.flag();
  const study::RobustSwingUpResult r = study::DesignRobustSwingUp(p, m, u, o, f.command_line);
  if (r.stopped()) return RobustStopped("brachio design swingup --robust", r.stopped_by);
  config::ControllerConfig cfg = r.config;
  StampRobust(cfg, p, f, u, r.robust, r.nominal, fmt::format("completed the swing-up and {} rungs from hanging", o.rungs));
  cfg.provenance.limits = fmt::format("margin {:g} of the voltage and elbow-speed limits in each candidate's nominal rollout",
                                      p.limit_margin);
  if (f.json) {
    nlohmann::json candidates = nlohmann::json::array();
    for (const study::RobustGains& c : r.candidates) {
      candidates.push_back({{"ke", c.ke}, {"energy_ratio", c.energy_ratio}, {"c2_scale", c.scale}, {"successes", c.successes}});
    }
    nlohmann::json j = RobustJson(f, u, r.robust, r.nominal, r.wall_seconds);
    j["ke"] = r.ke;
    j["energy_ratio"] = r.energy_ratio;
    j["c2_scale"] = r.scale;
    j["limit_margin"] = p.limit_margin;
    j["candidates"] = candidates;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << fmt::format("brachio design swingup --robust: on {}, over {} ({} samples per candidate)\n", m.plant.name,
                             f.robust, o.samples);
    std::cout << fmt::format("  nominal          K_e {:.5g}, R {:.4g}: p = {:.3f} [{:.3f}, {:.3f}]\n", r.candidates.front().ke,
                             r.candidates.front().energy_ratio, r.nominal.success_probability, r.nominal.interval.low,
                             r.nominal.interval.high);
    std::cout << fmt::format("  robust           K_e {:.5g}, R {:.4g}, c2 compensated as {:.2f} x {} N*m: p = {:.3f} [{:.3f}, {:.3f}]\n",
                             r.ke, r.energy_ratio, r.scale, m.plant.parameters.c2, r.robust.success_probability,
                             r.robust.interval.low, r.robust.interval.high);
    for (const auto& [reason, count] : r.robust.failures) std::cout << fmt::format("  robust failed    {:>5}  {}\n", count, reason);
    std::cout << fmt::format("  search           {} cells of the (K_e, R) box screened over {} compensation scales, {} "
                             "capture-consistent verified, {:.1f} s\n",
                             r.screened, o.scales.size(), r.candidates.size() - 1, r.wall_seconds);
  }
  if (!f.output.empty()) {
    config::SaveConfig(f.output, cfg);
    if (!f.json) std::cout << fmt::format("  wrote            {}\n", f.output);
  }
  return 0;
}

int RunSwingUp(design::DesignProblem p, const design::ProblemModels& m, const DesignFlags& f) {
  if (!f.robust.empty()) return RunRobustSwingUp(p, m, f);
  if (!f.output.empty()) {
    // The config's design aims at the bar ahead with the kick the runtime applies; refused
    // before anything runs.
    p = design::ForConfig(p);
    try {
      design::RequireConfigurable(p);
    } catch (const InputError& e) {
      throw InputError("--output", "", p.source.empty() ? e.message() : e.what());
    }
  }
  const design::SwingUpSolution s = design::SolveSwingUp(p, m);
  PrintSwingUp(p, m, s, f);
  if (!s.converged()) return kExitTaskFailed;
  if (!f.output.empty()) {
    config::SaveConfig(f.output, design::ToControllerConfig(p, m, s, f.command_line));
    if (!f.json) std::cout << fmt::format("  wrote            {}\n", f.output);
  }
  return 0;
}

// --- the commands --------------------------------------------------------------------------------

int Run(design::DesignProblem base, const DesignFlags& f) {
  RefuseOtherKindFlags(base, f);
  FieldFlags flags(base.Origin());
  design::DesignProblem p = ApplyFlags(std::move(base), f, flags);
  RequireOutputDirectory(f.output, "--output");
  RequireOutputDirectory(f.table, "--table");
  RequireOutputDirectory(f.plot, "--plot");
  return flags.Translate([&] {
    design::Validate(p);
    const design::ProblemModels m = design::LoadModels(p);
    return p.kind == design::ProblemKind::kLadder ? RunLadder(p, m, f) : RunSwingUp(p, m, f);
  });
}

}  // namespace

Runner AddDesignCommand(CLI::App& app, const std::string& command_line) {
  auto file = std::make_shared<DesignFlags>();
  auto ladder_flags = std::make_shared<DesignFlags>();
  auto swingup_flags = std::make_shared<DesignFlags>();
  for (auto* f : {file.get(), ladder_flags.get(), swingup_flags.get()}) f->command_line = command_line;

  CLI::App* design = app.add_subcommand("design", "Design controllers: a problem file, or ladder / swingup from flags");
  design->require_subcommand(0, 1);
  design->add_option("PROBLEM", file->problem, "design problem (problems/*.yaml); flags override its fields");
  design->add_option("--spacing", file->spacing, "override the problem's spacing(s), m")->type_name(QuantityTypeName(Unit::kMeter));
  AddCommonFlags(design, *file);
  AddLadderFlags(design, *file);
  AddSwingUpFlags(design, *file);

  CLI::App* ladder = design->add_subcommand("ladder", "Find the ladder frequency omega for a bar spacing");
  ladder->add_option("--spacing", ladder_flags->spacing, "D, D1,D2,... (irregular ladder) or A:B:N (family), m")
      ->type_name(QuantityTypeName(Unit::kMeter))
      ->required();
  AddCommonFlags(ladder, *ladder_flags);
  AddLadderFlags(ladder, *ladder_flags);

  CLI::App* swingup = design->add_subcommand("swingup", "Evaluate or search swing-up gains (K_e, E*) for capture");
  swingup->add_option("--spacing", swingup_flags->spacing, "distance to the target bar, m (default 0.6)")
      ->type_name(QuantityTypeName(Unit::kMeter));
  AddCommonFlags(swingup, *swingup_flags);
  AddSwingUpFlags(swingup, *swingup_flags);

  return [=] {
    if (ladder->parsed()) {
      design::DesignProblem p;
      p.kind = design::ProblemKind::kLadder;
      return Run(p, *ladder_flags);
    }
    if (swingup->parsed()) {
      const DesignFlags& f = *swingup_flags;
      if (!f.search && !f.ke) throw InputError("--ke", "", "missing: give --ke K [--energy-ratio R] or --search");
      design::DesignProblem p;
      p.kind = design::ProblemKind::kSwingUp;
      return Run(p, f);
    }
    if (file->problem.empty()) {
      throw InputError("design", "", "expected a problem file (brachio design FILE.yaml) or a subcommand: ladder, swingup");
    }
    return Run(design::LoadProblem(file->problem), *file);
  };
}

}  // namespace brachio::cli
