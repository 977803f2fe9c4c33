//! ## Figs. 10 and 11: continuous locomotion over several rungs
//!
//! Sec. 4.3 of the paper strings the swings together: after each catch the robot settles, the
//! arms swap roles (the same model, "flipped over") and the next swing starts. Here that is the
//! built-in runtime controller (`brachio run`): a Supervisor executing a controller config at
//! {{control_rate}} against the simulated robot, which has the drive's saturation and speed limit,
//! a biased and noisy gyro, a quantised elbow encoder, and grippers that let go
//! {{release_min}}–{{release_max}} after the command and take {{close_time}} to close. Bars
//! {{spacing}} apart.
//!
//! **From the ceiling** (Fig. 10), with the ladder config of the Table 1 model (ω = {{omega_ladder}}):
//! {{rungs_ceiling}} rungs in {{duration_ceiling}} of task time (calibration and settling
//! included). Over {{seeds}} seeds of the sensor noise and release delays,
//! {{completed_ceiling}} runs completed all rungs.
//!
//! {{figure:ceiling}}
//!
//! {{figure:ceiling_animation}}
//!
//! **From the suspended posture** (Fig. 11): the paper swings up with K_e = 0.9 in three swings,
//! which the model does not reproduce (Figs. 7–9). We use what the swing-up search designs for
//! the swing-up-tuned model with the runtime's kick ({{kick}}): K_e = {{ke}}, R = {{ratio}},
//! then the ladder law with ω = {{omega_swingup}}. The swing-up caught the first bar
//! {{swingup_time}} after the kick, and the task ended after {{rungs_hanging}} more rungs at
//! {{duration_hanging}}; {{completed_hanging}} of {{seeds}} seeds completed.
//!
//! {{figure:hanging}}
//!
//! {{figure:hanging_animation}}
//!
//! `brachio animate LOG -o run.gif` makes these animations from any `brachio run` log or
//! `brachio simulate` trajectory; `-o run.png` draws the stick figures.

#include <stdexcept>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/swingup.h"
#include "brachio/design/problem.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/run.h"
#include "brachio/viz/robot_figure.h"
#include "notebook.h"

using namespace brachio;

