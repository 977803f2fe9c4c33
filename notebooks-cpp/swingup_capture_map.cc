//! ## Beyond the paper: which swing-up gains catch the bar
//!
//! The paper tries three gains. The capture map evaluates a whole grid of them: for each
//! (K_e, R) the swing-up from hanging (kick θ̇ = {{kick_speed}}, the swing-up-tuned model,
//! ω = {{omega}}, a bar {{spacing}} away on either side, tolerance {{tolerance}}, horizon
//! {{horizon}}) either catches a bar within the drive's limits or not. This grid is
//! {{ke_count}} × {{ratio_count}} (K_e {{ke_min:bare}}–{{ke_max:bare}}, R {{ratio_min:bare}}–{{ratio_max:bare}}),
//! {{cells}} swing-ups on {{threads}} threads in {{seconds}}.
//!
//! {{figure:map}}
//!
//! {{consistent}} of the {{cells}} designs are capture-consistent, none with K_e above
//! {{largest_consistent_ke:bare}}; {{stopped}} end with the elbow at its {{theta2_stop}} stop
//! (the runaway of Figs. 8–9). The fastest capture on the grid is {{fastest_time}} (K_e = {{fastest_ke:bare}},
//! R = {{fastest_ratio:bare}}). Between neighbouring capture-consistent cells the number of
//! swings changes by up to {{largest_swing_jump}} and the capture time by up to
//! {{largest_time_jump}}: {{smoothness}}.

#include <algorithm>
#include <cmath>
#include <vector>

#include "brachio/design/ladder.h"
#include "brachio/design/swingup.h"
#include "brachio/design/swingup_report.h"
#include "brachio/model/model_io.h"
#include "notebook.h"

using namespace brachio;

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("swingup_capture_map", options);
    const model::RobotModel robot = model::LoadModel("swingup-tuned");
    const double d = nb.Number("spacing", 0.6, "m", 1);
    const design::LadderDesign ladder_design = design::DesignLadder(design::LadderProblemFor(robot, d), design::LadderOptions{});
    if (ladder_design.report.status != design::SolverStatus::kConverged) throw std::runtime_error("ladder design failed");

    design::SwingUpProblem base = design::SwingUpProblemFor(robot, d, nb.Number("omega", ladder_design.omega, "rad/s", 4));
    base.kick.speed = nb.Number("kick_speed", 0.5, "rad/s", 1);
    base.tolerance = nb.Number("tolerance", 0.02, "m", 2);
    base.horizon = nb.Number("horizon", 15.0, "s", 0);
    nb.Number("theta2_stop", robot.limits.theta2 * 180.0 / M_PI, "deg", 0);

    const int nk = static_cast<int>(nb.Number("ke_count", options.fast ? 16 : 60, "", 0));
    const int nr = static_cast<int>(nb.Number("ratio_count", options.fast ? 9 : 41, "", 0));
    const double ke_min = nb.Number("ke_min", 0.01, "", 2), ke_max = nb.Number("ke_max", 1.5, "", 2);
    const double r_min = nb.Number("ratio_min", 0.9, "", 1), r_max = nb.Number("ratio_max", 1.3, "", 1);
    std::vector<double> ke, ratio;
    for (int i = 0; i < nk; ++i) ke.push_back(ke_min + (ke_max - ke_min) * i / (nk - 1));
    for (int j = 0; j < nr; ++j) ratio.push_back(r_min + (r_max - r_min) * j / (nr - 1));
    const int threads = static_cast<int>(nb.Number("threads", 2, "", 0));
    const design::CaptureMap map = design::EvaluateCaptureMap(base, ke, ratio, threads, nullptr);
    nb.Number("cells", static_cast<double>(map.cells.size()), "", 0);
    nb.Number("seconds", map.wall_seconds, "s", 1);
    nb.Data("map", design::CaptureMapTable(map));

    int consistent = 0, stopped = 0;
    double fastest = std::numeric_limits<double>::infinity(), fastest_ke = 0.0, fastest_ratio = 0.0, largest_ke = 0.0;
    for (std::size_t i = 0; i < ke.size(); ++i) {
      for (std::size_t j = 0; j < ratio.size(); ++j) {
        const design::SwingUpEvaluation& e = map.at(i, j);
        if (e.joint_limit_reached) ++stopped;
        if (!e.capture_consistent) continue;
        ++consistent;
        largest_ke = std::max(largest_ke, ke[i]);
        if (e.capture_time < fastest) {
          fastest = e.capture_time;
          fastest_ke = ke[i];
          fastest_ratio = ratio[j];
        }
      }
    }
    if (consistent == 0) throw std::runtime_error("no capture-consistent design on the grid");
    // The largest change between neighbouring capture-consistent cells.
    int swing_jump = 0;
    double time_jump = 0.0;
    for (std::size_t i = 0; i < ke.size(); ++i) {
      for (std::size_t j = 0; j < ratio.size(); ++j) {
        const design::SwingUpEvaluation& e = map.at(i, j);
        if (!e.capture_consistent) continue;
        for (const auto& [di, dj] : {std::pair<std::size_t, std::size_t>{1, 0}, {0, 1}}) {
          if (i + di >= ke.size() || j + dj >= ratio.size()) continue;
          const design::SwingUpEvaluation& f = map.at(i + di, j + dj);
          if (!f.capture_consistent) continue;
          swing_jump = std::max(swing_jump, std::abs(e.swings - f.swings));
          time_jump = std::max(time_jump, std::abs(e.capture_time - f.capture_time));
        }
      }
    }
    nb.Number("largest_swing_jump", swing_jump, "", 0);
    nb.Words("smoothness", swing_jump > 1 ? "the landscape jumps, which is why the swing-up search starts with a global "
                                            "method (DIRECT-L and a capture-map screen) on a graded objective rather "
                                            "than a gradient method"
                                          : "the landscape is smooth at this resolution");
    nb.Number("largest_time_jump", time_jump, "s", 1);
    nb.Number("consistent", consistent, "", 0);
    nb.Number("stopped", stopped, "", 0);
    nb.Number("largest_consistent_ke", largest_ke, "", 2);
    nb.Number("fastest_time", fastest, "s", 2);
    nb.Number("fastest_ke", fastest_ke, "", 3);
    nb.Number("fastest_ratio", fastest_ratio, "", 3);
    nb.Figure(
        "map", "Capture time of the capture-consistent designs (left) and the closest approach to a bar (right) over (K_e, R).",
        [&](const std::string& path) {
          design::PlotCaptureMap(map, path, "Swing-up capture map, swingup-tuned, d = 0.6 m, kick 0.5 rad/s");
        },
        "swingup-capture-map.png");
    nb.Finish();
  });
}
