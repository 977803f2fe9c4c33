//! ## Beyond the paper: a model identified from what the robot did (`brachio identify`)
//!
//! The paper fits Table 1 by hand, matching simulated responses to measured ones (Fig. 4).
//! `brachio identify` (`include/brachio/ident/identify.h`) makes that fit a computation: first
//! inverse dynamics, the smoothed log's equations of motion solved for the parameters by least
//! squares; then output error, the hybrid simulator replaying the logged input over short windows,
//! each from the log's own state at its start, and Levenberg–Marquardt moving the parameters until
//! the simulated angles match the logged ones. It reports a standard deviation σ for every fitted
//! parameter and names the combinations the data does not determine instead of returning numbers
//! for them (those stay at the base model's values).
//!
//! ### AcroMonk, a real brachiator
//!
//! AcroMonk (DFKI's underactuated lab) has a passive shoulder at the holding hook and a
//! torque-controlled elbow; its recordings are in `../shared/data/acromonk/` (BSD 3-Clause, the
//! lab's `LICENSE` beside them). The input is the elbow motor's measured torque (`--input torque`,
//! so K = 1 and is not fitted); the shoulder angle is estimated from an IMU, not measured by an
//! encoder. The fit is the one `scripts/identify-acromonk` runs: the column map
//! `problems/acromonk-columns.yaml`, the base model `acromonk` (the lab's URDF,
//! `problems/models/acromonk.yaml`), the free swings while hook_1 holds the bar
//! (`ZB_pd_1x.csv@0.1026:3.6894`, `BF_pd_5x.csv@0.2455:2.0687,4.7258:6.5459,9.3779:11.1117`),
//! `--fit m2,lc2,I1,I2,d1,d2,c1,c2` and output-error windows of 0.15 s (the elbow is under the
//! driver's stiff PD loop, so its torque replayed open loop drifts within a few tenths of a
//! second; short windows keep the error about the model).
//!
//! {{acromonk}}
//!
//! ### A synthetic robot with a known answer
//!
//! The same fit on a log whose answer is known: the Table 1 robot perturbed (m2 +8 %, lc2 −5 %,
//! c2 = {{truth_c2}}, d1 = {{truth_d1}}), hanging and driven by a sum of three sines (3, 2 and 1 V
//! at 0.7, 1.9 and 3.3 Hz) for {{synthetic_duration}}, simulated by the hybrid simulator, sampled
//! irregularly (every 3 to 5 ms) with noise of {{angle_noise}} on the angles and 20 times that
//! on the rates, as `tests/identify_test.cc` does. The input is a voltage and K is known (measured
//! on a bench), so `m2,lc2,I1,I2,d1,d2,c1,c2` are fitted on the base `table1`. z is the
//! estimate's error in units of its σ:
//!
//! {{table:synthetic}}
//!
//! {{synthetic_verdict}} Table 1 reproduces this log with a θ2 error of {{synthetic_base_theta2}}
//! (window by window, 0.5 s windows); the identified model with {{synthetic_fit_theta2}}.
//! {{computing}}

#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "brachio/control/voltage_source.h"
#include "brachio/ident/identify.h"
#include "brachio/ident/motion_log.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"
#include "notebook.h"

using namespace brachio;

