//! ## Figs. 5 and 6: one ladder swing on the 0.6 m ladder
//!
//! The ladder problem: both hands on bars d = 0.6 m apart, at rest; the rear gripper lets go and
//! the ladder law makes θ = θ1 + θ2/2 follow θ(t) = −(π/2) cos ωt, so θ reaches π/2 at t = π/ω.
//! What is designed is ω, by shooting: the uncontrolled distance r must bring the gripper to the
//! bar. On the Table 1 model the symmetric condition (the arm passes straight at the midpoint,
//! θ2(π/2ω) = 0) gives
//!
//! - ω = {{omega}} (paper: 3.36 rad/s), so π/ω = {{half_period}} (paper: 0.935 s): {{omega_agreement}};
//! - the exact-arrival conditions give {{omega_reach}} (`reach`: r(π/ω) = d) and
//!   {{omega_capture}} (`capture`: the gripper on the bar at some t_c): joint-1 friction, which
//!   the law does not cancel, breaks the time-reversal symmetry, and at π/ω the symmetric orbit
//!   leaves the gripper {{miss_mm}} {{miss_side}} the bar. {{which_condition}}
//!
//! Simulated from the ladder start, the free gripper enters the {{tolerance}} capture tolerance
//! at t = {{capture_time}}, moving at {{capture_speed}}; the peak command is {{peak_voltage}}
//! and the elbow's peak speed {{peak_elbow_speed}} (drive limit {{elbow_limit}}).
//!
//! On the robot the paper then tuned the controller's model (sec. 4.1.1: m1 3.39 kg, m2 1.30 kg,
//! c2 0.73 N·m, d2 0.33 N·m·s/rad, our `ladder-tuned`) to make the catch. In the model, the law
//! cancelling `ladder-tuned` on the Table 1 plant leaves the gripper {{tuned_miss}} from the bar
//! at its closest, {{tuned_verdict}}. Everything below uses Table 1 for both the plant and the
//! controller.
//!
//! {{figure:stroboscope}}
//!
//! {{figure:trajectories}}
//!
//! The paper's locomotion time, 0.973 ± 0.015 s over ten runs, is longer than π/ω. A swing on the
//! robot is more than the law's half period: the gripper is told to open before the law starts,
//! lets go some time after the command, and the front gripper takes time to close. The runtime
//! controller does all of that, so we ran the same task through it: a config with this ω,
//! executed at {{control_rate}} by the built-in supervisor against the simulated robot (gyro bias
//! and noise, quantised encoder, release {{release_min}}–{{release_max}} after the command,
//! {{close_time}} to close), one rung from the ceiling, {{runs}} seeds; {{completed}} caught the
//! bar. From the open command to the front gripper's closed switch took {{open_to_grasp}}
//! (± {{open_to_grasp_sd}}, one standard deviation over the seeds), which is
//!
//! - {{lead}} from the open command to the law's start (the config's lead),
//! - {{law_to_close}} from there to the close command, which the supervisor sends when the gripper,
//!   moved on by its estimated velocity over the closing time, is within the capture tolerance:
//!   {{early}} {{early_side}} π/ω,
//! - {{close_to_grasp}} for the gripper to close and its switch to report it.
//!
//! The paper does not say where its clock starts. Taken from the open command, our mean is
//! {{open_to_grasp_vs_paper}} from its 0.973 s (the paper gives ± 0.015 s over its ten runs; our
//! seeds spread by {{open_to_grasp_sd}}).

#include <cmath>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/control/voltage_source.h"
#include "brachio/design/ladder.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/run.h"
#include "brachio/sim/report.h"
#include "brachio/sim/simulator.h"
#include "brachio/viz/robot_figure.h"
#include "brachio/design/problem.h"
#include "notebook.h"

