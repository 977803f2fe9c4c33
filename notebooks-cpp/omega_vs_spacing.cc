//! ## Beyond the paper: ω against the bar spacing, for every model of the paper's robot
//!
//! The paper designs one ladder, 0.6 m. A gait designer wants the whole curve: for each spacing d
//! the ω whose symmetric orbit reaches the next bar. `brachio design ladder --spacing A:B:N`
//! solves the family by continuation (each solve warm-started from its neighbour's ω), here for
//! the paper's four models over {{d_min}}–{{d_max}} in steps of {{d_step}}: {{converged}} of {{designs}}
//! designs converged, in {{seconds}} of computing.
//!
//! {{figure:family}}
//!
//! {{table:omega}}
//!
//! For Table 1, ω {{shape}}; the locomotion time π/ω is shortest where ω is largest. The two
//! tunings give the same ω to {{tunings_difference}}: they differ only in the elbow's friction,
//! which the law cancels. Against Table 1 they are {{tunings_offset}}. The lossless point-mass model of [8] lies {{point_mass_relation}} them (ω =
//! {{omega_point-mass_0.6}} at 0.6 m against {{omega_table1_0.6}} for Table 1).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "brachio/design/ladder.h"
#include "brachio/design/ladder_report.h"
#include "brachio/model/model_io.h"
#include "notebook.h"

using namespace brachio;

