//! ## Fig. 4: the hanging robot driven by a sine voltage
//!
//! The paper identifies its model (Table 1) by driving the hanging robot with step and sine
//! voltages and comparing the joint angles with simulation; Fig. 4 shows v_r = sin(2πt) and
//! v_r = sin(πt). We have no recordings of the robot, so this notebook shows the other half of
//! that comparison, the model's responses, together with the question a reader of Fig. 4 should
//! ask: how much would the traces move if the model were somewhat wrong? Each input is run on
//! Table 1 and on three variants: the elbow's Coulomb friction c2 30 % lower and 30 % higher,
//! and the paper's own swing-up tuning (`swingup-tuned`: m1 {{tuned_m1}}, m2 {{tuned_m2}}).
//!
//! {{figure:responses}}
//!
//! Only the elbow is driven: with 1 V the drive gives K·1 V = {{torque}} at the peak, against
//! an elbow Coulomb friction of {{c2}}, so the elbow is held still until the command passes
//! c2/K: {{stick_voltage}} for Table 1, {{stick_voltage_high}} for c2 + 30 % (the flat start of those
//! traces). The shoulder moves only through the coupling ({{theta1_peak_slow}} peak to peak at 0.5 Hz).
//! Over {{duration}} the root-mean-square change of θ2 from the Table 1 trace is:
//!
//! {{table:sensitivity}}
//!
//! A 30 % error in the elbow's Coulomb friction moves the traces {{friction_vs_mass}} times as
//! much as the mass retuning of sec. 4.2.2 does (the smallest friction effect over the largest
//! mass effect), so {{friction_verdict}}. The simulator holds a joint by static friction exactly (stick and
//! slip are events), so the flat stretches are exact, not the slow creep of a smoothed friction.

#include <cmath>
#include <stdexcept>
#include <vector>

#include "brachio/control/voltage_source.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"
#include "notebook.h"

using namespace brachio;

