//! ## Beyond the paper: how likely each design is to work on a robot that differs from its model
//!
//! The paper's authors retuned the elbow's friction by hand until the robot worked. Here each
//! design runs through the runtime stack (the `Supervisor` and the `SimulatedRobot` at 500 Hz,
//! lock-step, with the sensor and gripper models) on robots sampled around Table 1: link masses
//! within ±5 % and the elbow's Coulomb friction c2 within ±s, both uniform, for s from 0 to
//! {{largest_error}}. Each point is {{samples}} samples the robust design was not made on; the bars are
//! 95 % Wilson intervals. The designs: the nominal 0.6 m ladder (ω = {{nominal_omega}}), the
//! robust one (`design ladder --robust problems/uncertainty-paper.yaml`: the law compensates c2
//! as {{robust_scale:bare}} × its model, ω = {{robust_omega}}), both for 3 rungs from the ceiling, and
//! the searched swing-up (`problems/paper-swingup-0.6.yaml` on Table 1) from hanging followed by
//! 3 rungs. The sweep is a `verify` study (`brachio study`, `include/brachio/study/study.h`):
//! `studies/robustness.yaml` runs the same for the robust swing-up too and the masses ±0–10 %.
//!
//! {{figure:probability}}
//!
//! {{table:probability}}
//!
//! With the paper's ±30 % the nominal ladder completes {{nominal_at_30}} of its samples and the robust
//! one {{robust_at_30}}. Without any friction error the nominal design completes {{nominal_at_0}}: the
//! masses alone cost it little. The swing-up completes {{swingup_at_30}} at ±30 %: its searched design
//! rides the elbow's speed limit, and it is not yet designed for robustness. {{computing}}

#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "brachio/config/controller_config.h"
#include "brachio/design/problem.h"
#include "brachio/io/csv.h"
#include "brachio/model/model_io.h"
#include "brachio/study/robust.h"
#include "brachio/study/study.h"
#include "brachio/study/uncertainty.h"
#include "brachio/study/verify.h"
#include "notebook.h"

using namespace brachio;