namespace {

constexpr double kDeg = 180.0 / M_PI;
const std::vector<std::string> kFit = {"m2", "lc2", "I1", "I2", "d1", "d2", "c1", "c2"};

std::string Unit(const std::string& name) {
  if (name == "m1" || name == "m2") return "kg";
  if (name == "lc1" || name == "lc2") return "m";
  if (name == "I1" || name == "I2") return "kg·m²";
  if (name == "d1" || name == "d2") return "N·m·s/rad";
  if (name == "c1" || name == "c2") return "N·m";
  if (name == "K") return "N·m/V";
  return "";
}

double Value(const model::Parameters& p, const std::string& name) {
  if (name == "m2") return p.m2;
  if (name == "lc2") return p.lc2;
  if (name == "I1") return p.I1;
  if (name == "I2") return p.I2;
  if (name == "d1") return p.d1;
  if (name == "d2") return p.d2;
  if (name == "c1") return p.c1;
  if (name == "c2") return p.c2;
  if (name == "K") return p.K;
  throw std::logic_error("no parameter " + name);
}

std::string G4(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "–"; }

const ident::FittedParameter& Row(const ident::IdentifyResult& r, const std::string& name) {
  for (const ident::FittedParameter& p : r.table)
    if (p.name == name) return p;
  throw std::runtime_error("the fit reported no " + name);
}

// Several logs' errors pooled by their sample counts (RMS of all their samples together).
struct Pooled {
  double theta1 = 0, theta2 = 0, torque = 0, measured = 0, joint1 = 0;
};
Pooled Pool(const std::vector<ident::FitErrors>& errors) {
  Pooled s;
  double n = 0;
  for (const ident::FitErrors& e : errors) {
    const double w = static_cast<double>(e.samples);
    n += w;
    s.theta1 += w * e.theta1_rms * e.theta1_rms;
    s.theta2 += w * e.theta2_rms * e.theta2_rms;
    s.torque += w * e.torque_rms * e.torque_rms;
    s.measured += w * e.torque_rms_measured * e.torque_rms_measured;
    s.joint1 += w * e.joint1_rms * e.joint1_rms;
  }
  if (n <= 0) throw std::runtime_error("no samples to evaluate");
  for (double* v : {&s.theta1, &s.theta2, &s.torque, &s.measured, &s.joint1}) *v = std::sqrt(*v / n);
  return s;
}

void RequireFit(const ident::IdentifyResult& r, const std::string& what) {
  if (r.status == ident::IdentifyStatus::kNoInformation || r.status == ident::IdentifyStatus::kNumericalFailure)
    throw std::runtime_error(what + ": " + ident::IdentifyStatusName(r.status) + ": " + r.message);
}

// The AcroMonk part; returns the text for {{acromonk}} (plain text with placeholders).
std::string AcroMonk(notebook::Notebook& nb, const std::string& data) {
  const ident::ColumnMap map = ident::ReadColumnMap(BRACHIO_SOURCE_DIR "/problems/acromonk-columns.yaml");
  const auto windows = [&](const std::string& file, const std::vector<std::pair<double, double>>& spans) {
    const ident::MotionLog log = ident::ReadMotionLog(data + "/" + file, &map);
    std::vector<ident::MotionLog> out;
    for (const auto& [a, b] : spans) {
      out.push_back(ident::Window(log, a, b));
      out.back().path = fmt::format("{}@{}:{}", file, a, b);
    }
    return out;
  };
  const std::vector<ident::MotionLog> zb = windows("ZB_pd_1x.csv", {{0.1026, 3.6894}});
  const std::vector<ident::MotionLog> bf =
      windows("BF_pd_5x.csv", {{0.2455, 2.0687}, {4.7258, 6.5459}, {9.3779, 11.1117}});
  std::vector<ident::MotionLog> all = zb;
  all.insert(all.end(), bf.begin(), bf.end());

  const model::Parameters urdf = model::LoadModel("acromonk").parameters;
  ident::IdentifyOptions o;
  o.fit = kFit;
  o.input = ident::InputUnit::kNewtonMetre;
  o.window = 0.15;

  // All four windows: the model scripts/identify-acromonk ships.
  const ident::IdentifyResult r = ident::Identify(all, urdf, o);
  RequireFit(r, "AcroMonk, all windows");
  nb.Words("acromonk_status", ident::IdentifyStatusName(r.status));
  std::vector<std::vector<std::string>> rows;
  for (const ident::FittedParameter& p : r.table)
    rows.push_back({p.name + " (" + Unit(p.name) + ")", G4(p.base), G4(p.value), p.determined ? G4(p.sigma) : "–",
                    p.determined ? "yes" : "no"});
  nb.Table("acromonk_parameters", {"parameter", "URDF", "identified", "σ", "determined"}, rows);
  std::vector<std::vector<std::string>> undetermined;
  for (const std::string& u : r.undetermined) undetermined.push_back({u});
  if (undetermined.empty()) undetermined.push_back({"none: every fitted parameter is determined"});
  nb.Table("acromonk_undetermined", {"what the four windows do not determine"}, undetermined);

  const ident::FittedParameter &m2 = Row(r, "m2"), &lc2 = Row(r, "lc2");
  nb.Number("m2_urdf", m2.base, "kg", 3);
  nb.Number("m2_id", m2.value, "kg", 3);
  nb.Number("m2_sigma", m2.sigma, "kg", 3);
  nb.Number("lc2_urdf", lc2.base, "m", 3);
  nb.Number("lc2_id", lc2.value, "m", 3);
  nb.Number("lc2_sigma", lc2.sigma, "m", 3);
  nb.Number("moment_urdf", urdf.m2 * urdf.lc2, "kg·m", 4);
  nb.Number("moment_id", r.parameters.m2 * r.parameters.lc2, "kg·m", 4);
  const double moment_ratio = nb.Number("moment_ratio", r.parameters.m2 * r.parameters.lc2 / (urdf.m2 * urdf.lc2), "", 2);
  nb.Words("moment_verdict", moment_ratio > 1.0 ? "larger" : "smaller");
  int n_undetermined = 0;
  for (const ident::FittedParameter& p : r.table) n_undetermined += p.determined ? 0 : 1;
  nb.Number("n_undetermined", n_undetermined, "", 0);
  nb.Number("n_fitted", static_cast<double>(r.table.size()), "", 0);

  // Cross-validation: one recording's fit on the other's windows.
  const ident::IdentifyResult on_zb = ident::Identify(zb, urdf, o);
  RequireFit(on_zb, "AcroMonk, ZB_pd_1x.csv");
  const ident::IdentifyResult on_bf = ident::Identify(bf, urdf, o);
  RequireFit(on_bf, "AcroMonk, BF_pd_5x.csv");
  struct Case {
    std::string name;
    Pooled urdf, identified;
  };
  const std::vector<Case> cases = {
      {"all four windows, in the fit", Pool(r.base_errors), Pool(r.fit_errors)},
      {"fit on ZB, evaluated on the 3 BF windows", Pool(ident::Evaluate(bf, urdf, o)),
       Pool(ident::Evaluate(bf, on_zb.parameters, o))},
      {"fit on BF, evaluated on ZB", Pool(ident::Evaluate(zb, urdf, o)), Pool(ident::Evaluate(zb, on_bf.parameters, o))},
  };
  std::vector<std::vector<std::string>> cv;
  const char* tags[] = {"all", "zb_to_bf", "bf_to_zb"};
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const auto row = [&](const std::string& model, const Pooled& e) {
      cv.push_back({c.name, model, notebook::Fixed(kDeg * e.theta1, 2), notebook::Fixed(kDeg * e.theta2, 2),
                    notebook::Fixed(e.torque, 3), notebook::Fixed(e.measured, 3), notebook::Fixed(e.joint1, 3)});
    };
    row("URDF", c.urdf);
    row("identified", c.identified);
    const std::string t = tags[i];
    nb.Number("theta1_urdf_" + t, kDeg * c.urdf.theta1, "deg", 2);
    nb.Number("theta1_id_" + t, kDeg * c.identified.theta1, "deg", 2);
    nb.Number("theta2_urdf_" + t, kDeg * c.urdf.theta2, "deg", 2);
    nb.Number("theta2_id_" + t, kDeg * c.identified.theta2, "deg", 2);
    nb.Number("torque_urdf_" + t, c.urdf.torque, "N·m", 3);
    nb.Number("torque_id_" + t, c.identified.torque, "N·m", 3);
    nb.Number("measured_" + t, c.urdf.measured, "N·m", 3);
    nb.Number("joint1_urdf_" + t, c.urdf.joint1, "N·m", 3);
    nb.Number("joint1_id_" + t, c.identified.joint1, "N·m", 3);
  }
  nb.Table("acromonk_cross_validation",
           {"windows", "model", "θ1 RMS (deg)", "θ2 RMS (deg)", "elbow torque residual RMS (N·m)",
            "elbow torque RMS (N·m)", "joint-1 residual RMS (N·m)"},
           cv);
  nb.Number("zb_m2", on_zb.parameters.m2, "kg", 3);
  nb.Number("zb_lc2", on_zb.parameters.lc2, "m", 3);
  nb.Number("bf_m2", on_bf.parameters.m2, "kg", 3);
  nb.Number("bf_lc2", on_bf.parameters.lc2, "m", 3);
  const auto better = [](double urdf_value, double id_value) {
    if (id_value < 0.9 * urdf_value) return std::string("better than");
    if (id_value > 1.1 * urdf_value) return std::string("worse than");
    return std::string("about as good as");
  };
  nb.Words("zb_to_bf_theta2", better(cases[1].urdf.theta2, cases[1].identified.theta2));
  nb.Words("bf_to_zb_theta2", better(cases[2].urdf.theta2, cases[2].identified.theta2));
  nb.Words("zb_to_bf_torque", better(cases[1].urdf.torque, cases[1].identified.torque));
  nb.Words("bf_to_zb_torque", better(cases[2].urdf.torque, cases[2].identified.torque));
  const double joint1_share = nb.Number("joint1_share", cases[0].identified.joint1 / cases[0].urdf.joint1, "", 2);
  nb.Words("joint1_verdict", joint1_share > 1.1   ? "the identified model makes it larger, not smaller"
                            : joint1_share > 0.9 ? "the identification hardly changes it"
                                                 : "the identification reduces it, but it stays large");
  nb.Words("all_torque", better(cases[0].urdf.torque, cases[0].identified.torque));
  nb.Words("all_theta1", better(cases[0].urdf.theta1, cases[0].identified.theta1));
  nb.Words("all_theta2", better(cases[0].urdf.theta2, cases[0].identified.theta2));
  nb.Words("all_torque_note", cases[0].identified.torque > 1.1 * cases[0].urdf.torque
                                  ? ": the output-error stage fits the angles, not the torque equation"
                                  : "");
  nb.Number("zb_moment", on_zb.parameters.m2 * on_zb.parameters.lc2, "kg·m", 4);
  nb.Number("bf_moment", on_bf.parameters.m2 * on_bf.parameters.lc2, "kg·m", 4);
  nb.Number("I2_urdf", urdf.I2, "kg·m²", 5);
  nb.Number("I2_id", r.parameters.I2, "kg·m²", 5);

