// `brachio identify LOG [LOG ...] --model BASE`: the robot's parameters fitted to its own logs
// (include/brachio/ident/identify.h), written as a model file with the fit's provenance.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "brachio/common/exit_status.h"
#include "brachio/common/error.h"
#include "brachio/common/version.h"
#include "brachio/ident/identify.h"
#include "brachio/ident/motion_log.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/csv.h"
#include "brachio/io/plot.h"
#include "brachio/model/model_io.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct IdentifyFlags {
  std::vector<std::string> logs;
  std::string model;
  std::string fit = "m2,lc2,I1,I2,d1,d2,c1,c2,K";
  bool fit_given = false;
  std::string input = "voltage";
  std::string columns;
  double from = -1e300, to = 1e300;
  std::vector<std::string> validate;
  std::string output;
  std::string report;
  bool json = false;
  double smoothing = 0.05;
  double window = 0.5;
  bool no_refine = false;
  std::vector<std::string> priors;  // --prior NAME=VALUE±SIGMA
  std::vector<std::string> fixed;   // --fix NAME[=VALUE]
  std::string priors_file;          // --priors FILE
};

// `text` cut at every comma ("a,,b" gives "a", "", "b").
std::vector<std::string> SplitAtCommas(const std::string& text) {
  std::vector<std::string> parts;
  for (std::size_t pos = 0; pos <= text.size();) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    parts.push_back(text.substr(pos, comma - pos));
    pos = comma + 1;
  }
  return parts;
}

// The unit of fittable parameter `name`; throws InputError(flag, name) for another name.
Unit ParameterUnit(const std::string& name, const char* flag) { return ident::FittableField(name, flag).unit; }

// "NAME=VALUE±SIGMA" (or "+-"), each number in the parameter's unit or with a unit of its
// dimension ("m1=1.0419kg±5g").
ident::Prior ParsePrior(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--prior", Printable(text), "expected NAME=VALUE±SIGMA (or NAME=VALUE+-SIGMA)");
  ident::Prior prior;
  prior.name = text.substr(0, eq);
  const Unit unit = ParameterUnit(prior.name, "--prior");
  const std::string rest = text.substr(eq + 1);
  std::size_t pm = rest.find("\u00b1");
  std::size_t width = 2;  // "±" in UTF-8, as "+-"
  if (pm == std::string::npos) pm = rest.find("+-");
  if (pm == std::string::npos)
    throw InputError("--prior", prior.name, fmt::format("'{}': expected VALUE±SIGMA (or VALUE+-SIGMA)", Printable(rest)));
  prior.value = ParseQuantity(rest.substr(0, pm), unit, "--prior", prior.name, BareNumber::kAllowed);
  prior.sigma = ParseQuantity(rest.substr(pm + width), unit, "--prior", prior.name, BareNumber::kAllowed);
  if (!std::isfinite(prior.value)) throw InputError("--prior", prior.name, "expected a finite value");
  if (!(prior.sigma > 0.0) || !std::isfinite(prior.sigma))
    throw InputError("--prior", prior.name, "expected a standard deviation above 0");
  return prior;
}

// "NAME" (held at the base model's value) or "NAME=VALUE".
ident::FixedParameter ParseFix(const std::string& text) {
  const std::size_t eq = text.find('=');
  ident::FixedParameter fixed;
  fixed.name = text.substr(0, eq);
  const Unit unit = ParameterUnit(fixed.name, "--fix");
  if (eq != std::string::npos) fixed.value = ParseQuantity(text.substr(eq + 1), unit, "--fix", fixed.name, BareNumber::kAllowed);
  if (fixed.value && !std::isfinite(*fixed.value)) throw InputError("--fix", fixed.name, "expected a finite value");
  return fixed;
}

// "FILE" or "FILE@T0:T1,T2:T3": the log and its windows (s).
struct LogSpec {
  std::string path;
  std::vector<std::pair<double, double>> windows;
};

