//! ## Beyond the paper: a model identified from what the robot did (`brachio identify`)
//!
//! The paper fits Table 1 by hand, matching simulated responses to measured ones (Fig. 4).
//! `brachio identify` (`include/brachio/ident/identify.h`) makes that fit a computation: first
//! inverse dynamics, the smoothed log's equations of motion solved for the parameters by least
//! squares; then output error, the hybrid simulator replaying the logged input over short windows,
//! each from the log's own state at its start, and Levenberg–Marquardt moving the parameters until
//! the simulated angles match the logged ones. It reports a standard deviation σ for every fitted
//! parameter, names the combinations the data does not determine instead of returning numbers
//! for them (those stay at the base model's values), flags a parameter that ends on a physical
//! bound (the status is then "at bound", not "converged"), and says for each added term of a real
//! robot (the drive's armature, a centre of mass off its link's axis, ...) whether data the fit
//! did not use supports it.
//!
//! ### AcroMonk, a real brachiator
//!
//! AcroMonk (DFKI's underactuated lab) has a passive shoulder at the holding hook and a
//! torque-controlled elbow; its recordings are in `../shared/data/acromonk/` (BSD 3-Clause, the
//! lab's `LICENSE` beside them). The input is the elbow motor's measured torque (`--input torque`,
//! so K = 1 and is not fitted); the shoulder angle is estimated from an IMU, not measured by an
//! encoder. The fit is the one `scripts/identify-acromonk` runs: the column map
//! `problems/acromonk-columns.yaml`, the base model `acromonk` (the lab's URDF,
//! `problems/models/acromonk.yaml`), the free swings of both recordings ({{acromonk_windows}}),
//! `--fit {{acromonk_fit}}` and output-error windows of 0.15 s (the elbow is under the driver's
//! stiff PD loop, so its torque replayed open loop drifts within a few tenths of a second; short
//! windows keep the error about the model). The URDF's masses and centres of mass are kept (weighed
//! and measured parts); the inertias, the friction, the drive's armature Ia and link 2's centre of
//! mass off its axis e2 are fitted. The column map marks the BF swings that hang from hook_2
//! (`windows: [... arm: B ...]`); those are modelled as the same robot held by its other arm
//! (`model::Flipped` of the fitted parameters), so every swing constrains the one robot.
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
//! on a bench), so `{{synthetic_fit}}` are fitted on the base `table1`. z is the
//! estimate's error in units of its σ:
//!
//! {{table:synthetic}}
//!
//! {{synthetic_verdict}} Table 1 reproduces this log with a θ2 error of {{synthetic_base_theta2}}
//! (window by window, 0.5 s windows); the identified model with {{synthetic_fit_theta2}}.
//! {{computing}}

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "brachio/common/quantity.h"
#include "brachio/ident/identify.h"
#include "brachio/ident/motion_log.h"
#include "brachio/model/model_io.h"
#include "notebook.h"

using namespace brachio;

