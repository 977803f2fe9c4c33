//! ## Beyond the paper: bars at other heights
//!
//! A ladder built by hand is not level. For a bar at another height the paper's oscillator
//! θ̈ = −ω²θ turns round at the mirror of the start, not at the bar, so brachio swings θ about the
//! centre θc between the start's angle and the bar's, θ̈* = −ω²(θ − θc), and shoots ω so that the
//! gripper is at the bar's distance when θ reaches the bar's angle (docs/conventions.md, "Bars at
//! other heights"). Here Table 1's robot starts on two bars 0.6 m apart at one height and aims at a
//! bar 0.6 m ahead and h higher, h from {{h_min}} to {{h_max}}: {{designed}} of {{heights}} heights
//! have a one-swing design within the drive's limits and the gripper's capture speed.
//!
//! {{figure:omega_height}}
//!
//! {{table:height}}
//!
//! Every point is shot for reach (the gripper at the bar's distance when θ reaches the bar's
//! angle). At h = 0 this is the paper's ladder: reach gives {{omega_level}}, and the symmetric
//! condition, which exists only there, the paper's {{omega_symmetric}} (the pivot's friction makes
//! the symmetric orbit arrive a few millimetres short; docs/conventions.md). A higher bar takes
//! {{higher_omega}}; the gripper then arrives {{higher_speed}}.
//!
//! The uneven ladder of `problems/uneven-ladder.yaml` ({{uneven_ladder}}) is designed rung by rung
//! from the pose the robot has on each pair of bars, and flown by the runtime against the simulated
//! robot (lock-step, nominal model) on {{seeds}} seeds: {{completed}} completed all {{uneven_rungs}}
//! rungs, with grasp speeds from {{grasp_min}} to {{grasp_max}}.
//!
//! {{figure:uneven_run}}
//!
//! {{figure:uneven_run_animation}}

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "brachio/design/problem.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/run.h"
#include "brachio/viz/robot_figure.h"
#include "brachio/world/ladder.h"
#include "notebook.h"