LogSpec ParseLogSpec(const std::string& text, const std::string& flag) {
  LogSpec spec;
  const std::size_t at = text.rfind('@');
  std::error_code ignored;
  if (at == std::string::npos || std::filesystem::exists(text, ignored)) {
    spec.path = text;
    return spec;
  }
  spec.path = text.substr(0, at);
  for (const std::string& item : SplitAtCommas(text.substr(at + 1))) {
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos)
      throw InputError(flag, text, fmt::format("window '{}': expected T0:T1 in seconds", item));
    const std::vector<double> a = ParseQuantityList(item.substr(0, colon), ',', flag, {Unit::kSecond}, "a time in s");
    const std::vector<double> b = ParseQuantityList(item.substr(colon + 1), ',', flag, {Unit::kSecond}, "a time in s");
    if (a.size() != 1 || b.size() != 1) throw InputError(flag, text, fmt::format("window '{}': expected T0:T1 in seconds", item));
    if (!(b[0] > a[0])) throw InputError(flag, text, fmt::format("window '{}': expected T0 < T1", item));
    spec.windows.emplace_back(a[0], b[0]);
  }
  return spec;
}

// The logs named on the command line, windowed.
std::vector<ident::MotionLog> ReadLogs(const std::vector<std::string>& specs, const ident::ColumnMap* map,
                                       double from, double to, const std::string& flag) {
  std::vector<ident::MotionLog> logs;
  for (const std::string& text : specs) {
    const LogSpec spec = ParseLogSpec(text, flag);
    const ident::MotionLog log = ident::ReadMotionLog(spec.path, map);
    if (spec.windows.empty()) {
      logs.push_back(from > -1e299 || to < 1e299 ? ident::Window(log, from, to) : log);
      continue;
    }
    for (const auto& [a, b] : spec.windows) {
      const std::string field = fmt::format("window {}:{}", FormatNumber(a), FormatNumber(b));
      ident::MotionLog w = ident::Window(log, a, b, field, field);
      w.path = fmt::format("{}@{}:{}", spec.path, FormatNumber(a), FormatNumber(b));
      logs.push_back(std::move(w));
    }
  }
  return logs;
}

std::string Number(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : "-"; }

// A parameter's standard deviation, or the word for one the logs do not determine (never "nan").
bool HasSigma(const ident::FittedParameter& p) { return p.determined && std::isfinite(p.sigma); }
std::string SigmaText(const ident::FittedParameter& p) {
  if (p.fixed) return "fixed";
  return HasSigma(p) ? fmt::format("{:.2g}", p.sigma) : "undetermined";
}

// A parameter's flag beside its row: "at bound", "implausible" (outside the physically possible
// inside its bounds), or empty.
std::string LimitFlag(const ident::FittedParameter& p) {
  if (p.bound.empty()) return p.has_prior ? "prior" : "";
  return p.on_bound ? "at bound" : "implausible";
}

// A parameter row as JSON: sigma null and said why when the logs do not determine it.
nlohmann::json ParameterJson(const ident::FittedParameter& p) {
  nlohmann::json j = {{"name", p.name}, {"base", p.base}, {"value", p.value},
                      {"sigma", HasSigma(p) ? nlohmann::json(p.sigma) : nlohmann::json()}, {"determined", HasSigma(p)}};
  if (!HasSigma(p)) {
    j["sigma_reason"] = "undetermined: part of it lies along a direction the logs do not determine (see \"undetermined\"), "
                        "held at the base model's value";
  }
  j["fixed"] = p.fixed;
  j["prior"] = p.has_prior;
  j["at_bound"] = !p.bound.empty() && p.on_bound;
  j["implausible"] = !p.bound.empty() && !p.on_bound;
  if (!p.bound.empty()) j["bound"] = p.bound;
  return j;
}