using namespace brachio;

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("fig05_06_ladder", options);
    const model::RobotModel table1 = model::LoadModel("table1");
    const double d = 0.6;

    // The design: symmetric condition (the paper's), and the exact-arrival one for comparison.
    design::LadderProblem problem = design::LadderProblemFor(table1, d);
    const design::LadderDesign symmetric = design::DesignLadder(problem, design::LadderOptions{});
    if (symmetric.report.status != design::SolverStatus::kConverged) throw std::runtime_error("the ladder design failed");
    const double omega = nb.Number("omega", symmetric.omega, "rad/s", 4);
    nb.Number("half_period", symmetric.locomotion_time, "s", 4);
    // The paper prints ω = 3.36 rad/s and π/ω = 0.935 s: do ours round to them?
    const bool omega_agrees = notebook::Fixed(omega, 2) == "3.36";
    const bool period_agrees = notebook::Fixed(symmetric.locomotion_time, 3) == "0.935";
    nb.Words("omega_agreement", omega_agrees && period_agrees ? "both the paper's values to the printed digits"
                                                              : "not the paper's values to the printed digits");
    bool exact_rounds_to_paper = false;
    double nb_reach_omega = 0.0;
    for (const auto& [condition, key] : {std::pair{design::LadderCondition::kReach, "omega_reach"},
                                         std::pair{design::LadderCondition::kCapture, "omega_capture"}}) {
      problem.condition = condition;
      const design::LadderDesign exact = design::DesignLadder(problem, design::LadderOptions{});
      if (exact.report.status != design::SolverStatus::kConverged) throw std::runtime_error(std::string(key) + ": no design");
      nb.Number(key, exact.omega, "rad/s", 4);
      exact_rounds_to_paper = exact_rounds_to_paper || notebook::Fixed(exact.omega, 2) == "3.36";
      if (condition == design::LadderCondition::kReach) nb_reach_omega = exact.omega;
    }
    nb.Words("which_condition", omega_agrees && !exact_rounds_to_paper
                                    ? "The paper's 3.36 is the symmetric condition's ω; the exact-arrival ones round to " +
                                          notebook::Fixed(nb_reach_omega, 2) + "."
                                    : "Which condition the paper used cannot be told from its printed digits.");
    nb.Number("miss_mm", 1000.0 * symmetric.capture_error, "mm", 1);
    // Short of the bar or past it: the gripper's distance from the pivot against d.
    const double reach_at_arrival =
        model::GripperPosition(table1.parameters, symmetric.arrival_state.head<2>()).norm();
    nb.Words("miss_side", reach_at_arrival < d ? "short of" : "beyond");

    // The swing, simulated from the ladder start to capture.
    const double tolerance = nb.Number("tolerance", 0.02, "m", 2);
    const control::LawVoltage law(control::TargetDynamicsLaw(table1.parameters, control::TargetDynamics::Ladder(omega)));
    sim::SimulationOptions o;
    o.t_final = 1.5;
    o.output_rate = 500.0;
    o.bars = {model::Vector2(d, 0.0)};
    o.capture_tolerance = tolerance;
    o.theta2_limit = table1.limits.theta2;
    const sim::SimulationResult swing = sim::Simulate(table1.parameters, law, model::LadderStartState(table1.parameters, d), o);
    const sim::Event* capture = swing.FirstCapture();
    if (capture == nullptr) throw std::runtime_error("the designed swing did not reach the bar");
    nb.Number("capture_time", capture->t, "s", 3);
    nb.Number("capture_speed", capture->gripper_velocity.norm(), "m/s", 2);
    nb.Number("peak_voltage", swing.peak_voltage, "V", 2);
    nb.Number("peak_elbow_speed", swing.peak_elbow_speed, "rad/s", 1);
    nb.Number("elbow_limit", table1.limits.elbow_speed, "rad/s", 1);

    // The paper's ladder tuning as the controller's model, on the Table 1 plant, same ω.
    {
      const model::RobotModel tuned = model::LoadModel("ladder-tuned");
      const control::LawVoltage tuned_law(control::TargetDynamicsLaw(tuned.parameters, control::TargetDynamics::Ladder(omega)));
      sim::SimulationOptions to = o;
      to.stop_at_capture = false;
      const sim::SimulationResult r = sim::Simulate(table1.parameters, tuned_law, model::LadderStartState(table1.parameters, d), to);
      if (!r.ok() || r.closest_approach.empty()) throw std::runtime_error("the tuned-controller swing failed: " + r.message);
      nb.Number("tuned_miss", r.closest_approach.front(), "m", 3);
      nb.Words("tuned_verdict",
               r.closest_approach.front() <= tolerance
                   ? "inside the capture tolerance: the tuning keeps the catch"
                   : "outside the " + notebook::Fixed(tolerance, 2) +
                         " m capture tolerance: in the model the tuning loses the catch it won on the robot, so it "
                         "made up for ways in which the robot differed from Table 1 that the model does not have");
    }

    // Fig. 5: the swing as stick figures every 0.1 s, the target bar marked "+".
    const viz::RobotScene scene = viz::SceneFromSimulation(table1.parameters, swing, {{-d, 0.0}, {d, 0.0}});
    viz::StroboscopeOptions strobe;
    strobe.interval = 0.1;
    strobe.title = "Fig. 5: one ladder swing, Table 1 model, d = 0.6 m (every 0.1 s)";
    strobe.targets = {{d, 0.0}};
    strobe.width = 760;
    strobe.height = 520;
    nb.Figure(
        "stroboscope",
        "Fig. 5: the designed ladder swing as stick figures every 0.1 s from release to capture; arm A "
        "(solid) hangs from the pivot, the target bar is the red +.",
        [&](const std::string& path) { viz::PlotStroboscope(scene, path, strobe); }, "ladder-swing.png");

    // Fig. 6: joint trajectories and the voltage command.
    nb.Figure(
        "trajectories",
        "Fig. 6: joint angles, θ and the voltage command of the same swing.",
        [&](const std::string& path) {
          sim::PlotTrajectory(table1.parameters, swing, path,
                              "Fig. 6: ladder swing, Table 1, d = 0.6 m, omega = " + notebook::Fixed(omega, 4) + " rad/s");
        },
        "ladder-0.6.png");

    // The locomotion time through the runtime controller, over several seeds.
    // The config as `brachio design` writes it: the problem, its solution, the config.
    design::DesignProblem paper;
    paper.name = "paper-ladder-0.6";
    paper.plant = "table1";
    paper.spacings.values = {d};
    paper.capture_tolerance = tolerance;
    const design::ProblemModels models = design::LoadModels(paper);
    const config::ControllerConfig cfg = design::ToControllerConfig(
        paper, models, design::SolveLadder(paper, models, design::LadderOptions{}), "notebook fig05_06_ladder");
    if (cfg.rungs.front().omega != symmetric.omega) throw std::runtime_error("the config's omega is not the design's");
    runtime::SupervisorOptions task;
    task.start = runtime::TaskStart::kCeiling;
    task.rungs = 1;
    const int runs = options.fast ? 3 : 10;
    nb.Number("runs", runs, "", 0);
    const runtime::SimulatedRobotOptions robot_options = runtime::SimulatedRobotOptionsFor(cfg, table1, 1);
    nb.Number("control_rate", cfg.control_rate, "Hz", 0);
    nb.Number("release_min", robot_options.release_delay_min, "s", 2);
    nb.Number("release_max", robot_options.release_delay_max, "s", 2);
    nb.Number("close_time", robot_options.close_time, "s", 2);
    std::vector<double> open_to_grasp, lead, law_to_close, close_to_grasp;
    int completed = 0;
    for (int seed = 1; seed <= runs; ++seed) {
      const runtime::RunResult r = runtime::RunSimulatedTask(
          cfg, task, table1, runtime::SimulatedRobotOptionsFor(cfg, table1, static_cast<std::uint64_t>(seed)), {});
      if (r.outcome != runtime::Outcome::kCompleted || r.swings.empty()) continue;
      ++completed;
      const runtime::SwingRecord& first = r.swings.front();
      open_to_grasp.push_back(first.grasped - first.start);
      lead.push_back(first.law_on - first.start);
      law_to_close.push_back(first.close - first.law_on);
      close_to_grasp.push_back(first.grasped - first.close);
    }
    nb.Number("completed", completed, "", 0);
    if (completed == 0) throw std::runtime_error("no run of the ladder task completed");
    const auto mean = [](const std::vector<double>& v) {
      double s = 0.0;
      for (const double x : v) s += x;
      return s / static_cast<double>(v.size());
    };
    const double m = nb.Number("open_to_grasp", mean(open_to_grasp), "s", 3);
    double var = 0.0;
    for (const double x : open_to_grasp) var += (x - m) * (x - m);
    nb.Number("open_to_grasp_sd", open_to_grasp.size() > 1 ? std::sqrt(var / static_cast<double>(open_to_grasp.size() - 1)) : 0.0,
              "s", 3);
    nb.Number("lead", mean(lead), "s", 3);
    nb.Number("law_to_close", mean(law_to_close), "s", 3);
    const double early = symmetric.locomotion_time - mean(law_to_close);
    nb.Number("early", std::abs(early), "s", 3);
    nb.Words("early_side", early >= 0.0 ? "before" : "after");
    nb.Number("close_to_grasp", mean(close_to_grasp), "s", 3);
    nb.Number("open_to_grasp_vs_paper", std::abs(m - 0.973), "s", 3);

    nb.Words("omega_compare", omega_agrees ? "Agrees to the printed digits" : "Differs in the printed digits");
    nb.Words("period_compare", period_agrees ? "Agrees to the printed digits." : "Differs in the printed digits.");
    nb.Compare("ω, Table 1, d = 0.6 m", "omega", "3.36 rad/s",
               "{{omega_compare}} (symmetric condition). The exact-arrival ω is {{omega_reach}}: "
               "uncancelled joint-1 friction leaves the symmetric orbit's gripper {{miss_mm}} {{miss_side}} the bar.");
    nb.Compare("π/ω", "half_period", "0.935 s", "{{period_compare}}");
    nb.Compare("ladder locomotion time", "open_to_grasp", "0.973 ± 0.015 s (ten runs)",
               "Open command to gripper closed, through the runtime controller and the simulated robot "
               "(mean of {{completed}} seeds, ± {{open_to_grasp_sd}}): {{lead}} lead + {{law_to_close}} swing to the "
               "capture call ({{early}} {{early_side}} π/ω) + {{close_to_grasp}} closing.");
    nb.Finish();
  });
}