using namespace brachio;

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("uneven_ladder", options);
    const model::RobotModel table1 = model::LoadModel("table1");
    const double h_min = nb.Number("h_min", -0.15, "m", 2);
    const double h_max = nb.Number("h_max", 0.15, "m", 2);
    const double step = options.fast ? 0.05 : 0.01;
    io::Table curve;
    curve.columns = {"height", "omega", "arrival_speed", "center", "peak_elbow_speed"};
    std::vector<std::vector<std::string>> rows;
    int designed = 0, heights = 0;
    double omega_level = 0.0, omega_high = 0.0, speed_high = 0.0;
    design::LadderOptions o;
    for (int k = 0; h_min + k * step <= h_max + 1e-9; ++k) {
      const double h = h_min + k * step;
      design::LadderProblem p = design::LadderProblemFor(table1, 0.6, design::LadderCondition::kReach);
      p.target = model::Vector2(0.6, h);
      const design::LadderDesign d = design::DesignLadder(p, o);
      ++heights;
      if (!d.report.converged()) continue;
      ++designed;
      o.omega_guess = d.omega;
      curve.rows.push_back({h, d.omega, d.arrival_speed, p.Center(), d.peak_elbow_speed});
      if (std::abs(h) < 1e-12) omega_level = d.omega;
      if (std::abs(h - 0.1) < 1e-9) {
        omega_high = d.omega;
        speed_high = d.arrival_speed;
      }
      if (std::abs(std::fmod(std::abs(h) + 1e-9, 0.05)) < 2e-9) {
        rows.push_back({notebook::Fixed(h, 2) + " m", notebook::Fixed(d.omega, 4), notebook::Fixed(p.Center(), 4),
                        notebook::Fixed(d.arrival_speed, 3), notebook::Fixed(d.peak_elbow_speed, 2)});
      }
    }
    const design::LadderDesign symmetric =
        design::DesignLadder(design::LadderProblemFor(table1, 0.6, design::LadderCondition::kSymmetric), {});
    nb.Number("omega_symmetric", symmetric.omega, "rad/s", 6);
    nb.Number("designed", designed, "", 0);
    nb.Number("heights", heights, "", 0);
    nb.Number("omega_level", omega_level, "rad/s", 6);
    nb.Words("higher_omega", omega_high > 0.0 ? "ω = " + notebook::Fixed(omega_high, 4) + " rad/s at h = 0.1 m"
                                              : "no one-swing design at h = 0.1 m");
    nb.Words("higher_speed", speed_high > 0.0 ? "at " + notebook::Fixed(speed_high, 3) + " m/s (capture.max_speed 2 m/s)"
                                              : "-");
    nb.Table("height", {"h", "ω (rad/s)", "θc (rad)", "arrival speed (m/s)", "peak |θ̇2| (rad/s)"}, rows);
    const std::string data = nb.Data("curve", curve);
    nb.GnuplotFigure("omega_height", "ω of a rung from two bars 0.6 m apart to a bar 0.6 m ahead and h higher (Table 1), "
                                     "and the gripper's speed when it arrives.",
                     "@TERMINAL@\nset output '@OUTPUT@'\n" + data +
                         "set multiplot layout 2,1\nset grid\nset ylabel 'omega (rad/s)'\n"
                         "plot $curve using 1:2 with linespoints lw 2 pt 7 ps 0.5 lc rgb '#264653' notitle\n"
                         "set xlabel 'height of the bar ahead, h (m)'\nset ylabel 'arrival speed (m/s)'\n"
                         "plot $curve using 1:3 with linespoints lw 2 pt 7 ps 0.5 lc rgb '#e76f51' notitle\n"
                         "unset multiplot\n",
                     800, 640);

    // The uneven ladder of the problem file, designed and flown.
    const design::DesignProblem problem = design::LoadProblem(std::string(BRACHIO_SOURCE_DIR) + "/problems/uneven-ladder.yaml");
    const design::ProblemModels models = design::LoadModels(problem);
    const design::LadderSolution solution = design::SolveLadder(problem, models, design::LadderOptions{});
    if (!solution.converged()) throw std::runtime_error("problems/uneven-ladder.yaml: " + solution.rungs.stopped);
    const config::ControllerConfig c = design::ToControllerConfig(problem, models, solution, "notebook uneven_ladder");
    nb.Words("uneven_ladder", world::Describe(c.ladder));
    const int rungs = static_cast<int>(c.ladder.rungs());
    nb.Number("uneven_rungs", rungs, "", 0);
    const int seeds = options.fast ? 3 : 20;
    nb.Number("seeds", seeds, "", 0);
    int completed = 0;
    double grasp_min = 1e9, grasp_max = 0.0;
    for (int s = 1; s <= seeds; ++s) {
      runtime::SupervisorOptions task;
      task.rungs = rungs;
      const runtime::RunResult r = runtime::RunSimulatedTask(
          c, task, models.plant, runtime::SimulatedRobotOptionsFor(c, models.plant, static_cast<std::uint64_t>(s)),
          runtime::RunOptions{});
      if (r.outcome == runtime::Outcome::kCompleted) ++completed;
      for (const runtime::SwingRecord& w : r.swings) {
        if (std::isfinite(w.capture_speed)) {
          grasp_min = std::min(grasp_min, w.capture_speed);
          grasp_max = std::max(grasp_max, w.capture_speed);
        }
      }
    }
    nb.Number("completed", completed, "", 0);

    // Seed 1 logged, drawn and animated: the bars where the config puts them.
    runtime::SupervisorOptions task;
    task.rungs = rungs;
    runtime::RunOptions logged;
    logged.log_path = nb.Path("run.csv");
    runtime::RunSimulatedTask(c, task, models.plant, runtime::SimulatedRobotOptionsFor(c, models.plant, 1), logged);
    const viz::RobotScene scene = viz::LoadScene(logged.log_path, models.plant.parameters, {});
    viz::StroboscopeOptions strobe;
    strobe.interval = 0.12;
    strobe.title = "problems/uneven-ladder.yaml through the runtime (every 0.12 s)";
    strobe.width = 1300;
    strobe.height = 460;
    nb.Figure("uneven_run",
              "The uneven ladder flown by the runtime (seed 1): stick figures every 0.12 s, coloured by time; the "
              "bars at their heights.",
              [&](const std::string& path) { viz::PlotStroboscope(scene, path, strobe); }, "uneven-ladder.png");
    viz::AnimationOptions a;
    a.fps = 20.0;
    a.width = 720;
    a.height = 300;
    a.title = "uneven ladder";
    nb.Animation("uneven_run_animation", "The same run, animated (real time).",
                 [&](const std::string& path) { viz::Animate(scene, path, a); });
    nb.Number("grasp_min", grasp_min, "m/s", 3);
    nb.Number("grasp_max", grasp_max, "m/s", 3);
    nb.Finish();
  });
}