  // Fig. 4 for AcroMonk: a BF swing the ZB fit never saw, log against both models.
  const ident::MotionLog& shown = bf[1];
  nb.Words("figure_window", shown.path);
  const std::vector<ident::ComparisonSample> a = ident::Compare(shown, urdf, o);
  const std::vector<ident::ComparisonSample> b = ident::Compare(shown, on_zb.parameters, o);
  if (a.size() != b.size() || a.empty()) throw std::runtime_error("the comparisons are not sampled alike");
  io::Table table;
  table.columns = {"t", "theta1_log", "theta2_log", "theta1_urdf", "theta2_urdf", "theta1_id", "theta2_id", "input"};
  for (std::size_t k = 0; k < a.size(); ++k)
    table.rows.push_back({a[k].t, kDeg * a[k].theta1_log, kDeg * a[k].theta2_log, kDeg * a[k].theta1_model,
                          kDeg * a[k].theta2_model, kDeg * b[k].theta1_model, kDeg * b[k].theta2_model, a[k].input});
  std::string plot = "@TERMINAL@\nset output '@OUTPUT@'\n" + nb.Data("response", table);
  std::string title;  // gnuplot's enhanced text reads _ as a subscript and @ as an overprint
  for (const char c : shown.path) title += (c == '_' || c == '@' ? "\\" : "") + std::string(1, c);
  plot += "set multiplot layout 3,1 title 'AcroMonk, " + title +
          " (not in the fit): simulated from the log state every 0.15 s' margins 0.09,0.98,0.07,0.88 spacing 0.05,0.06\n"
          "set grid lc rgb '#dddddd'\nset key at screen 0.5, screen 0.925 center horizontal maxrows 1\n"
          "set format x ''\n";
  plot += "set ylabel 'θ1 (deg)'\nplot $response using 1:2 with lines lw 2.5 lc rgb 'black' title 'log', "
          "$response using 1:4 with lines lw 1.3 dt 2 lc rgb '#1f77b4' title 'URDF model', "
          "$response using 1:6 with lines lw 1.3 lc rgb '#d62728' title 'identified on ZB\\_pd\\_1x'\n";
  plot += "set ylabel 'θ2 (deg)'\nplot $response using 1:3 with lines lw 2.5 lc rgb 'black' notitle, "
          "$response using 1:5 with lines lw 1.3 dt 2 lc rgb '#1f77b4' notitle, "
          "$response using 1:7 with lines lw 1.3 lc rgb '#d62728' notitle\n";
  plot += "set format x '%g'\nset xlabel 't (s)'\nset ylabel 'elbow torque (N·m)'\n"
          "plot $response using 1:8 with lines lw 1.5 lc rgb '#555555' notitle\n";
  plot += "unset multiplot\n";
  nb.GnuplotFigure("response",
                   "AcroMonk's logged joint angles on a BF_pd_5x.csv swing against the URDF model and the model "
                   "identified on ZB_pd_1x.csv, each simulated window by window (0.15 s) from the log's state under "
                   "the logged elbow torque (bottom).",
                   plot, 1000, 760);