nlohmann::json ErrorsJson(const std::vector<ident::FitErrors>& errors) {
  nlohmann::json a = nlohmann::json::array();
  for (const ident::FitErrors& e : errors) {
    nlohmann::json j;
    j["log"] = e.log;
    j["samples"] = e.samples;
    const auto put = [&](const char* k, double v) { j[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    put("theta1_rms", e.theta1_rms);
    put("theta2_rms", e.theta2_rms);
    put("elbow_torque_rms", e.torque_rms);
    put("elbow_torque_rms_measured", e.torque_rms_measured);
    put("joint1_torque_rms", e.joint1_rms);
    a.push_back(j);
  }
  return a;
}

void PrintErrors(const char* title, const std::vector<ident::FitErrors>& errors) {
  std::cout << title << "\n";
  for (const ident::FitErrors& e : errors)
    std::cout << fmt::format("  {}: {} samples, angle RMS θ1 {} rad, θ2 {} rad; elbow torque residual RMS {} N*m "
                             "(of {} N*m), joint-1 residual {} N*m\n",
                             Printable(e.log), e.samples, Number(e.theta1_rms), Number(e.theta2_rms),
                             Number(e.torque_rms), Number(e.torque_rms_measured), Number(e.joint1_rms));
}

// The report's parameter table and correlation matrix (parameters.csv, correlation.csv).
void WriteParameterTables(const std::string& dir, const ident::IdentifyResult& r) {
  std::string params = "parameter,base,identified,sigma,determined,limit\n";
  for (const ident::FittedParameter& p : r.table)
    params += fmt::format("{},{},{},{},{},{}\n", p.name, p.base, p.value,
                          HasSigma(p) ? fmt::format("{}", p.sigma) : "undetermined", HasSigma(p) ? 1 : 0, p.bound.empty() ? "" : LimitFlag(p));
  io::WriteFileAtomically(dir + "/parameters.csv", params);
  std::string corr = "parameter";
  for (const ident::FittedParameter& p : r.table) corr += "," + p.name;
  corr += "\n";
  for (Eigen::Index a = 0; a < r.correlation.rows(); ++a) {
    corr += r.table[static_cast<std::size_t>(a)].name;
    for (Eigen::Index b = 0; b < r.correlation.cols(); ++b)
      corr += "," + (std::isfinite(r.correlation(a, b)) ? fmt::format("{:.4f}", r.correlation(a, b)) : std::string());
    corr += "\n";
  }
  io::WriteFileAtomically(dir + "/correlation.csv", corr);
}

// One log beside the identified model, as `stem`.csv (the angles, window by window) and
// `stem`-torque.csv (the inverse-dynamics torques), each with its figure when gnuplot is there.
void WriteComparison(const std::string& stem, const ident::MotionLog& log, const ident::IdentifyResult& r,
                     const ident::IdentifyOptions& options) {
  const std::vector<ident::ComparisonSample> rows = ident::Compare(log, r.parameters, options);
  io::Table t;
  t.columns = {"t", "theta1_log", "theta2_log", "theta1_model", "theta2_model", "input"};
  for (const ident::ComparisonSample& s : rows) t.rows.push_back({s.t, s.theta1_log, s.theta2_log, s.theta1_model, s.theta2_model, s.input});
  io::WriteCsv(stem + ".csv", t);
  if (!io::GnuplotAvailable() || t.rows.size() < 2) return;
  const std::string script = fmt::format(
      "{}\nset output '@OUTPUT@'\nset datafile separator ','\nset key outside top center horizontal\n"
      "set multiplot layout 2,1 title \"{}\"\nset ylabel 'theta1 (rad)'\n"
      "plot '{}.csv' using 1:2 with lines lw 2 lc rgb '#444444' title 'log', '' using 1:4 with lines lw 1.5 lc rgb '#d62728' title 'identified model'\n"
      "set ylabel 'theta2 (rad)'\nset xlabel 't (s)'\n"
      "plot '{}.csv' using 1:3 with lines lw 2 lc rgb '#444444' title 'log', '' using 1:5 with lines lw 1.5 lc rgb '#1f77b4' title 'identified model'\n"
      "unset multiplot\n",
      io::TerminalFor(stem + ".svg", "--report", 1000, 700), Printable(log.path), stem, stem);
  io::RunGnuplot(script, stem + ".svg");
  // The torques: what the log applied and what the model needs for the logged motion.
  io::Table torques;
  torques.columns = {"t", "elbow_torque_log", "elbow_torque_model", "joint1_residual"};
  for (const ident::TorqueSample& s : ident::TorqueComparison(log, r.parameters, options))
    torques.rows.push_back({s.t, s.elbow_log, s.elbow_model, s.joint1_residual});
  io::WriteCsv(stem + "-torque.csv", torques);
  if (torques.rows.size() < 2) return;
  const std::string torque_script = fmt::format(
      "{}\nset output '@OUTPUT@'\nset datafile separator ','\nset key outside top center horizontal\n"
      "set title \"{}: inverse dynamics\"\nset ylabel 'torque (N*m)'\nset xlabel 't (s)'\n"
      "plot '{}-torque.csv' using 1:2 with lines lw 2 lc rgb '#444444' title 'elbow, log', "
      "'' using 1:3 with lines lw 1.5 lc rgb '#d62728' title 'elbow, identified model', "
      "'' using 1:4 with lines lw 1 lc rgb '#2ca02c' title 'joint 1 residual'\n",
      io::TerminalFor(stem + "-torque.svg", "--report", 1000, 450), Printable(log.path), stem);
  io::RunGnuplot(torque_script, stem + "-torque.svg");
}

// The report folder: the parameter table, the correlation matrix, and per log the measured and
// simulated angles (window by window) as CSV and a figure.
void WriteReport(const std::string& dir, const ident::IdentifyResult& r, const std::vector<ident::MotionLog>& logs,
                 const std::vector<ident::MotionLog>& validation, const ident::IdentifyOptions& options) {
  std::filesystem::create_directories(dir);
  WriteParameterTables(dir, r);
  for (std::size_t i = 0; i < logs.size(); ++i) WriteComparison(fmt::format("{}/fit-{}", dir, i + 1), logs[i], r, options);
  for (std::size_t i = 0; i < validation.size(); ++i)
    WriteComparison(fmt::format("{}/validate-{}", dir, i + 1), validation[i], r, options);
}

// Where a prior or a fixed parameter was given, for its error: the priors file and its field
// (the first `from_file` entries), else the flag and the name.
struct Origin {
  std::string file;
  std::size_t from_file = 0;
  std::pair<std::string, std::string> Of(std::size_t i, const char* flag, const char* section, const std::string& name) const {
    if (i < from_file) return {file, std::string(section) + "." + name};
    return {flag, name};
  }
};

// Throws InputError for a prior on a parameter that is not fitted or is fixed, a parameter fixed
// twice or given two priors, or a fixed parameter that is not fitted: what Identify would refuse,
// refused before any log is read.
void RequireFitted(const ident::IdentifyOptions& options, const Origin& priors_from, const Origin& fixed_from) {
  const auto fitted = [&](const std::string& n) { return std::find(options.fit.begin(), options.fit.end(), n) != options.fit.end(); };
  std::vector<std::string> fixed;
  for (std::size_t i = 0; i < options.fixed.size(); ++i) {
    const std::string& name = options.fixed[i].name;
    const auto [source, field] = fixed_from.Of(i, "--fix", "fixed", name);
    if (!fitted(name))
      throw InputError(source, field, fmt::format("is not fitted (--fit {}): only a fitted parameter can be held",
                                                  fmt::join(options.fit, ",")));
    if (std::find(fixed.begin(), fixed.end(), name) != fixed.end()) throw InputError(source, field, "given twice");
    fixed.push_back(name);
  }
  std::vector<std::string> with_prior;
  for (std::size_t i = 0; i < options.priors.size(); ++i) {
    const std::string& name = options.priors[i].name;
    const auto [source, field] = priors_from.Of(i, "--prior", "priors", name);
    if (!fitted(name)) throw InputError(source, field, fmt::format("is not fitted (--fit {})", fmt::join(options.fit, ",")));
    if (std::find(fixed.begin(), fixed.end(), name) != fixed.end())
      throw InputError(source, field, "is fixed (--fix): a prior is on a fitted parameter");
    if (std::find(with_prior.begin(), with_prior.end(), name) != with_prior.end()) throw InputError(source, field, "given twice");
    with_prior.push_back(name);
  }
}

// The identification's options from the flags, checked in the order the flags' errors are
// reported; throws InputError naming the flag.
ident::IdentifyOptions OptionsFromFlags(const IdentifyFlags& o) {
  if (o.logs.empty()) throw InputError("LOG", "", "no log given");
  if (o.model.empty()) throw InputError("--model", "", "required: the base model (preset or YAML)");
  ident::IdentifyOptions options;
  if (o.input == "voltage") {
    options.input = ident::InputUnit::kVolt;
  } else if (o.input == "torque") {
    options.input = ident::InputUnit::kNewtonMetre;
  } else {
    throw InputError("--input", "", fmt::format("'{}': expected voltage or torque", Printable(o.input)));
  }
  std::string fit = o.fit;
  if (!o.fit_given && options.input == ident::InputUnit::kNewtonMetre) fit = "m2,lc2,I1,I2,d1,d2,c1,c2";
  options.fit = ident::ResolveFit(SplitAtCommas(fit), options.input);
  if (!(o.smoothing >= 0.005 && o.smoothing <= 1.0))
    throw InputError("--smoothing", "", fmt::format("{} s: expected 0.005 to 1 s", FormatNumber(o.smoothing)));
  if (!(o.window >= 0.05 && o.window <= 10.0))
    throw InputError("--window", "", fmt::format("{} s: expected 0.05 to 10 s", FormatNumber(o.window)));
  if (!std::isfinite(o.from) && o.from != -1e300) throw InputError("--from", "", "expected a finite time in s");
  if (!std::isfinite(o.to) && o.to != 1e300) throw InputError("--to", "", "expected a finite time in s");
  if (o.from > -1e299 && o.to < 1e299 && !(o.to > o.from))
    throw InputError("--to", "", fmt::format("{} s: expected later than --from {} s", FormatNumber(o.to), FormatNumber(o.from)));
  options.smoothing = o.smoothing;
  options.window = o.window;
  options.refine = !o.no_refine;
  Origin priors_from{o.priors_file}, fixed_from{o.priors_file};
  if (!o.priors_file.empty()) {
    const ident::PriorsFile file = ident::ReadPriorsFile(o.priors_file);
    options.priors = file.priors;
    options.fixed = file.fixed;
    priors_from.from_file = file.priors.size();
    fixed_from.from_file = file.fixed.size();
  }
  for (const std::string& text : o.fixed) options.fixed.push_back(ParseFix(text));
  for (const std::string& text : o.priors) options.priors.push_back(ParsePrior(text));
  RequireFitted(options, priors_from, fixed_from);
  return options;
}

// Throws InputError when --output's folder or --report cannot be written, or --report is `-`
// (the standard output takes one file, a report is several).
void RequireOutputs(const IdentifyFlags& o) {
  RequireOutputDirectory(o.output, "--output");
  if (o.report == "-") throw InputError("--report", "", "'-': a report is a folder of files; name a folder");
  if (!o.report.empty()) {
    std::error_code ec;
    if (std::filesystem::exists(o.report, ec) && !std::filesystem::is_directory(o.report, ec))
      throw InputError("--report", o.report, "exists and is not a folder (expected a folder to write the report into)");
    RequireOutputDirectory(o.report, "--report");
  }
}

// What the fit reads: the base model, the column map if any, and the logs to fit and to validate on.
struct IdentifyInputs {
  model::RobotModel base;
  std::unique_ptr<ident::ColumnMap> map;
  std::vector<ident::MotionLog> logs, validation;
};

// Reads the inputs; throws InputError for a fitted log whose input unit is not --input's.
IdentifyInputs ReadInputs(const IdentifyFlags& o, const ident::IdentifyOptions& options) {
  IdentifyInputs in;
  in.base = LoadModelFor("--model", o.model);
  if (!o.columns.empty()) in.map = std::make_unique<ident::ColumnMap>(ident::ReadColumnMap(o.columns));
  in.logs = ReadLogs(o.logs, in.map.get(), o.from, o.to, "LOG");
  in.validation = ReadLogs(o.validate, in.map.get(), o.from, o.to, "--validate");
  for (auto* logs : {&in.logs, &in.validation}) {
    for (ident::MotionLog& log : *logs) {
      if (std::string note = ident::FollowBaseModelsArms(log, in.base.pivot_b.has_value()); !note.empty())
        log.notes.push_back(std::move(note));
    }
  }
  for (const ident::MotionLog& log : in.logs)
    if ((log.input_unit == ident::InputUnit::kNewtonMetre) != (options.input == ident::InputUnit::kNewtonMetre))
      throw InputError(log.path, "input", fmt::format("the log's elbow input is in {}, but --input is {}",
                                                      ident::InputUnitName(log.input_unit), o.input));
  return in;
}

// The parameters fitted: --fit without the fixed ones.
std::vector<std::string> FittedNames(const ident::IdentifyOptions& options) {
  std::vector<std::string> names;
  for (const std::string& n : options.fit) {
    bool fixed = false;
    for (const ident::FixedParameter& f : options.fixed) fixed = fixed || f.name == n;
    if (!fixed) names.push_back(n);
  }
  return names;
}

// The identified model: the base model with the fitted parameters, named after --output, with
// the fit's provenance (logs and their hashes, the fitted values, the status, the command).
model::RobotModel IdentifiedModel(const IdentifyFlags& o, const IdentifyInputs& in, const ident::IdentifyOptions& options,
                                  const ident::IdentifyResult& r, const std::string& command_line) {
  const model::RobotModel& base = in.base;
  model::RobotModel out = base;
  out.parameters = r.parameters;
  // Swings held by arm B were fitted as the same robot held by its other arm: the model says so.
  // A base with a pivot_b keeps one, following the fitted parameters.
  if (base.pivot_b) {
    out.pivot_b = model::PivotBAfter(base.parameters, *base.pivot_b, r.parameters);
  } else if (std::any_of(in.logs.begin(), in.logs.end(), ident::HasArmBSegment)) {
    out.pivot_b = ident::ForArm(r.parameters, 1);
  }
  out.name = o.output.empty() ? base.name + "-identified" : std::filesystem::path(o.output).stem().string();
  out.description = fmt::format("{} identified from {} log window(s) (brachio identify)", base.name, in.logs.size());
  out.provenance.clear();
  out.provenance.emplace_back("base_model", base.source.empty() ? base.name : base.source);
  for (std::size_t i = 0; i < in.logs.size(); ++i) {
    out.provenance.emplace_back(fmt::format("log {}", i + 1), in.logs[i].path);
    out.provenance.emplace_back(fmt::format("log {} sha256", i + 1), in.logs[i].sha256);
  }
  if (in.map) out.provenance.emplace_back("columns", o.columns);
  out.provenance.emplace_back("fitted", fmt::format("{}", fmt::join(FittedNames(options), ",")));
  for (const ident::Prior& p : options.priors)
    out.provenance.emplace_back("prior " + p.name, fmt::format("{:.6g} +/- {:.2g} (SI)", p.value, p.sigma));
  for (const ident::FittedParameter& p : r.table) {
    if (p.fixed) {
      out.provenance.emplace_back("fixed " + p.name, fmt::format("{:.6g} (base {:.6g})", p.value, p.base));
      continue;
    }
    out.provenance.emplace_back(
        "fit " + p.name, (HasSigma(p) ? fmt::format("{:.6g} +/- {:.2g} (base {:.6g})", p.value, p.sigma, p.base)
                                       : fmt::format("undetermined (not determined by the logs; kept along the undetermined direction, base {:.6g})", p.base)) +
                             (p.bound.empty() ? "" : "; " + LimitFlag(p) + ": " + p.bound));
  }
  for (std::size_t i = 0; i < r.undetermined.size(); ++i) out.provenance.emplace_back(fmt::format("undetermined {}", i + 1), r.undetermined[i]);
  out.provenance.emplace_back("status", ident::IdentifyStatusName(r.status));
  out.provenance.emplace_back("tool", fmt::format("brachio {}", Version()));
  out.provenance.emplace_back("command", command_line);
  return out;
}

// Whether held-out data supports each added term, as JSON (null for a number that could not be had).
nlohmann::json SupportJson(const ident::TermSupportReport& support) {
  nlohmann::json terms = nlohmann::json::array();
  const auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  for (const ident::TermSupport& t : support.terms)
    terms.push_back({{"term", t.term},
                     {"theta2_rms_with", number(t.theta2_with)},
                     {"theta2_rms_without", number(t.theta2_without)},
                     {"elbow_torque_rms_with", number(t.torque_with)},
                     {"elbow_torque_rms_without", number(t.torque_without)},
                     {"supported", t.supported}});
  return {{"held_out", support.held_out}, {"terms", terms}};
}

// The same as text: one line per added term.
void PrintSupport(const ident::TermSupportReport& support) {
  if (support.terms.empty()) return;
  std::cout << fmt::format("held-out support of the added terms ({}): errors with the term / without it\n", support.held_out);
  for (const ident::TermSupport& t : support.terms)
    std::cout << fmt::format("  {:<3} θ2 RMS {} / {} rad, elbow torque residual {} / {} N*m: {}\n", t.term,
                             Number(t.theta2_with), Number(t.theta2_without), Number(t.torque_with),
                             Number(t.torque_without), t.supported ? "supported" : "not supported");
}

// The fit as JSON (--json, and the report's summary.json); "model" when one was written.
nlohmann::json SummaryJson(const IdentifyFlags& o, const IdentifyInputs& in, const ident::IdentifyOptions& options,
                           const ident::IdentifyResult& r, const std::vector<ident::FitErrors>& validation_errors,
                           const ident::TermSupportReport& support, bool failed) {
  nlohmann::json j;
  j["status"] = ident::IdentifyStatusName(r.status);
  j["message"] = r.message;
  j["base_model"] = in.base.name;
  j["fitted"] = FittedNames(options);
  nlohmann::json params = nlohmann::json::array();
  for (const ident::FittedParameter& p : r.table) params.push_back(ParameterJson(p));
  j["parameters"] = params;
  nlohmann::json base_params = nlohmann::json::array();
  for (const ident::FittedParameter& p : r.base_table) base_params.push_back(ParameterJson(p));
  j["base_parameters"] = base_params;
  j["undetermined"] = r.undetermined;
  j["fit_errors"] = ErrorsJson(r.fit_errors);
  j["base_errors"] = ErrorsJson(r.base_errors);
  j["validation_errors"] = ErrorsJson(validation_errors);
  j["term_support"] = SupportJson(support);
  j["equations"] = r.equations;
  j["effective_samples"] = r.effective_samples;
  j["refined"] = r.refined;
  j["stage2_iterations"] = r.stage2_iterations;
  j["notes"] = r.notes;
  // What reading each log assumed or dropped, as "path: note".
  nlohmann::json log_notes = nlohmann::json::array();
  for (const auto* logs : {&in.logs, &in.validation}) {
    for (const ident::MotionLog& log : *logs) {
      for (const std::string& note : log.notes) log_notes.push_back(log.path + ": " + note);
    }
  }
  j["log_notes"] = log_notes;
  if (!o.output.empty() && !failed) j["model"] = o.output;
  return j;
}

// The fit as text on standard output: the logs' notes, the parameter tables, the undetermined
// directions, the notes and the fit errors.
void PrintSummary(const IdentifyFlags& o, const IdentifyInputs& in, const ident::IdentifyOptions& options,
                  const ident::IdentifyResult& r, const std::vector<ident::FitErrors>& validation_errors,
                  const ident::TermSupportReport& support, bool failed) {
  std::cout << fmt::format("identify: {} from {} log window(s), base {}: {}\n", fmt::join(FittedNames(options), ","), in.logs.size(),
                           in.base.name, ident::IdentifyStatusName(r.status));
  for (const ident::MotionLog& log : in.logs)
    for (const std::string& note : log.notes) std::cout << "  log " << Printable(log.path) << ": " << note << "\n";
  std::cout << fmt::format("  {:<6} {:>12} {:>12} {:>10}\n", "param", "base", "identified", "sigma");
  for (const ident::FittedParameter& p : r.table)
    std::cout << fmt::format("  {:<6} {:>12.6g} {:>12.6g} {:>10}{}\n", p.name, p.base, p.value, SigmaText(p),
                             LimitFlag(p).empty() ? "" : "  " + LimitFlag(p));
  for (const ident::FittedParameter& p : r.table)
    if (!p.bound.empty()) std::cout << "  " << LimitFlag(p) << ": " << p.bound << "\n";
  for (const ident::FittedParameter& p : r.table)
    if (p.fixed) std::cout << fmt::format("  fixed: {} held at {:.6g} (not fitted)\n", p.name, p.value);
  std::cout << "  base parameters (the combinations eq. 7 is linear in) the fit changes:\n";
  for (const ident::FittedParameter& p : r.base_table)
    std::cout << fmt::format("    {:<20} {:>12.6g} -> {:>12.6g} {}\n", p.name, p.base, p.value,
                             HasSigma(p) ? "+/- " + SigmaText(p) : "undetermined");
  for (const std::string& u : r.undetermined) std::cout << "  undetermined: " << u << "\n";
  for (const std::string& n : r.notes) std::cout << "  note: " << n << "\n";
  PrintErrors("fit errors (the identified model, window by window from the log's states):", r.fit_errors);
  PrintErrors("the base model on the same logs:", r.base_errors);
  if (!validation_errors.empty()) PrintErrors("validation (logs not used in the fit):", validation_errors);
  PrintSupport(support);
  if (!r.message.empty()) std::cout << "  " << r.message << "\n";
  if (!o.output.empty() && !failed) std::cout << "wrote " << o.output << "\n";
}

int RunIdentify(const IdentifyFlags& o, const std::string& command_line) {
  const ident::IdentifyOptions options = OptionsFromFlags(o);
  RequireOutputs(o);
  const IdentifyInputs in = ReadInputs(o, options);

  const ident::IdentifyResult r = ident::Identify(in.logs, in.base.parameters, options);
  const std::vector<ident::FitErrors> validation_errors =
      in.validation.empty() ? std::vector<ident::FitErrors>{} : ident::Evaluate(in.validation, r.parameters, options);

  const model::RobotModel out = IdentifiedModel(o, in, options, r, command_line);
  const bool failed = r.status == ident::IdentifyStatus::kNoInformation || r.status == ident::IdentifyStatus::kNumericalFailure;
  const ident::TermSupportReport support =
      failed ? ident::TermSupportReport{} : ident::AssessAddedTerms(in.logs, in.validation, in.base.parameters, options, r);
  if (!failed) {
    model::Validate(out.parameters, o.output.empty() ? std::string("identified model") : o.output);
    if (!o.report.empty()) WriteReport(o.report, r, in.logs, in.validation, options);
    if (!o.output.empty()) io::WriteFileAtomically(o.output, model::ModelToYaml(out));
  }
  const nlohmann::json summary = SummaryJson(o, in, options, r, validation_errors, support, failed);
  if (!o.report.empty() && !failed) io::WriteFileAtomically(o.report + "/summary.json", summary.dump(2) + "\n");
  if (o.json) std::cout << summary.dump(2) << "\n";
  if (!o.json) PrintSummary(o, in, options, r, validation_errors, support, failed);
  if (failed) {
    std::cerr << "error: identify: " << r.message << "\n";
    return kExitTaskFailed;
  }
  // At bound: the fit converged to the best model inside the physical bounds, written with its
  // status; the task completed, and the report says which parameter is on which bound.
  const bool completed = r.status == ident::IdentifyStatus::kConverged || r.status == ident::IdentifyStatus::kAtBound;
  return completed ? kExitCompleted : kExitTaskFailed;
}

}  // namespace

Runner AddIdentifyCommand(CLI::App& app, const std::string& command_line) {
  auto o = std::make_shared<IdentifyFlags>();
  CLI::App* cmd = app.add_subcommand("identify", "fit the robot's model to its logs (run logs, trajectories, CSV)");
  cmd->add_option("LOG", o->logs, "logs to fit: FILE or FILE@T0:T1[,T0:T1...] (windows in s)")->required();
  cmd->add_option("--model", o->model, "base model: preset or YAML (the parameters not fitted keep its values)")->required();
  cmd->add_option("--fit", o->fit, "parameters to fit, comma-separated, or all (default m2,lc2,I1,I2,d1,d2,c1,c2,K; without K for --input torque); "
                  "the optional terms Ia,e1,e2,Td,o1,o2 only when named, each with whether held-out data supports it")
      ->each([o](const std::string&) { o->fit_given = true; });
  cmd->add_option("--input", o->input, "the elbow input: voltage (fits K) or torque (K = 1)")->capture_default_str();
  cmd->add_option("--columns", o->columns, "column map (YAML) for a foreign CSV log");
  AddQuantityOption(cmd, "--from", o->from, Unit::kSecond, "use only samples at or after T0, s")->default_str("");
  AddQuantityOption(cmd, "--to", o->to, Unit::kSecond, "use only samples at or before T1, s")->default_str("");
  cmd->add_option("--validate", o->validate, "logs not fitted, to report the same errors on");
  cmd->add_option("-o,--output", o->output, "write the identified model (YAML) here");
  cmd->add_option("--report", o->report, "write the fit's tables, comparisons and figures into this folder");
  AddQuantityOption(cmd, "--smoothing", o->smoothing, Unit::kSecond, "half-width of the zero-phase smoothing window, s");
  AddQuantityOption(cmd, "--window", o->window, Unit::kSecond, "output-error window length, s");
  cmd->add_option("--prior", o->priors,
                  "a prior on a fitted parameter, NAME=VALUE±SIGMA (or +-), with units (m1=1.0419kg±5g); repeatable");
  cmd->add_option("--priors", o->priors_file, "priors and fixed parameters from a YAML file (docs/formats.md, \"Priors\")");
  cmd->add_option("--fix", o->fixed, "hold a parameter, NAME[=VALUE] (default the base model's value), not fitted; repeatable");
  cmd->add_flag("--no-refine", o->no_refine, "stop after stage 1 (inverse dynamics), no output-error refinement");
  cmd->add_flag("--json", o->json, "print a JSON summary");
  return [o, command_line] { return RunIdentify(*o, command_line); };
}

}  // namespace brachio::cli
