//! ## Figs. 7–9: swing-up from the hanging posture
//!
//! From hanging at rest the robot is kicked (a {{kick_voltage}}, {{kick_duration}} voltage pulse,
//! the "impulse-like torque" of sec. 4.2.2), then the swing-up law pumps the pseudo-energy
//! Ē = ½θ̇² + ½ω²θ² toward Ē\* = R·½ω²(π/2)² with gain K_e (eq. 9, with the θ̇ factor; eq. 10 as
//! printed has θ, a misprint). The model is the paper's swing-up tuning (`swingup-tuned`), the
//! bar {{spacing}} away on either side, ω = {{omega}} from the ladder design for that model,
//! R = {{ratio}}, capture tolerance {{tolerance}}. The paper's three gains:
//!
//! {{table:runs}}
//!
//! {{figure:ke_slow}}
//!
//! **K_e = 0.03** captures, but in {{time_slow}} rather than the paper's 7.47 s. With so little
//! pumping the capture time depends on how much energy the kick gave, and not monotonically; over
//! kick pulses of {{kick_range}} for {{kick_duration}}:
//!
//! {{table:kicks}}
//!
//! {{figure:ke_fast}}
//!
//! {{figure:ke_faster}}
//!
//! **K_e = 0.47 and 0.9 are not reproduced.** Near rest (Ē ≈ 0) the target
//! θ̈ = −ω²θ + K_e(Ē\* − Ē)θ̇ is a linear oscillator with negative damping K_e·Ē\*; once that
//! exceeds 2ω = {{two_omega}} it no longer oscillates but runs away exponentially
//! (`control::LinearisationAtRest`). K_e·Ē\* is {{ke_e_slow}} for K_e = 0.03 ({{rest_slow}}), but
//! {{ke_e_fast}} for 0.47 ({{rest_fast}}) and {{ke_e_faster}} for 0.9 ({{rest_faster}}):
//! the law asks θ to reach its energy level within half a swing, which the unactuated shoulder
//! cannot follow, so the elbow folds to its {{theta2_stop}} stop at {{stop_fast}} and
//! {{stop_faster}}. The robot in the paper took three swings at K_e = 0.9, so its effective gain
//! was much smaller than eq. (9) with Ē in rad²/s² implies (drive saturation, a differently
//! scaled Ē, or both); the model cannot tell which.
//!
//! What the paper's fast swing-ups show, capture in a few swings, the model does reach, at a
//! smaller gain. A search over (K_e, R) (NLopt DIRECT-L and a capture-map screen, then Sbplx and
//! Ipopt; `brachio design swingup --search`) with the same kick finds K_e = {{search_ke}}, R = {{search_ratio}}: capture at
//! {{search_time}} after {{search_swings}} swings, at {{search_gain_ratio}} times {{less_or_more}} gain than
//! the paper's 0.9, with a peak elbow speed of {{search_elbow}} against the drive's
//! {{elbow_limit}}: {{search_elbow_note}}.
//!
//! {{figure:searched}}

#include <cmath>
#include <vector>

#include "brachio/control/target_dynamics.h"
#include "brachio/design/ladder.h"
#include "brachio/design/swingup.h"
#include "brachio/model/model_io.h"
#include "notebook.h"

using namespace brachio;