namespace {

constexpr double kDeg = 180.0 / M_PI;

struct Variant {
  std::string name;
  model::Parameters plant;
};

sim::SimulationResult Respond(const model::Parameters& plant, double frequency_hz, double duration) {
  const control::SineVoltage input(1.0, frequency_hz);  // v_r = 1 V · sin(2π f t)
  sim::SimulationOptions o;
  o.t_final = duration;
  o.output_rate = 100.0;
  return sim::Simulate(plant, input, model::State::Zero(), o);
}

}  // namespace

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("fig04_sine_response", options);
    const model::Parameters table1 = model::LoadModel("table1").parameters;
    std::vector<Variant> variants = {{"Table 1", table1}};
    variants.push_back({"c2 - 30 %", table1});
    variants.back().plant.c2 *= 0.7;
    variants.push_back({"c2 + 30 %", table1});
    variants.back().plant.c2 *= 1.3;
    variants.push_back({"swingup-tuned", model::LoadModel("swingup-tuned").parameters});

    const double duration = nb.Number("duration", 6.0, "s", 0);
    nb.Number("torque", table1.K * 1.0, "N·m", 2);
    nb.Number("c2", table1.c2, "N·m", 2);
    nb.Number("stick_voltage", table1.c2 / table1.K, "V", 2);
    nb.Number("stick_voltage_high", variants[2].plant.c2 / variants[2].plant.K, "V", 2);
    nb.Number("tuned_m1", variants[3].plant.m1, "kg", 2);
    nb.Number("tuned_m2", variants[3].plant.m2, "kg", 2);

    // Both inputs on every variant, sampled at 100 Hz: one table per input, angles in degrees.
    const std::vector<std::pair<std::string, double>> inputs = {{"fast", 1.0}, {"slow", 0.5}};
    std::string data;
    std::vector<std::vector<std::string>> sensitivity;
    double smallest_friction_effect = 1e300, largest_mass_effect = 0.0;
    for (const auto& [name, hz] : inputs) {
      io::Table table;
      table.columns = {"t"};
      std::vector<sim::SimulationResult> runs;
      for (std::size_t v = 0; v < variants.size(); ++v) {
        runs.push_back(Respond(variants[v].plant, hz, duration));
        if (!runs.back().ok()) throw std::runtime_error("simulation failed: " + runs.back().message);
        table.columns.push_back("theta1_" + std::to_string(v));
        table.columns.push_back("theta2_" + std::to_string(v));
      }
      const std::size_t n = runs.front().trajectory.size();
      for (const sim::SimulationResult& r : runs) {
        // Same end time and output rate: every run has the same sample times.
        if (r.trajectory.size() != n || r.trajectory.back().t != runs.front().trajectory.back().t) {
          throw std::runtime_error("the variants' runs are not sampled alike");
        }
      }
      double theta1_min = 0.0, theta1_max = 0.0;
      std::vector<double> rms(variants.size(), 0.0);
      for (std::size_t k = 0; k < n; ++k) {
        std::vector<double> row = {runs.front().trajectory[k].t};
        for (std::size_t v = 0; v < variants.size(); ++v) {
          const model::State& x = runs[v].trajectory[k].x;
          row.push_back(kDeg * x[0]);
          row.push_back(kDeg * x[1]);
          const double d = kDeg * (x[1] - runs.front().trajectory[k].x[1]);
          rms[v] += d * d / static_cast<double>(n);
        }
        theta1_min = std::min(theta1_min, row[1]);
        theta1_max = std::max(theta1_max, row[1]);
        table.rows.push_back(row);
      }
      data += nb.Data(name, table);
      if (name == "slow") nb.Number("theta1_peak_slow", theta1_max - theta1_min, "deg", 1);
      for (std::size_t v = 1; v < variants.size(); ++v) {
        nb.Number("rms_" + name + "_" + std::to_string(v), std::sqrt(rms[v]), "deg", 1);
      }
      smallest_friction_effect = std::min({smallest_friction_effect, std::sqrt(rms[1]), std::sqrt(rms[2])});
      largest_mass_effect = std::max(largest_mass_effect, std::sqrt(rms[3]));
    }
    const double ratio = nb.Number("friction_vs_mass", smallest_friction_effect / largest_mass_effect, "", 1);
    nb.Words("friction_verdict", ratio > 1.0 ? "a close match in Fig. 4 is evidence above all that c2 is right, and says "
                                               "less about m1 and m2"
                                             : "a close match in Fig. 4 constrains the masses at least as much as the "
                                               "elbow friction");
    for (std::size_t v = 1; v < variants.size(); ++v) {
      const std::string i = std::to_string(v);
      sensitivity.push_back({variants[v].name, "{{rms_fast_" + i + "}}", "{{rms_slow_" + i + "}}"});
    }
    nb.Table("sensitivity", {"plant", "θ2 change, v_r = sin(2πt)", "θ2 change, v_r = sin(πt)"}, sensitivity);

    std::string plot = "@TERMINAL@\nset output '@OUTPUT@'\n" + data;
    // Four panels below one title and one legend.
    plot += "set multiplot layout 2,2 title 'Hanging robot under a 1 V sine input: Table 1 and three variants' "
            "margins 0.08,0.98,0.08,0.84 spacing 0.08,0.13\n";
    plot += "set grid lc rgb '#dddddd'\nset xlabel 't (s)'\n";
    plot += "set key at screen 0.5, screen 0.925 center horizontal maxrows 1\n";
    const std::vector<std::string> colours = {"black", "#1f77b4", "#d62728", "#2ca02c"};
    bool first_panel = true;
    const auto panel = [&](const std::string& block, int joint, const std::string& title) {
      std::string p = "set title '" + title + "'\nset ylabel '" + (joint == 1 ? "θ1 (deg)" : "θ2 (deg)") + "'\nplot ";
      for (std::size_t v = 0; v < variants.size(); ++v) {
        const int column = 2 + 2 * static_cast<int>(v) + (joint - 1);
        p += (v ? ", " : "") + std::string("$") + block + " using 1:" + std::to_string(column) + " with lines lw " +
             (v == 0 ? "2.5" : "1.3") + (v == 0 ? "" : " dt " + std::to_string(v + 1)) + " lc rgb '" + colours[v] +
             "' " + (first_panel ? "title '" + variants[v].name + "'" : std::string("notitle"));
      }
      first_panel = false;
      return p + "\n";
    };
    plot += panel("fast", 1, "v_r = sin(2πt)") + panel("slow", 1, "v_r = sin(πt)");
    plot += panel("fast", 2, "v_r = sin(2πt)") + panel("slow", 2, "v_r = sin(πt)");
    plot += "unset multiplot\n";
    nb.GnuplotFigure("responses",
                     "Joint angles of the hanging robot under v_r = sin(2πt) (left) and sin(πt) (right), Table 1 "
                     "(thick) and three model variants.",
                     plot, 1000, 640);
    nb.Finish();
  });
}