// The paper's robot in its four models. AcroMonk (the acromonk preset) reaches 0.63 m, short of
// most of this range; its own ladder is problems/acromonk-ladder-0.34.yaml.
static const std::vector<std::string>& PaperPresets() {
  static const std::vector<std::string> names = {"table1", "ladder-tuned", "swingup-tuned", "point-mass"};
  return names;
}

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("omega_vs_spacing", options);
    const double d_min = nb.Number("d_min", 0.30, "m", 2);
    const double d_max = nb.Number("d_max", 0.95, "m", 2);
    const double step = nb.Number("d_step", options.fast ? 0.05 : 0.01, "m", 2);
    std::vector<double> spacings;
    for (int k = 0; d_min + k * step <= d_max + 1e-9; ++k) spacings.push_back(d_min + k * step);

    const std::vector<double> shown = {0.4, 0.5, 0.6, 0.7, 0.8};
    std::vector<design::FamilySeries> series;
    std::vector<std::vector<double>> omegas;  // per preset, per spacing
    std::vector<std::vector<std::string>> rows(shown.size());
    std::vector<std::string> header = {"d"};
    int converged = 0, designs = 0;
    const auto start = std::chrono::steady_clock::now();
    for (const std::string& name : PaperPresets()) {
      const model::RobotModel m = model::LoadModel(name);
      const design::LadderProblem p = design::LadderProblemFor(m, 0.0);
      const std::vector<design::LadderDesign> family = design::DesignLadderFamily(p, spacings, design::LadderOptions{});
      design::FamilySeries s;
      s.name = name;
      s.table.columns = design::FamilyColumns();
      omegas.emplace_back();
      for (std::size_t i = 0; i < family.size(); ++i) {
        s.table.rows.push_back(design::FamilyRow(family[i], spacings[i]));
        const bool ok = family[i].report.status == design::SolverStatus::kConverged;
        converged += ok ? 1 : 0;
        ++designs;
        omegas.back().push_back(ok ? family[i].omega : std::nan(""));
      }
      nb.Data(name, s.table);
      series.push_back(std::move(s));
      header.push_back(name);
      for (std::size_t r = 0; r < shown.size(); ++r) {
        const auto it = std::find_if(spacings.begin(), spacings.end(), [&](double d) { return std::abs(d - shown[r]) < 1e-9; });
        const double w = omegas.back()[static_cast<std::size_t>(it - spacings.begin())];
        const std::string key = "omega_" + name + "_" + notebook::Fixed(shown[r], 1);
        nb.Number(key, w, "rad/s", 4);
        if (rows[r].empty()) rows[r].push_back(notebook::Fixed(shown[r], 1) + " m");
        rows[r].push_back("{{" + key + ":bare}}");
      }
    }
    nb.Number("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), "s", 2);
    nb.Number("converged", converged, "", 0);
    nb.Number("designs", designs, "", 0);
    for (std::string& h : header) h = h == "d" ? "d" : "ω, " + h + " (rad/s)";
    nb.Table("omega", header, rows);
    const std::vector<std::string> names = PaperPresets();
    const auto index_of = [&](const std::string& name) {
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
    };
    const std::vector<double>& table1 = omegas[index_of("table1")];
    // The tunings against Table 1: the smallest and largest offset over the range.
    double lowest = 1e300, highest = -1e300;
    for (const char* tuned : {"ladder-tuned", "swingup-tuned"}) {
      for (std::size_t i = 0; i < spacings.size(); ++i) {
        const double offset = omegas[index_of(tuned)][i] - table1[i];
        lowest = std::min(lowest, offset);
        highest = std::max(highest, offset);
      }
    }
    nb.Words("tunings_offset", highest < 0.0 ? "below it everywhere, by " + notebook::Fixed(-highest, 3) + " to " +
                                                   notebook::Fixed(-lowest, 3) + " rad/s"
                               : lowest > 0.0 ? "above it everywhere, by " + notebook::Fixed(lowest, 3) + " to " +
                                                    notebook::Fixed(highest, 3) + " rad/s"
                                              : "within " + notebook::Fixed(std::max(-lowest, highest), 3) +
                                                    " rad/s of it, on both sides");
    // The shape of Table 1's curve: where its maximum lies, and whether it falls again after it.
    const std::size_t peak = static_cast<std::size_t>(std::max_element(table1.begin(), table1.end()) - table1.begin());
    const double d_peak = spacings[peak];
    if (peak + 1 == spacings.size()) {
      nb.Words("shape", "rises with the spacing over the whole range, to " + notebook::Fixed(table1[peak], 4) +
                            " rad/s at " + notebook::Fixed(d_peak, 2) + " m");
    } else if (peak == 0) {
      nb.Words("shape", "falls with the spacing over the whole range");
    } else {
      nb.Words("shape", "rises with the spacing to a maximum of " + notebook::Fixed(table1[peak], 4) + " rad/s at d = " +
                            notebook::Fixed(d_peak, 2) + " m, then falls to " + notebook::Fixed(table1.back(), 4) +
                            " rad/s at " + notebook::Fixed(spacings.back(), 2) + " m, toward full reach (l1 + l2 = " +
                            notebook::Fixed(model::LoadModel("table1").parameters.l1 + model::LoadModel("table1").parameters.l2, 1) +
                            " m)");
    }
    double tunings = 0.0;
    for (std::size_t i = 0; i < spacings.size(); ++i) {
      tunings = std::max(tunings, std::abs(omegas[index_of("ladder-tuned")][i] - omegas[index_of("swingup-tuned")][i]));
    }
    nb.Words("tunings_difference", tunings < 1e-6 ? "better than 1e-6 rad/s" : notebook::Fixed(tunings, 6) + " rad/s");
    // Where the point-mass model lies relative to the three robot models at every spacing.
    int below = 0, above = 0;
    for (std::size_t i = 0; i < spacings.size(); ++i) {
      double pm = std::nan(""), lo = 1e300, hi = -1e300;
      for (std::size_t s = 0; s < names.size(); ++s) {
        if (names[s] == "point-mass") {
          pm = omegas[s][i];
        } else if (!std::isnan(omegas[s][i])) {
          lo = std::min(lo, omegas[s][i]);
          hi = std::max(hi, omegas[s][i]);
        }
      }
      if (pm < lo) ++below;
      if (pm > hi) ++above;
    }
    const int n = static_cast<int>(spacings.size());
    nb.Words("point_mass_relation", below == n ? "below all of" : above == n ? "above all of" : "crosses");
    nb.Figure(
        "family", "ω(d) of the symmetric ladder orbit for the paper's four models (above) and the locomotion time π/ω (below).",
        [&](const std::string& path) { design::PlotFamily(series, path, "Ladder frequency against bar spacing"); },
        "omega-vs-spacing.png");
    nb.Finish();
  });
}