namespace {

constexpr double kDeg = 180.0 / M_PI;
// What scripts/identify-acromonk fits: the URDF's masses and centres of mass kept.
const std::vector<std::string> kAcroMonkFit = {"I1", "I2", "d1", "d2", "c1", "c2", "Ia", "e2"};
// The synthetic known answer: eq. (7)'s parameters of link 2's gravity, the inertias, the friction.
const std::vector<std::string> kSyntheticFit = {"m2", "lc2", "I1", "I2", "d1", "d2", "c1", "c2"};

const model::ParameterField& Field(const std::string& name) {
  for (const model::ParameterField& f : model::ParameterFields())
    if (name == f.name) return f;
  throw std::logic_error("no parameter " + name);
}
std::string Unit(const std::string& name) { return std::string(UnitName(Field(name).unit)); }
double Value(const model::Parameters& p, const std::string& name) { return p.*Field(name).member; }

std::string G4(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "–"; }

const ident::FittedParameter& Row(const ident::IdentifyResult& r, const std::string& name) {
  for (const ident::FittedParameter& p : r.table)
    if (p.name == name) return p;
  throw std::runtime_error("the fit reported no " + name);
}

// The arm holding the bar over a window (0: A, 1: B); a window never spans both.
int ArmOf(const ident::MotionLog& log) { return ident::SegmentArm(log, log.segments.front().first); }
const char* ArmName(int arm) { return arm == 1 ? "B" : "A"; }

// Several logs' errors pooled by their sample counts (RMS of all their samples together), over
// the logs held by `arm` (-1: every log). `logs` are the logs the errors are of, in their order.
struct Pooled {
  double theta1 = 0, theta2 = 0, torque = 0, measured = 0, joint1 = 0;
  std::size_t logs = 0;
};
Pooled Pool(const std::vector<ident::FitErrors>& errors, const std::vector<ident::MotionLog>& logs, int arm = -1) {
  if (errors.size() != logs.size()) throw std::runtime_error("the errors are not one per log");
  Pooled s;
  double n = 0;
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (arm >= 0 && ArmOf(logs[i]) != arm) continue;
    const ident::FitErrors& e = errors[i];
    const double w = static_cast<double>(e.samples);
    n += w;
    ++s.logs;
    s.theta1 += w * e.theta1_rms * e.theta1_rms;
    s.theta2 += w * e.theta2_rms * e.theta2_rms;
    s.torque += w * e.torque_rms * e.torque_rms;
    s.measured += w * e.torque_rms_measured * e.torque_rms_measured;
    s.joint1 += w * e.joint1_rms * e.joint1_rms;
  }
  if (n <= 0) return s;
  for (double* v : {&s.theta1, &s.theta2, &s.torque, &s.measured, &s.joint1}) *v = std::sqrt(*v / n);
  return s;
}

void RequireFit(const ident::IdentifyResult& r, const std::string& what) {
  if (r.status == ident::IdentifyStatus::kNoInformation || r.status == ident::IdentifyStatus::kNumericalFailure)
    throw std::runtime_error(what + ": " + ident::IdentifyStatusName(r.status) + ": " + r.message);
}

std::string Joined(const std::vector<std::string>& items, const std::string& separator) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : separator) + s;
  return out;
}

// A log's windows as `brachio identify LOG@T0:T1,...` reads them: each keeps the arm the column
// map's `windows` give it, and is modelled as the base model models that pivot.
std::vector<ident::MotionLog> Windows(const std::string& data, const std::string& file, const ident::ColumnMap& map,
                                      bool base_has_pivot_b, const std::vector<std::pair<double, double>>& spans) {
  const ident::MotionLog log = ident::ReadMotionLog(data + "/" + file, &map);
  std::vector<ident::MotionLog> out;
  for (const auto& [a, b] : spans) {
    const std::string field = fmt::format("window {}:{}", a, b);
    ident::MotionLog w = ident::Window(log, a, b, field, field);
    w.path = fmt::format("{}@{}:{}", file, a, b);
    ident::FollowBaseModelsArms(w, base_has_pivot_b);
    out.push_back(std::move(w));
  }
  return out;
}

std::string Comparison(double urdf_value, double id_value) {
  if (id_value < 0.9 * urdf_value) return "better than";
  if (id_value > 1.1 * urdf_value) return "worse than";
  return "about as good as";
}

// The fitted parameters, what the logs leave open, and the bounds reached.
void ParameterTables(notebook::Notebook& nb, const ident::IdentifyResult& r) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> bounds;
  int n_undetermined = 0;
  for (const ident::FittedParameter& p : r.table) {
    const std::string flag = p.bound.empty() ? "" : (p.on_bound ? "at bound" : "implausible");
    rows.push_back({p.name + " (" + Unit(p.name) + ")", G4(p.base), G4(p.value), p.determined ? G4(p.sigma) : "–",
                    p.determined ? "yes" : "no", flag});
    if (!p.bound.empty()) bounds.push_back(p.bound);
    n_undetermined += p.determined ? 0 : 1;
  }
  nb.Table("acromonk_parameters", {"parameter", "URDF", "identified", "σ", "determined", "bound"}, rows);
  std::vector<std::vector<std::string>> undetermined;
  for (const std::string& u : r.undetermined) undetermined.push_back({u});
  if (undetermined.empty()) undetermined.push_back({"none: every fitted parameter is determined"});
  nb.Table("acromonk_undetermined", {"what the windows do not determine"}, undetermined);
  nb.Number("n_undetermined", n_undetermined, "", 0);
  nb.Number("n_fitted", static_cast<double>(r.table.size()), "", 0);
  nb.Words("acromonk_bounds", bounds.empty() ? "No fitted parameter ends on a physical bound."
                                             : "On or past a physical bound: " + Joined(bounds, "; ") + ".");
}