  return "The recordings were found: the fit on all four windows ends {{acromonk_status}}.\n\n"
         "{{table:acromonk_parameters}}\n\n"
         "Of the {{n_fitted}} fitted parameters {{n_undetermined}} are not determined by these swings (more than "
         "1 % of each lies in directions the data does not fix; the fit holds those directions at the URDF's "
         "values). What the logs leave open:\n\n{{table:acromonk_undetermined}}\n\n"
         "A parameter marked not determined can still move: the fit holds only the undetermined directions, and "
         "I2 also takes part in determined ones, so it goes from {{I2_urdf}} to {{I2_id}}; its value in the table "
         "follows from the others and is not a measurement of I2. "
         "What the swings do determine is link 2's gravity: m2 = {{m2_id}} ± {{m2_sigma}} against the URDF's "
         "{{m2_urdf}}, lc2 = {{lc2_id}} ± {{lc2_sigma}} against {{lc2_urdf}}. The two move together (a lighter "
         "link with its mass farther out), and their product m2·lc2, the elbow's gravity moment divided by g, is "
         "{{moment_id}} against the URDF's {{moment_urdf}}: {{moment_ratio}} times it, {{moment_verdict}}. The "
         "product is what the recordings pin down; the split between m2 and lc2 much less: fitted on ZB alone "
         "they are {{zb_m2}} and {{zb_lc2}} (product {{zb_moment}}), on BF alone {{bf_m2}} and {{bf_lc2}} "
         "(product {{bf_moment}}). Fitted on one recording and run on the other (θ RMS in degrees, residuals in "
         "N·m; the first two rows are the fit on all four windows, judged on its own data):\n\n"
         "{{table:acromonk_cross_validation}}\n\n"
         "On all four windows the identified model is {{all_theta2}} the URDF in θ2 ({{theta2_id_all}} against "
         "{{theta2_urdf_all}}) and {{all_theta1}} it in θ1 ({{theta1_id_all}} against {{theta1_urdf_all}}); its "
         "elbow torque residual is {{all_torque}} the URDF's ({{torque_id_all}} against {{torque_urdf_all}})"
         "{{all_torque_note}}. Fitted on ZB, the model is {{zb_to_bf_theta2}} the URDF on the BF "
         "swings in θ2 ({{theta2_id_zb_to_bf}} against {{theta2_urdf_zb_to_bf}}) and {{zb_to_bf_torque}} it in "
         "the elbow torque residual ({{torque_id_zb_to_bf}} against {{torque_urdf_zb_to_bf}}, of a torque of "
         "{{measured_zb_to_bf}} RMS). Fitted on BF, it is {{bf_to_zb_theta2}} "
         "the URDF on ZB in θ2 ({{theta2_id_bf_to_zb}} against {{theta2_urdf_bf_to_zb}}) and {{bf_to_zb_torque}} "
         "it in the torque residual ({{torque_id_bf_to_zb}} against {{torque_urdf_bf_to_zb}}). The joint-1 "
         "equation, which a passive shoulder should satisfy with zero torque, leaves {{joint1_id_all}} RMS with "
         "the identified model against {{joint1_urdf_all}} with the URDF: {{joint1_verdict}} "
         "(a ratio of {{joint1_share}}). The shoulder angle comes from an IMU, which drifts (the column map "
         "puts it at about ±0.05 rad), so joint 1's equation and θ1's "
         "error say as much about that estimate as about the model; the elbow's encoder and torque are the "
         "motor's own. The figure, in the manner of the paper's Fig. 4, is the swing {{figure_window}}, which "
         "the ZB fit never saw:\n\n{{figure:response}}";
}