namespace {

// The design problem of the paper's 0.6 m ladder or swing-up on a model, as problems/ states it.
design::DesignProblem Problem(design::ProblemKind kind, const std::string& model, double d) {
  design::DesignProblem p;
  p.kind = kind;
  p.plant = model;
  p.spacings.values = {d};
  return p;
}

// Runs the task for seeds 1..n; returns how many completed every rung.
int CountCompleted(const config::ControllerConfig& cfg, const runtime::SupervisorOptions& task, int n) {
  int completed = 0;
  for (int seed = 1; seed <= n; ++seed) {
    const runtime::RunResult r = runtime::RunSimulatedTask(
        cfg, task, cfg.model, runtime::SimulatedRobotOptionsFor(cfg, cfg.model, static_cast<std::uint64_t>(seed)), {});
    if (r.outcome == runtime::Outcome::kCompleted && r.rungs_completed == task.rungs) ++completed;
  }
  return completed;
}

// Stick figures and an animation of one logged run.
void Pictures(notebook::Notebook& nb, const std::string& key, const std::string& log, const model::Parameters& p,
              const std::string& title, const std::string& short_title, const std::string& headline, bool gif_headline) {
  const viz::RobotScene scene = viz::LoadScene(log, p, {});
  viz::StroboscopeOptions strobe;
  strobe.interval = 0.12;
  strobe.title = title + " (every 0.12 s)";
  strobe.width = 1200;
  strobe.height = 440;
  nb.Figure(
      key, title + ": stick figures every 0.12 s, coloured by time; black dots are the grippers holding a bar.",
      [&](const std::string& path) { viz::PlotStroboscope(scene, path, strobe); }, headline + ".png");
  viz::AnimationOptions a;
  a.fps = 20.0;
  a.width = 640;
  a.height = 300;
  a.title = short_title;
  nb.Animation(
      key + "_animation", title + ", animated (real time; filled grippers are closed).",
      [&](const std::string& path) { viz::Animate(scene, path, a); }, gif_headline ? headline + ".gif" : "");
}

}  // namespace

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("fig10_11_locomotion", options);
    const double d = nb.Number("spacing", 0.6, "m", 1);
    const int rungs = 3;
    const int seeds = static_cast<int>(nb.Number("seeds", options.fast ? 3 : 10, "", 0));

    // From the ceiling: the ladder config of the Table 1 model.
    const design::DesignProblem ladder_problem = Problem(design::ProblemKind::kLadder, "table1", d);
    const design::ProblemModels table1 = design::LoadModels(ladder_problem);
    const config::ControllerConfig ladder =
        design::ToControllerConfig(ladder_problem, table1, design::SolveLadder(ladder_problem, table1, {}),
                                   "notebook fig10_11_locomotion");
    nb.Number("omega_ladder", ladder.rungs.front().omega, "rad/s", 4);
    const runtime::SimulatedRobotOptions robot_options = runtime::SimulatedRobotOptionsFor(ladder, ladder.model, 1);
    nb.Number("control_rate", ladder.control_rate, "Hz", 0);
    nb.Number("release_min", robot_options.release_delay_min, "s", 2);
    nb.Number("release_max", robot_options.release_delay_max, "s", 2);
    nb.Number("close_time", robot_options.close_time, "s", 2);
    runtime::SupervisorOptions ceiling;
    ceiling.start = runtime::TaskStart::kCeiling;
    ceiling.rungs = rungs;
    runtime::RunOptions logged;
    logged.log_path = nb.Path("ceiling.csv");
    const runtime::RunResult c =
        runtime::RunSimulatedTask(ladder, ceiling, ladder.model, runtime::SimulatedRobotOptionsFor(ladder, ladder.model, 1), logged);
    if (c.outcome != runtime::Outcome::kCompleted) throw std::runtime_error("the ceiling task did not complete: " + c.reason);
    nb.Number("rungs_ceiling", c.rungs_completed, "", 0);
    nb.Number("duration_ceiling", c.duration, "s", 2);
    nb.Number("completed_ceiling", CountCompleted(ladder, ceiling, seeds), "", 0);
    Pictures(nb, "ceiling", logged.log_path, ladder.model.parameters, "Fig. 10: three rungs from the ceiling, Table 1",
             "From the ceiling", "locomotion-ceiling", true);

    // From hanging: the searched swing-up with the runtime's kick, then ladder swings.
    design::DesignProblem swingup_problem = Problem(design::ProblemKind::kSwingUp, "swingup-tuned", d);
    swingup_problem.kick.voltage = 3.0;
    swingup_problem.kick.duration = 0.1;
    swingup_problem.side = design::CaptureSide::kFront;  // the runtime goes for the bar ahead
    swingup_problem.search = true;
    nb.Words("kick", "a " + notebook::Fixed(swingup_problem.kick.voltage, 0) + " V pulse for " +
                         notebook::Fixed(swingup_problem.kick.duration, 2) + " s");
    const design::ProblemModels tuned = design::LoadModels(swingup_problem);
    const design::SwingUpSolution found = design::SolveSwingUp(swingup_problem, tuned);
    if (!found.converged()) throw std::runtime_error("the swing-up search found no design");
    nb.Number("omega_swingup", found.problem.omega, "rad/s", 4);
    nb.Number("ke", found.design.ke, "", 3);
    nb.Number("ratio", found.design.energy_ratio, "", 3);
    const config::ControllerConfig swingup =
        design::ToControllerConfig(swingup_problem, tuned, found, "notebook fig10_11_locomotion");
    runtime::SupervisorOptions hanging;
    hanging.start = runtime::TaskStart::kHanging;
    hanging.rungs = rungs;  // the kick is the config's
    logged.log_path = nb.Path("hanging.csv");
    const runtime::RunResult h = runtime::RunSimulatedTask(swingup, hanging, swingup.model,
                                                           runtime::SimulatedRobotOptionsFor(swingup, swingup.model, 1), logged);
    if (h.outcome != runtime::Outcome::kCompleted) throw std::runtime_error("the hanging task did not complete: " + h.reason);
    if (h.swings.empty() || !h.swings.front().swingup) throw std::runtime_error("the hanging task logged no swing-up");
    nb.Number("swingup_time", h.swings.front().grasped - h.swings.front().start, "s", 2);
    nb.Number("rungs_hanging", h.rungs_completed, "", 0);
    nb.Number("duration_hanging", h.duration, "s", 2);
    nb.Number("completed_hanging", CountCompleted(swingup, hanging, seeds), "", 0);
    Pictures(nb, "hanging", logged.log_path, swingup.model.parameters,
             "Fig. 11: swing-up and three rungs from hanging, swingup-tuned", "From hanging", "locomotion-hanging", false);

    nb.Words("ceiling_summary", std::to_string(c.rungs_completed) + " rungs in " + notebook::Fixed(c.duration, 2) + " s");
    nb.Words("hanging_summary", "swing-up + " + std::to_string(h.rungs_completed) + " rungs in " +
                                    notebook::Fixed(h.duration, 2) + " s");
    nb.Compare("continuous locomotion from the ceiling", "ceiling_summary", "3 rungs (Fig. 10)",
               "Runtime controller and simulated robot; {{completed_ceiling}} of {{seeds}} seeds completed.");
    nb.Compare("continuous locomotion from hanging", "hanging_summary", "swing-up (K_e = 0.9, 3 swings) + rungs (Fig. 11)",
               "Swing-up with the searched K_e = {{ke}} instead of 0.9 (see Figs. 7–9); {{completed_hanging}} of "
               "{{seeds}} seeds completed.");
    nb.Finish();
  });
}