// Whether held-out windows support each added term (the report `brachio identify` prints).
void TermSupport(notebook::Notebook& nb, const std::vector<ident::MotionLog>& all, const model::Parameters& urdf,
                 const ident::IdentifyOptions& o, const ident::IdentifyResult& r) {
  const ident::TermSupportReport support = ident::AssessAddedTerms(all, {}, urdf, o, r);
  if (support.terms.empty()) throw std::runtime_error("the fit assessed no added term");
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> supported, unsupported;
  for (const ident::TermSupport& t : support.terms) {
    rows.push_back({t.term, G4(kDeg * t.theta2_with), G4(kDeg * t.theta2_without), G4(t.torque_with),
                    G4(t.torque_without), t.supported ? "yes" : "no"});
    (t.supported ? supported : unsupported).push_back(t.term);
  }
  nb.Table("acromonk_support",
           {"added term", "held-out θ2 RMS with it (deg)", "without it (deg)", "held-out elbow torque residual with it (N·m)",
            "without it (N·m)", "supported"},
           rows);
  nb.Words("support_held_out", support.held_out);
  std::string verdict;
  if (!supported.empty()) verdict += "The held-out windows support " + Joined(supported, " and ") + ".";
  if (!unsupported.empty())
    verdict += (verdict.empty() ? "" : " ") + std::string("They do not support ") + Joined(unsupported, " and ") +
               ": with it a held-out error is higher, or neither is lower by 1 %.";
  nb.Words("support_verdict", verdict);
}

// One fit judged on windows: the URDF's errors and the identified model's, on the same logs.
struct Case {
  std::string name, tag;
  std::vector<ident::MotionLog> logs;
  std::vector<ident::FitErrors> urdf, identified;
  bool held_out;
};

// The cross-validation table per arm; returns the sentences comparing the held-out cases with the URDF.
std::string CrossValidation(notebook::Notebook& nb, const std::vector<Case>& cases) {
  std::vector<std::vector<std::string>> cv;
  std::vector<std::string> sentences, met, missed;
  for (const Case& c : cases) {
    for (const int arm : {0, 1}) {
      const Pooled u = Pool(c.urdf, c.logs, arm), id = Pool(c.identified, c.logs, arm);
      if (u.logs == 0) continue;
      const auto row = [&](const std::string& model, const Pooled& e) {
        cv.push_back({c.name, fmt::format("{} ({})", ArmName(arm), e.logs), model, notebook::Fixed(kDeg * e.theta1, 2),
                      notebook::Fixed(kDeg * e.theta2, 2), notebook::Fixed(e.torque, 3), notebook::Fixed(e.measured, 3),
                      notebook::Fixed(e.joint1, 3)});
      };
      row("URDF", u);
      row("identified", id);
      const std::string t = c.tag + "_" + ArmName(arm);
      nb.Number("theta2_urdf_" + t, kDeg * u.theta2, "deg", 2);
      nb.Number("theta2_id_" + t, kDeg * id.theta2, "deg", 2);
      nb.Number("torque_urdf_" + t, u.torque, "N·m", 3);
      nb.Number("torque_id_" + t, id.torque, "N·m", 3);
      nb.Number("measured_" + t, u.measured, "N·m", 3);
      if (!c.held_out) continue;
      sentences.push_back(fmt::format(
          "{}, arm {}'s swings: {} the URDF in θ2 ({{{{theta2_id_{}}}}} against {{{{theta2_urdf_{}}}}}) and {} it in the "
          "elbow torque residual ({{{{torque_id_{}}}}} against {{{{torque_urdf_{}}}}}, of a torque of "
          "{{{{measured_{}}}}} RMS).",
          c.name, ArmName(arm), Comparison(u.theta2, id.theta2), t, t, Comparison(u.torque, id.torque), t, t, t));
      (id.theta2 < u.theta2 && id.torque < u.torque ? met : missed).push_back(c.name + ", arm " + ArmName(arm));
    }
  }
  nb.Table("acromonk_cross_validation",
           {"windows", "arm (windows)", "model", "θ1 RMS (deg)", "θ2 RMS (deg)", "elbow torque residual RMS (N·m)",
            "elbow torque RMS (N·m)", "joint-1 residual RMS (N·m)"},
           cv);
  std::string goal = missed.empty()
                         ? "Held out, the identified model has both a lower θ2 error and a lower elbow-torque residual "
                           "than the URDF in every case and on both arms' swings (" + Joined(met, "; ") + ")."
                         : "Held out, the identified model does not beat the URDF in both θ2 and the elbow-torque "
                           "residual in every case: it does not in " + Joined(missed, "; ") +
                               (met.empty() ? "." : "; it does in " + Joined(met, "; ") + ".");
  return Joined(sentences, " ") + "\n\n" + goal;
}