namespace {

// Three panels: joint angles and θ, the voltage, and Ē against Ē*; a line where the run ended.
void SwingUpFigure(notebook::Notebook& nb, const std::string& key, const std::string& title, const std::string& caption,
                   const sim::SimulationResult& run, double omega, double energy_target, double voltage_limit,
                   const std::string& headline = "") {
  io::Table t;
  t.columns = {"t", "theta1", "theta2", "theta", "voltage", "pseudo_energy"};
  for (const sim::Sample& s : run.trajectory) {
    const double theta = model::PolarAngle(s.x);
    t.rows.push_back({s.t, s.x[0], s.x[1], theta, s.voltage, control::PseudoEnergy(omega, theta, model::PolarRate(s.x))});
  }
  std::string end_label = "end";
  if (run.FirstCapture() != nullptr) end_label = "capture";
  if (run.status == sim::SimulationStatus::kJointLimit) end_label = "elbow stop";
  std::string s = "@TERMINAL@\nset output '@OUTPUT@'\n" + nb.Data(key, t);
  s += "set multiplot layout 3,1 title '" + title + "'\nset grid lc rgb '#dddddd'\nset key top left horizontal opaque\n";
  s += "set arrow 1 from " + notebook::Fixed(run.t_end, 6) + ", graph 0 to " + notebook::Fixed(run.t_end, 6) +
       ", graph 1 nohead dt 2 lc rgb '#2a9d8f'\n";
  s += "set label 1 '" + end_label + "' at " + notebook::Fixed(run.t_end, 6) +
       ", graph 0.9 right offset -0.5,0 tc rgb '#2a9d8f'\n";
  s += "set ylabel 'angle (rad)'\nplot $" + key + " using 1:2 with lines lw 2 lc rgb '#264653' title 'θ_1', '' using 1:3 "
       "with lines lw 2 lc rgb '#e76f51' title 'θ_2', '' using 1:4 with lines lw 1.5 dt 3 lc rgb '#2a9d8f' title 'θ'\n";
  s += "set ylabel 'v_r (V)'\nset yrange [" + notebook::Fixed(-voltage_limit, 1) + ":" + notebook::Fixed(voltage_limit, 1) +
       "]\nplot $" + key + " using 1:5 with lines lw 1.5 lc rgb '#6a4c93' title 'v_r'\nset yrange [*:*]\n";
  s += "set key bottom right opaque\nset xlabel 't (s)'\nset ylabel 'Ē (rad^2/s^2)'\nplot $" + key +
       " using 1:6 with lines lw 2 lc rgb '#264653' title 'Ē', " + notebook::Fixed(energy_target, 6) +
       " with lines dt 2 lw 1.5 lc rgb '#d62728' title 'Ē*'\n";
  s += "unset multiplot\n";
  nb.GnuplotFigure(key, caption, s, 900, 720, headline);
}

}  // namespace

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("fig07_09_swingup", options);
    const model::RobotModel robot = model::LoadModel("swingup-tuned");
    const double d = nb.Number("spacing", 0.6, "m", 1);

    const design::LadderDesign ladder_design = design::DesignLadder(design::LadderProblemFor(robot, d), design::LadderOptions{});
    if (ladder_design.report.status != design::SolverStatus::kConverged) throw std::runtime_error("ladder design failed");
    const double omega = nb.Number("omega", ladder_design.omega, "rad/s", 4);
    nb.Number("two_omega", 2.0 * omega, "s⁻¹", 2);

    design::SwingUpProblem base = design::SwingUpProblemFor(robot, d, omega);
    base.energy_ratio = nb.Number("ratio", 1.1, "", 1);
    base.tolerance = nb.Number("tolerance", 0.02, "m", 2);
    base.horizon = 15.0;
    base.kick.voltage = nb.Number("kick_voltage", 3.0, "V", 0);
    base.kick.duration = nb.Number("kick_duration", 0.1, "s", 1);
    nb.Number("theta2_stop", robot.limits.theta2 * 180.0 / M_PI, "deg", 0);
    nb.Number("elbow_limit", robot.limits.elbow_speed, "rad/s", 2);
    const double energy_target = base.energy_ratio * control::NominalPseudoEnergy(omega);

    struct Case {
      std::string key, name;
      double ke;
      // The paper kicks the first two runs one way and the K_e = 0.9 run the other, to start it
      // counter-clockwise: a positive voltage drives θ up, which is counter-clockwise here. The
      // bars on both sides make the model mirror-symmetric, so the sign changes no number.
      double kick_sign;
      const char* paper;
    };
    const std::vector<Case> cases = {{"slow", "0.03", 0.03, -1.0, "7.474 ± 0.080 s"},
                                     {"fast", "0.47", 0.47, -1.0, "3.843 ± 0.146 s"},
                                     {"faster", "0.9", 0.9, 1.0, "2.913 ± 0.025 s"}};
    std::vector<std::vector<std::string>> rows;
    for (const Case& c : cases) {
      design::SwingUpProblem p = base;
      p.ke = c.ke;
      p.kick.voltage = c.kick_sign * base.kick.voltage;
      const design::SwingUpEvaluation e = design::EvaluateSwingUp(p);
      const sim::SimulationResult run = design::SimulateSwingUp(p, 200.0);
      const control::RestLinearisation rest = control::LinearisationAtRest(omega, c.ke, energy_target);
      nb.Number("ke_e_" + c.key, rest.pumping_rate, "s⁻¹", 2);
      nb.Words("rest_" + c.key, rest.oscillates ? "an oscillation growing at " + notebook::Fixed(rest.growth_rate, 2) + " s⁻¹"
                                                : "no oscillation: real roots " + notebook::Fixed(rest.fast_root, 1) +
                                                      " and " + notebook::Fixed(rest.slow_root, 1) + " s⁻¹");
      std::string outcome;
      if (e.capture_consistent) {
        nb.Number("time_" + c.key, e.capture_time, "s", 2);
        nb.Number("swings_" + c.key, e.swings, "", 0);
        outcome = "captures at {{time_" + c.key + "}} after {{swings_" + c.key + "}} swings";
        nb.Words("outcome_" + c.key, "captures at " + notebook::Fixed(e.capture_time, 2) + " s");
      } else if (e.joint_limit_reached) {
        nb.Number("stop_" + c.key, e.t_end, "s", 2);
        outcome = "no capture: the elbow reaches its stop at {{stop_" + c.key + "}}";
        nb.Words("outcome_" + c.key, "no capture: elbow stop at " + notebook::Fixed(e.t_end, 2) + " s");
      } else {
        nb.Number("miss_" + c.key, e.min_miss, "m", 3);
        outcome = "no capture within the horizon (closest {{miss_" + c.key + "}})";
        nb.Words("outcome_" + c.key, "no capture (closest " + notebook::Fixed(e.min_miss, 3) + " m)");
      }
      nb.Number("peak_voltage_" + c.key, e.peak_voltage, "V", 2);
      rows.push_back({c.name, notebook::Fixed(c.kick_sign * base.kick.voltage, 0) + " V", outcome,
                      "{{peak_voltage_" + c.key + "}}", c.paper});
      SwingUpFigure(nb, "ke_" + c.key, "Swing-up, K_e = " + c.name + ", R = 1.1, swingup-tuned, d = 0.6 m",
                    std::string(c.key == "slow" ? "Fig. 7" : c.key == "fast" ? "Fig. 8" : "Fig. 9") + ": swing-up with K_e = " +
                        c.name + ": joint angles, voltage command and pseudo-energy (Ē* dashed).",
                    run, omega, energy_target, robot.limits.voltage, c.key == "fast" ? "swingup-ke-0.47.png" : "");
      nb.Compare("swing-up time, K_e = " + c.name, "outcome_" + c.key, c.paper,
                 e.capture_consistent
                     ? "Captures after {{swings_" + c.key + "}} swings; with this little pumping the time depends on "
                       "the kick (table in the Figs. 7–9 section)."
                     : rest.oscillates
                           ? "No capture, though the target still oscillates at rest (K_e·Ē\\* = {{ke_e_" + c.key + "}})."
                           : "K_e·Ē\\* = {{ke_e_" + c.key + "}} exceeds 2ω: the target runs away instead of oscillating "
                             "and the elbow folds to its stop; the robot's effective gain must have been far smaller.");
    }
    nb.Table("runs", {"K_e", "kick", "model", "peak v_r", "paper"}, rows);

    // K_e = 0.03 against the size of the kick.
    const std::vector<double> kicks = options.fast ? std::vector<double>{3.0, 5.0} : std::vector<double>{2.0, 3.0, 4.0, 5.0, 6.0};
    std::vector<std::vector<std::string>> kick_rows;
    for (const double v : kicks) {
      design::SwingUpProblem p = base;
      p.ke = 0.03;
      p.kick.voltage = v;
      const design::SwingUpEvaluation e = design::EvaluateSwingUp(p);
      const std::string k = "kick_" + notebook::Fixed(v, 0);
      if (e.capture_consistent) {
        nb.Number(k + "_time", e.capture_time, "s", 2);
        nb.Number(k + "_swings", e.swings, "", 0);
        kick_rows.push_back({notebook::Fixed(v, 0) + " V", "{{" + k + "_time}}", "{{" + k + "_swings}}"});
      } else {
        nb.Number(k + "_miss", e.min_miss, "m", 3);
        kick_rows.push_back({notebook::Fixed(v, 0) + " V", "no capture (closest {{" + k + "_miss}})", "–"});
      }
    }
    nb.Table("kicks", {"kick pulse", "capture time", "swings"}, kick_rows);
    std::string range;
    for (const double v : kicks) range += (range.empty() ? "" : ", ") + notebook::Fixed(v, 0);
    nb.Words("kick_range", range + " V");

    // The fastest capture-consistent design the search finds with the same kick.
    design::SwingUpSearchOptions search;
    search.objective = design::SwingUpObjective::kTime;
    const design::SwingUpDesign found = design::SearchSwingUp(base, search);
    if (found.report.status != design::SolverStatus::kConverged) throw std::runtime_error("the swing-up search found no design");
    nb.Number("search_ke", found.ke, "", 3);
    nb.Number("search_ratio", found.energy_ratio, "", 3);
    nb.Number("search_time", found.evaluation.capture_time, "s", 2);
    nb.Number("search_swings", found.evaluation.swings, "", 0);
    nb.Number("search_elbow", found.evaluation.peak_elbow_speed, "rad/s", 2);
    nb.Number("search_gain_ratio", found.ke < 0.9 ? 0.9 / found.ke : found.ke / 0.9, "", 1);
    nb.Words("less_or_more", found.ke < 0.9 ? "less" : "more");
    nb.Words("search_elbow_note", found.evaluation.peak_elbow_speed > 0.99 * robot.limits.elbow_speed
                                      ? "the fastest design sits on the drive's speed limit"
                                      : "within the drive's speed limit");
    nb.Words("search_summary", notebook::Fixed(found.evaluation.capture_time, 2) + " s, " +
                                   std::to_string(found.evaluation.swings) + " swings (K_e " + notebook::Fixed(found.ke, 3) +
                                   ", R " + notebook::Fixed(found.energy_ratio, 3) + ")");
    design::SwingUpProblem best = base;
    best.ke = found.ke;
    best.energy_ratio = found.energy_ratio;
    SwingUpFigure(nb, "searched", "Fastest searched swing-up: K_e = " + notebook::Fixed(found.ke, 3) + ", R = " +
                                      notebook::Fixed(found.energy_ratio, 3),
                  "The fastest capture-consistent swing-up found by the search, for comparison with Fig. 9.",
                  design::SimulateSwingUp(best, 200.0), omega, found.energy_ratio * control::NominalPseudoEnergy(omega),
                  robot.limits.voltage);
    nb.Compare("fastest swing-up", "search_summary", "2.913 s, 3 swings (K_e = 0.9)",
               "The model's fastest capture-consistent design, found by search with the same kick: {{search_swings}} "
               "swings, at {{search_gain_ratio}} times {{less_or_more}} gain than the paper's.");
    nb.Finish();
  });
}