void Synthetic(notebook::Notebook& nb) {
  const model::Parameters table1 = model::LoadModel("table1").parameters;
  model::Parameters truth = table1;
  truth.m2 *= 1.08;
  truth.lc2 *= 0.95;
  truth.c2 = 0.62;
  truth.d1 = 0.03;
  nb.Number("truth_c2", truth.c2, "N·m", 2);
  nb.Number("truth_d1", truth.d1, "N·m·s/rad", 2);
  const double duration = nb.Number("synthetic_duration", nb.fast() ? 4.0 : 8.0, "s", 0);
  const double noise = 2e-4;
  nb.Number("angle_noise", 1000.0 * noise, "mrad", 1);
  const std::vector<ident::MotionLog> logs = {ident::SyntheticSwingLog(truth, duration, noise, 1)};
  ident::IdentifyOptions o;
  o.fit = kFit;
  const ident::IdentifyResult r = ident::Identify(logs, table1, o);
  RequireFit(r, "synthetic");
  std::vector<std::vector<std::string>> rows;
  double largest_z = 0.0;
  int undetermined = 0;
  for (const ident::FittedParameter& p : r.table) {
    const double t = Value(truth, p.name);
    const double z = (p.value - t) / p.sigma;
    if (p.determined) {
      largest_z = std::max(largest_z, std::abs(z));
    } else {
      ++undetermined;
    }
    rows.push_back({p.name + " (" + Unit(p.name) + ")", G4(p.base), G4(t), G4(p.value), p.determined ? G4(p.sigma) : "–",
                    p.determined ? fmt::format("{:+.2f}", z) : "not determined"});
  }
  nb.Table("synthetic", {"parameter", "Table 1 (base)", "truth", "identified", "σ", "z"}, rows);
  nb.Number("largest_z", largest_z, "", 2);
  std::string verdict = fmt::format("The fit ends {}; ", ident::IdentifyStatusName(r.status));
  verdict += undetermined == 0 ? "every parameter is determined" : fmt::format("{} parameters are not determined", undetermined);
  verdict += fmt::format(", and the largest |z| is {:.2f}: ", largest_z);
  verdict += largest_z <= 3.0 ? "every estimate lies within 3 σ of the truth, so the σ are credible here."
                              : "an estimate lies more than 3 σ from the truth, so the σ understate the error here.";
  nb.Words("synthetic_verdict", verdict);
  if (r.fit_errors.size() != 1 || r.base_errors.size() != 1) throw std::runtime_error("the synthetic fit reported no errors");
  nb.Number("synthetic_base_theta2", kDeg * r.base_errors[0].theta2_rms, "deg", 3);
  nb.Number("synthetic_fit_theta2", kDeg * r.fit_errors[0].theta2_rms, "deg", 3);
}

}  // namespace

int main(int argc, char** argv) {
  return notebook::Main(argc, argv, [](const notebook::Options& options) {
    notebook::Notebook nb("identification", options);
    const auto start = std::chrono::steady_clock::now();
    const std::string data = BRACHIO_SOURCE_DIR "/../shared/data/acromonk";
    if (std::filesystem::exists(data + "/ZB_pd_1x.csv") && std::filesystem::exists(data + "/BF_pd_5x.csv")) {
      nb.Words("acromonk", AcroMonk(nb, data));
    } else {
      nb.Words("acromonk",
               "The recordings are not on this machine (../shared/data/acromonk/ZB_pd_1x.csv and BF_pd_5x.csv, "
               "beside the repository), so this part was skipped: no AcroMonk parameters, cross-validation or "
               "figure in this report.");
    }
    Synthetic(nb);
    nb.Words("computing", fmt::format("The notebook took {:.1f} s of computing.",
                                      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
    nb.Finish();
  });
}