// Fig. 4 for AcroMonk: a swing the ZB fit never saw, log against both models.
void ResponseFigure(notebook::Notebook& nb, const ident::MotionLog& shown, const model::Parameters& urdf,
                    const model::Parameters& on_zb, const ident::IdentifyOptions& o) {
  nb.Words("figure_window", shown.path);
  nb.Words("figure_arm", ArmName(ArmOf(shown)));
  const std::vector<ident::ComparisonSample> a = ident::Compare(shown, urdf, o);
  const std::vector<ident::ComparisonSample> b = ident::Compare(shown, on_zb, o);
  if (a.size() != b.size() || a.empty()) throw std::runtime_error("the comparisons are not sampled alike");
  io::Table table;
  table.columns = {"t", "theta1_log", "theta2_log", "theta1_urdf", "theta2_urdf", "theta1_id", "theta2_id", "input"};
  for (std::size_t k = 0; k < a.size(); ++k)
    table.rows.push_back({a[k].t, kDeg * a[k].theta1_log, kDeg * a[k].theta2_log, kDeg * a[k].theta1_model,
                          kDeg * a[k].theta2_model, kDeg * b[k].theta1_model, kDeg * b[k].theta2_model, a[k].input});
  std::string plot = "@TERMINAL@\nset output '@OUTPUT@'\n" + nb.Data("response", table);
  std::string title;  // gnuplot's enhanced text reads _ as a subscript and @ as an overprint
  for (const char c : shown.path) title += (c == '_' || c == '@' ? "\\" : "") + std::string(1, c);
  plot += "set multiplot layout 3,1 title 'AcroMonk, " + title + ", arm " + ArmName(ArmOf(shown)) +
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
                   "AcroMonk's logged joint angles on a BF_pd_5x.csv swing held by arm " + std::string(ArmName(ArmOf(shown))) +
                       " against the URDF model and the model identified on ZB_pd_1x.csv, each simulated window by "
                       "window (0.15 s) from the log's state under the logged elbow torque (bottom).",
                   plot, 1000, 760);
}

// Whether the fit is the model shipped as problems/models/acromonk-identified.yaml (which
// scripts/identify-acromonk writes): the largest relative difference of a fitted parameter.
void ShippedModel(notebook::Notebook& nb, const ident::IdentifyResult& r) {
  const model::Parameters shipped = model::LoadModel(BRACHIO_SOURCE_DIR "/problems/models/acromonk-identified.yaml").parameters;
  double largest = 0.0;
  for (const ident::FittedParameter& p : r.table) {
    const double s = Value(shipped, p.name);
    largest = std::max(largest, std::abs(p.value - s) / std::max(std::abs(s), 1e-12));
  }
  nb.Number("shipped_difference", 100.0 * largest, "%", 4);
  nb.Words("shipped_verdict", largest <= 1e-6 ? "is the model shipped as problems/models/acromonk-identified.yaml"
                                              : "differs from the model shipped as problems/models/acromonk-identified.yaml");
}

