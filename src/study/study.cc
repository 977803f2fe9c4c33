#include "brachio/study/study.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "brachio/common/version.h"
#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/ladder_report.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/plot.h"
#include "brachio/model/model_io.h"

namespace brachio::study {
namespace {

std::string Scalar(const YAML::Node& map, const char* key, const std::string& source, const std::string& where,
                   bool required) {
  const YAML::Node node = map[key];
  if (!node) {
    if (required) throw InputError(source, where + key, "missing");
    return "";
  }
  if (!node.IsScalar()) throw InputError(source, where + key, fmt::format("expected a string (line {})", node.Mark().line + 1));
  return node.Scalar();
}

bool SafeFileName(const std::string& name) {
  return !name.empty() && name.find('/') == std::string::npos && name != "." && name != "..";
}

}  // namespace

Study LoadStudy(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open study file (no such file or not readable)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  Study s;
  s.source = path;
  s.text = buffer.str();
  const YAML::Node root = model::ParseYamlText(s.text, path);
  if (!root.IsMap()) throw InputError(path, "", "expected a YAML map (a brachio study)");
  model::RejectUnknownKeys(root, {"study", "description", "command", "parameters", "outputs"}, path, "");
  s.name = Scalar(root, "study", path, "", true);
  s.description = Scalar(root, "description", path, "", false);
  s.command = Scalar(root, "command", path, "", true);
  if (s.command != "design-ladder") {
    throw InputError(path, "command", fmt::format("'{}': expected design-ladder", s.command));
  }
  const YAML::Node params = root["parameters"];
  if (!params || !params.IsMap()) throw InputError(path, "parameters", "missing (expected a map)");
  model::RejectUnknownKeys(params, {"spacing", "models", "condition"}, path, "parameters.");
  const YAML::Node spacing = params["spacing"];
  if (!spacing || !spacing.IsMap()) throw InputError(path, "parameters.spacing", "missing (expected {from, to, count})");
  model::RejectUnknownKeys(spacing, {"from", "to", "count"}, path, "parameters.spacing.");
  s.sweep.spacing_from = model::ReadQuantity(spacing, "from", Unit::kMeter, path, "parameters.spacing.");
  s.sweep.spacing_to = model::ReadQuantity(spacing, "to", Unit::kMeter, path, "parameters.spacing.");
  const double count = model::ReadQuantity(spacing, "count", Unit::kDimensionless, path, "parameters.spacing.");
  if (count < 2 || count > 10000 || count != std::floor(count)) {
    throw InputError(path, "parameters.spacing.count", fmt::format("{}: expected an integer from 2 to 10000", FormatNumber(count)));
  }
  s.sweep.count = static_cast<int>(count);
  if (!(s.sweep.spacing_to > s.sweep.spacing_from) || !(s.sweep.spacing_from > 0.0)) {
    throw InputError(path, "parameters.spacing", "expected 0 < from < to");
  }
  const YAML::Node models = params["models"];
  if (!models || !models.IsSequence() || models.size() == 0) {
    throw InputError(path, "parameters.models", "missing (expected a list of model presets or YAML paths)");
  }
  for (std::size_t i = 0; i < models.size(); ++i) {
    if (!models[i].IsScalar()) throw InputError(path, fmt::format("parameters.models[{}]", i), "expected a model name");
    const std::string name = models[i].Scalar();
    try {
      const model::RobotModel m = model::LoadModel(name);
      if (!(s.sweep.spacing_to < m.parameters.l1 + m.parameters.l2)) {
        throw InputError(path, "parameters.spacing.to",
                         fmt::format("{} m is unreachable for {} (l1 + l2 = {} m)", s.sweep.spacing_to, name,
                                     m.parameters.l1 + m.parameters.l2));
      }
    } catch (const InputError& e) {
      if (e.source() == path) throw;
      throw InputError(path, fmt::format("parameters.models[{}]", i), e.what());
    }
    s.sweep.models.push_back(name);
  }
  s.sweep.condition = params["condition"] ? Scalar(params, "condition", path, "parameters.", true) : "symmetric";
  design::ParseLadderCondition(s.sweep.condition, path + ": parameters.condition");
  const YAML::Node outputs = root["outputs"];
  if (!outputs || !outputs.IsMap()) throw InputError(path, "outputs", "missing (expected {table, plot})");
  model::RejectUnknownKeys(outputs, {"table", "plot"}, path, "outputs.");
  s.table = Scalar(outputs, "table", path, "outputs.", true);
  s.plot = Scalar(outputs, "plot", path, "outputs.", false);
  if (!SafeFileName(s.table)) throw InputError(path, "outputs.table", "expected a plain file name (no folders)");
  if (!s.plot.empty()) {
    if (!SafeFileName(s.plot)) throw InputError(path, "outputs.plot", "expected a plain file name (no folders)");
    io::TerminalFor(s.plot, path + ": outputs.plot");
  }
  return s;
}

StudyResult RunStudy(const Study& s, const std::string& output_dir, const std::string& command_line,
                     const Progress& progress) {
  std::error_code ec;
  std::filesystem::create_directories(output_dir, ec);
  if (ec || !std::filesystem::is_directory(output_dir)) {
    throw InputError(output_dir, "", "cannot create the output folder: " + ec.message());
  }
  if (!s.plot.empty() && !io::GnuplotAvailable()) {
    throw InputError(s.source, "outputs.plot", "gnuplot is not installed (Debian package gnuplot-nox)");
  }
  const auto start = std::chrono::steady_clock::now();
  StudyResult result;
  std::vector<double> spacings;
  for (int i = 0; i < s.sweep.count; ++i) {
    spacings.push_back(s.sweep.spacing_from + (s.sweep.spacing_to - s.sweep.spacing_from) * i / (s.sweep.count - 1));
  }
  const int total = static_cast<int>(spacings.size() * s.sweep.models.size());
  std::vector<design::FamilySeries> series;
  nlohmann::json per_model = nlohmann::json::array();
  std::string csv = "model";
  for (const auto& c : design::FamilyColumns()) csv += "," + c;
  csv += "\n";
  for (const std::string& name : s.sweep.models) {
    const model::RobotModel m = model::LoadModel(name);
    design::LadderProblem problem;
    problem.plant = problem.controller = m.parameters;
    problem.limits = m.limits;
    problem.condition = design::ParseLadderCondition(s.sweep.condition, "condition");
    design::LadderOptions options;
    design::FamilySeries one{m.name, {}};
    one.table.columns = design::FamilyColumns();
    int converged = 0;
    double seconds = 0.0;
    for (std::size_t i = 0; i < spacings.size(); ++i) {
      problem.spacing = spacings[i];
      const design::LadderDesign d = design::DesignLadder(problem, options);
      if (d.report.converged()) {
        options.omega_guess = d.omega;  // continuation
        ++converged;
      }
      seconds += d.report.solve_seconds;
      one.table.rows.push_back(design::FamilyRow(d, spacings[i]));
      ++result.points;
      if (progress) progress(result.points, total, fmt::format("{} d = {:.3f} m", m.name, spacings[i]));
    }
    result.converged += converged;
    for (const auto& row : one.table.rows) {
      csv += m.name;
      for (const double v : row) csv += fmt::format(",{}", v);
      csv += "\n";
    }
    per_model.push_back({{"model", m.name}, {"source", m.source}, {"spacings", spacings.size()},
                         {"converged", converged}, {"solve_seconds", seconds}});
    series.push_back(std::move(one));
  }
  const std::filesystem::path dir(output_dir);
  const std::string table_path = (dir / s.table).string();
  io::WriteFileAtomically(table_path, csv);
  result.written.push_back(table_path);
  if (!s.plot.empty()) {
    const std::string plot_path = (dir / s.plot).string();
    design::PlotFamily(series, plot_path, fmt::format("{}: ladder omega against bar spacing ({} condition)", s.name,
                                                      s.sweep.condition));
    result.written.push_back(plot_path);
  }
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const config::Provenance provenance = config::MakeProvenance(command_line);
  nlohmann::json outputs = nlohmann::json::array();
  for (const auto& w : result.written) outputs.push_back(std::filesystem::path(w).filename().string());
  const nlohmann::json manifest = {
      {"study", s.name},           {"description", s.description},
      {"study_file", s.source},    {"study_text", s.text},
      {"tool", provenance.tool},   {"git_revision", provenance.git_revision},
      {"created", provenance.created}, {"command", command_line},
      {"outputs", outputs},        {"points", result.points},
      {"converged", result.converged}, {"wall_seconds", result.wall_seconds},
      {"series", per_model},
  };
  const std::string manifest_path = (dir / "manifest.json").string();
  io::WriteFileAtomically(manifest_path, manifest.dump(2) + "\n");
  result.written.push_back(manifest_path);
  return result;
}

}  // namespace brachio::study