namespace {

study::Uncertainty MassesAndFriction(double c2_error) {
  return study::ParseUncertainty(
      fmt::format("uncertainty: sweep\nseed: 1\nplant:\n  m1: {{distribution: uniform, relative: 5 %}}\n"
                  "  m2: {{distribution: uniform, relative: 5 %}}\n  c2: {{distribution: uniform, relative: {} %}}\n",
                  100.0 * c2_error),
      "robustness notebook");
}

// The shipped problems, on the Table 1 robot (the swing-up's file names the swing-up tuning).
design::DesignProblem PaperProblem(const char* file) {
  design::DesignProblem p = design::LoadProblem(std::string(BRACHIO_SOURCE_DIR "/problems/") + file);
  p.plant = "table1";
  p.controller.clear();
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("robustness", options);
    const auto start = std::chrono::steady_clock::now();
    const int samples = static_cast<int>(nb.Number("samples", options.fast ? 60 : 400, "", 0));
    const design::DesignProblem ladder = PaperProblem("paper-ladder-0.6.yaml");
    const design::ProblemModels models = design::LoadModels(ladder);
    const design::LadderSolution nominal_solution = design::SolveLadder(ladder, models, design::LadderOptions{});
    if (!nominal_solution.converged()) throw std::runtime_error("the nominal ladder design did not converge");
    const config::ControllerConfig nominal = design::ToControllerConfig(ladder, models, nominal_solution, "robustness notebook");
    nb.Number("nominal_omega", nominal.rungs.front().omega, "rad/s", 4);

    study::RobustLadderOptions ro;
    ro.samples = options.fast ? 60 : 200;
    ro.evaluations = options.fast ? 12 : 30;
    ro.threads = 2;
    // problems/uncertainty-paper.yaml: the same distributions and seed, so the same samples.
    const study::RobustLadderResult robust = study::DesignRobustLadder(ladder, models, MassesAndFriction(0.3), ro, "robustness notebook");
    nb.Number("robust_scale", robust.scale, "", 3);
    nb.Number("robust_omega", robust.config.rungs.front().omega, "rad/s", 4);

    const design::DesignProblem swingup_problem = PaperProblem("paper-swingup-0.6.yaml");
    const design::ProblemModels swingup_models = design::LoadModels(swingup_problem);
    const design::SwingUpSolution swingup_solution = design::SolveSwingUp(design::ForConfig(swingup_problem), swingup_models);
    if (!swingup_solution.converged()) throw std::runtime_error("the swing-up search did not converge");
    const config::ControllerConfig swingup =
        design::ToControllerConfig(design::ForConfig(swingup_problem), swingup_models, swingup_solution, "robustness notebook");

    const std::vector<double> errors = options.fast ? std::vector<double>{0.0, 0.3} : std::vector<double>{0.0, 0.1, 0.2, 0.3, 0.4};
    nb.Number("largest_error", 100.0 * errors.back(), "%", 0);
    // The sweep is a `verify` study (study/study.h, as studies/robustness.yaml): the configs
    // written where it names them, its table read back.
    const std::string folder = nb.Path("study");
    std::filesystem::remove_all(folder);  // a fresh run: no results of an earlier build resumed
    std::filesystem::create_directories(folder);
    config::SaveConfig(folder + "/nominal-ladder.yaml", nominal);
    // The robust config's own model is the compensated one the law uses; the robot is Table 1
    // (what `brachio design ladder --robust` records, and `verify` and the study then run).
    config::ControllerConfig robust_config = robust.config;
    robust_config.provenance.nominal_robot = ladder.plant;
    config::SaveConfig(folder + "/robust-ladder.yaml", robust_config);
    config::SaveConfig(folder + "/swingup.yaml", swingup);
    std::string c2_errors;
    for (const double e : errors) c2_errors += fmt::format("{}{} %", c2_errors.empty() ? "" : ", ", 100.0 * e);
    const study::Study sweep = study::ParseStudy(
        fmt::format("study: robustness\ncommand: verify\nparameters:\n  configs:\n"
                    "    - {{name: nominal, file: '{0}/nominal-ladder.yaml', start: ceiling}}\n"
                    "    - {{name: robust, file: '{0}/robust-ladder.yaml', start: ceiling}}\n"
                    "    - {{name: swingup, file: '{0}/swingup.yaml', start: hanging}}\n"
                    "  c2_error: [{1}]\n  mass_error: [5 %]\n  samples: {2}\n  first_sample: 100000\n  threads: 2\n"
                    "outputs: {{table: robustness.csv}}\n",
                    folder, c2_errors, samples),
        "robustness notebook");
    study::RunStudy(sweep, folder + "/out", "notebook_robustness", {});
    const std::string csv_path = folder + "/out/robustness.csv";
    const io::TextTable csv = io::ReadCsvText(csv_path);
    // One point of the study's table: p and its interval for a config at a c2 error.
    struct Point {
      double p = 0.0, low = 0.0, high = 0.0;
    };
    const auto point = [&](const std::string& config, double error) {
      for (std::size_t i = 0; i < csv.rows.size(); ++i) {
        if (csv.rows[i][0] == config && io::ParseCsvNumber(csv, i, 1, csv_path) == 100.0 * error) {
          return Point{io::ParseCsvNumber(csv, i, 5, csv_path), io::ParseCsvNumber(csv, i, 6, csv_path),
                       io::ParseCsvNumber(csv, i, 7, csv_path)};
        }
      }
      throw std::runtime_error("the study's table has no row for " + config);
    };
    io::Table table;
    table.columns = {"c2_error", "nominal", "nominal_low", "nominal_high", "robust", "robust_low", "robust_high",
                     "swingup", "swingup_low", "swingup_high"};
    std::vector<std::vector<std::string>> rows;
    for (const double e : errors) {
      const Point a = point("nominal", e), b = point("robust", e), c = point("swingup", e);
      table.rows.push_back({100.0 * e, a.p, a.low, a.high, b.p, b.low, b.high, c.p, c.low, c.high});
      const std::string tag = notebook::Fixed(100.0 * e, 0);
      nb.Number("nominal_at_" + tag, a.p, "", 3);
      nb.Number("robust_at_" + tag, b.p, "", 3);
      nb.Number("swingup_at_" + tag, c.p, "", 3);
      const auto cell = [](const Point& r) { return fmt::format("{:.3f} [{:.3f}, {:.3f}]", r.p, r.low, r.high); };
      rows.push_back({"±" + tag + " %", cell(a), cell(b), cell(c)});
    }
    nb.Table("probability", {"c2 error", "nominal ladder", "robust ladder", "swing-up + ladder"}, rows);
    const std::string data = nb.Data("probability", table);
    std::string plot = "@TERMINAL@\nset output '@OUTPUT@'\n" + data;
    plot += "set grid lc rgb '#dddddd'\nset xlabel 'elbow Coulomb friction error, uniform ±s (%)'\n"
            "set ylabel 'probability of completing the task'\nset yrange [0:1.05]\nset xrange [-2:" +
            notebook::Fixed(100.0 * errors.back() + 2.0, 0) +
            "]\nset key bottom left opaque box\nset title 'Table 1 robots, masses ±5 %, lock-step runtime, " +
            std::to_string(samples) + " samples per point'\n";
    plot += "plot $probability using 1:2:3:4 with yerrorlines lw 2 lc rgb '#d62728' title 'nominal ladder', "
            "$probability using 1:5:6:7 with yerrorlines lw 2 lc rgb '#1f77b4' title 'robust ladder', "
            "$probability using 1:8:9:10 with yerrorlines lw 2 dt 2 lc rgb '#2ca02c' title 'swing-up, then the ladder'\n";
    nb.GnuplotFigure("probability",
                     "Success probability against the size of the elbow-friction error, with 95 % Wilson intervals.", plot,
                     900, 560);
    nb.Words("computing", fmt::format("The whole study (the robust design's search and {} verified tasks) took {:.1f} s.",
                                      3 * samples * static_cast<int>(errors.size()),
                                      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
    nb.Finish();
  });
}