// The AcroMonk part; returns the text for {{acromonk}} (plain text with placeholders).
std::string AcroMonk(notebook::Notebook& nb, const std::string& data) {
  const ident::ColumnMap map = ident::ReadColumnMap(BRACHIO_SOURCE_DIR "/problems/acromonk-columns.yaml");
  const model::RobotModel base = model::LoadModel("acromonk");
  const bool pivot_b = base.pivot_b.has_value();
  // The windows of scripts/identify-acromonk.
  const std::vector<ident::MotionLog> zb = Windows(data, "ZB_pd_1x.csv", map, pivot_b, {{0.1025, 3.6895}});
  const std::vector<ident::MotionLog> bf = Windows(
      data, "BF_pd_5x.csv", map, pivot_b,
      {{0.2455, 2.0688}, {2.4295, 4.3086}, {4.7257, 6.5460}, {7.1246, 8.8138}, {9.3778, 11.1118}});
  std::vector<ident::MotionLog> all = zb;
  all.insert(all.end(), bf.begin(), bf.end());
  std::vector<std::string> names;
  int arm_b = 0;
  for (const ident::MotionLog& w : all) {
    names.push_back(fmt::format("{} (arm {})", w.path, ArmName(ArmOf(w))));
    arm_b += ArmOf(w);
  }
  if (arm_b == 0) throw std::runtime_error("the column map marks no window as held by arm B");
  nb.Words("acromonk_windows", Joined(names, ", "));
  nb.Words("acromonk_fit", Joined(kAcroMonkFit, ","));
  nb.Number("n_windows", static_cast<double>(all.size()), "", 0);
  nb.Number("n_arm_b", arm_b, "", 0);

  const model::Parameters& urdf = base.parameters;
  ident::IdentifyOptions o;
  o.fit = kAcroMonkFit;
  o.input = ident::InputUnit::kNewtonMetre;
  o.window = 0.15;

  // Every window: the model scripts/identify-acromonk ships.
  const ident::IdentifyResult r = ident::Identify(all, urdf, o);
  RequireFit(r, "AcroMonk, all windows");
  nb.Words("acromonk_status", ident::IdentifyStatusName(r.status));
  ParameterTables(nb, r);
  const ident::FittedParameter &ia = Row(r, "Ia"), &e2 = Row(r, "e2");
  nb.Number("Ia_id", ia.value, "kg·m²", 5);
  nb.Number("e2_id", 1000.0 * e2.value, "mm", 1);
  nb.Number("I2_urdf", urdf.I2, "kg·m²", 5);
  nb.Number("I2_id", r.parameters.I2, "kg·m²", 5);
  nb.Number("Ia_share", ia.value / r.parameters.I2, "", 2);
  TermSupport(nb, all, urdf, o, r);
  ShippedModel(nb, r);

  // Cross-validation: one recording's fit on the other's windows.
  const ident::IdentifyResult on_zb = ident::Identify(zb, urdf, o);
  RequireFit(on_zb, "AcroMonk, ZB_pd_1x.csv");
  const ident::IdentifyResult on_bf = ident::Identify(bf, urdf, o);
  RequireFit(on_bf, "AcroMonk, BF_pd_5x.csv");
  nb.Words("zb_status", ident::IdentifyStatusName(on_zb.status));
  nb.Words("bf_status", ident::IdentifyStatusName(on_bf.status));
  const std::vector<Case> cases = {
      {"Every window, in the fit", "all", all, r.base_errors, r.fit_errors, false},
      {"Fitted on ZB, evaluated on BF", "zb_to_bf", bf, ident::Evaluate(bf, urdf, o), ident::Evaluate(bf, on_zb.parameters, o),
       true},
      {"Fitted on BF, evaluated on ZB", "bf_to_zb", zb, ident::Evaluate(zb, urdf, o), ident::Evaluate(zb, on_bf.parameters, o),
       true},
  };
  const std::string cross_validation = CrossValidation(nb, cases);
  const Pooled joint1_urdf = Pool(r.base_errors, all), joint1_id = Pool(r.fit_errors, all);
  nb.Number("joint1_urdf_all", joint1_urdf.joint1, "N·m", 3);
  nb.Number("joint1_id_all", joint1_id.joint1, "N·m", 3);
  const double joint1_share = nb.Number("joint1_share", joint1_id.joint1 / joint1_urdf.joint1, "", 2);
  nb.Words("joint1_verdict", joint1_share > 1.1   ? "the identified model makes it larger, not smaller"
                            : joint1_share > 0.9 ? "the identification hardly changes it"
                                                 : "the identification reduces it, but it stays large");

  // The figure: the first swing held by arm B, which the ZB fit never saw.
  const auto shown = std::find_if(bf.begin(), bf.end(), [](const ident::MotionLog& w) { return ArmOf(w) == 1; });
  ResponseFigure(nb, *shown, urdf, on_zb.parameters, o);

  return "The recordings were found: the fit on all {{n_windows}} windows ({{n_arm_b}} of them held by arm B) ends "
         "{{acromonk_status}}; it {{shipped_verdict}} (the largest difference of a fitted parameter is "
         "{{shipped_difference}}).\n\n"
         "{{table:acromonk_parameters}}\n\n"
         "{{acromonk_bounds}} Of the {{n_fitted}} fitted parameters {{n_undetermined}} are not determined by these "
         "swings (more than 1 % of each lies in directions the data does not fix; the fit holds those directions at "
         "the URDF's values, so a parameter marked not determined can still move along the determined ones, and its "
         "value follows from the others rather than being a measurement of it). What the logs leave open:\n\n"
         "{{table:acromonk_undetermined}}\n\n"
         "The drive's armature comes out at Ia = {{Ia_id}} ({{Ia_share}} times the fitted I2 of {{I2_id}}; the URDF "
         "has no rotor and I2 = {{I2_urdf}}), and link 2's centre of mass sits e2 = {{e2_id}} off its axis (the URDF "
         "import reports its offsets in the model's provenance but does not model them). Whether data the fit did "
         "not use supports each added term, judged as brachio identify judges it (held out: {{support_held_out}}; "
         "the fit with the term against the same fit with it held at the URDF's value):\n\n"
         "{{table:acromonk_support}}\n\n{{support_verdict}}\n\n"
         "Fitted on one recording and run on the other, per arm (θ RMS in degrees, residuals in N·m; the first rows "
         "are the fit on every window, judged on its own data; the ZB fit ends {{zb_status}}, the BF fit "
         "{{bf_status}}):\n\n"
         "{{table:acromonk_cross_validation}}\n\n" +
         cross_validation +
         "\n\nThe joint-1 equation, which a passive shoulder should satisfy with zero torque, leaves {{joint1_id_all}} "
         "RMS with the identified model against {{joint1_urdf_all}} with the URDF on every window: {{joint1_verdict}} "
         "(a ratio of {{joint1_share}}). The shoulder angle comes from an IMU, which drifts (the column map puts it "
         "at about ±0.05 rad), so joint 1's equation and θ1's error say as much about that estimate as about the "
         "model; the elbow's encoder and torque are the motor's own. The figure, in the manner of the paper's "
         "Fig. 4, is the swing {{figure_window}}, held by arm {{figure_arm}}, which the ZB fit never saw:\n\n"
         "{{figure:response}}";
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
  nb.Words("synthetic_fit", Joined(kSyntheticFit, ","));
  const double duration = nb.Number("synthetic_duration", nb.fast() ? 4.0 : 8.0, "s", 0);
  const double noise = 2e-4;
  nb.Number("angle_noise", 1000.0 * noise, "mrad", 1);
  const std::vector<ident::MotionLog> logs = {ident::SyntheticSwingLog(truth, duration, noise, 1)};
  ident::IdentifyOptions o;
  o.fit = kSyntheticFit;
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
      // The introduction names the fit's inputs: without the recordings, where they are listed.
      nb.Words("acromonk_windows", "the windows scripts/identify-acromonk lists");
      nb.Words("acromonk_fit", Joined(kAcroMonkFit, ","));
    }
    Synthetic(nb);
    nb.Words("computing", fmt::format("The notebook took {:.1f} s of computing.",
                                      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
    nb.Finish();
  });
}
