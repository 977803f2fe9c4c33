#include "brachio/study/study.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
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
#include "brachio/design/problem.h"
#include "brachio/design/swingup.h"
#include "brachio/design/swingup_report.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/plot.h"
#include "brachio/io/read_file.h"
#include "brachio/model/model_io.h"
#include "common/yaml_io.h"

namespace brachio::study {
namespace {
constexpr const char* kManifestName = "manifest.json";
}  // namespace

const char* StudyKindName(StudyKind kind) noexcept {
  switch (kind) {
    case StudyKind::kDesignLadder: return "design-ladder";
    case StudyKind::kMapSwingUp: return "map-swingup";
  }
  return "";
}

namespace {

bool SafeFileName(const std::string& name) {
  return !name.empty() && name.find('/') == std::string::npos && name != "." && name != "..";
}

struct GridSpec {
  double from = 0.0, to = 0.0;
  int count = 0;
};

GridSpec ReadGrid(const YAML::Node& node, const std::string& path, const std::string& where, Unit unit) {
  yaml::RejectUnknownKeys(node, {"from", "to", "count"}, path, where);
  GridSpec g;
  g.from = yaml::ReadQuantity(node, "from", unit, path, where);
  g.to = yaml::ReadQuantity(node, "to", unit, path, where);
  const double count = yaml::ReadQuantity(node, "count", Unit::kDimensionless, path, where);
  if (count < 2 || count > 10000 || count != std::floor(count)) {
    throw InputError(path, where + "count", fmt::format("{}: expected an integer from 2 to 10000", FormatNumber(count)));
  }
  g.count = static_cast<int>(count);
  if (!(g.to > g.from) || !(g.from > 0.0)) throw InputError(path, where.substr(0, where.size() - 1), "expected 0 < from < to");
  return g;
}

model::RobotModel LoadStudyModel(const std::string& name, const std::string& path, const std::string& field) {
  try {
    return model::LoadModel(name);
  } catch (const InputError& e) {
    throw InputError(path, field, e.what());
  }
}

}  // namespace

namespace {

void LoadLadderSweep(const YAML::Node& params, const std::string& path, LadderSweep& sweep) {
  yaml::RejectUnknownKeys(params, {"spacing", "models", "condition"}, path, "parameters.");
  const YAML::Node spacing = params["spacing"];
  if (!spacing || !spacing.IsMap()) throw InputError(path, "parameters.spacing", "missing (expected {from, to, count})");
  const GridSpec grid = ReadGrid(spacing, path, "parameters.spacing.", Unit::kMeter);
  sweep.spacing_from = grid.from;
  sweep.spacing_to = grid.to;
  sweep.count = grid.count;
  const YAML::Node models = params["models"];
  if (!models || !models.IsSequence() || models.size() == 0) {
    throw InputError(path, "parameters.models", "missing (expected a list of model presets or YAML paths)");
  }
  for (std::size_t i = 0; i < models.size(); ++i) {
    if (!models[i].IsScalar()) throw InputError(path, fmt::format("parameters.models[{}]", i), "expected a model name");
    const std::string name = models[i].Scalar();
    const model::RobotModel m = LoadStudyModel(name, path, fmt::format("parameters.models[{}]", i));
    model::RequireReachable(m.parameters, sweep.spacing_to, path, "parameters.spacing.to");
    sweep.models.push_back(name);
  }
  sweep.condition = params["condition"] ? yaml::ReadText(params, "condition", path, "parameters.", true) : "symmetric";
  design::ParseLadderCondition(sweep.condition, path + ": parameters.condition");
}

void LoadMapSweep(const YAML::Node& params, const std::string& path, MapSweep& map) {
  yaml::RejectUnknownKeys(params, {"spacing", "model", "ke", "energy_ratio", "kick_speed", "tolerance", "threads"},
                           path, "parameters.");
  map.spacing = yaml::ReadQuantity(params, "spacing", Unit::kMeter, path, "parameters.");
  map.model = yaml::ReadText(params, "model", path, "parameters.", true);
  const model::RobotModel m = LoadStudyModel(map.model, path, "parameters.model");
  model::RequireReachable(m.parameters, map.spacing, path, "parameters.spacing");
  for (const char* key : {"ke", "energy_ratio"}) {
    const YAML::Node node = params[key];
    if (!node || !node.IsMap()) throw InputError(path, std::string("parameters.") + key, "missing (expected {from, to, count})");
    const GridSpec grid = ReadGrid(node, path, std::string("parameters.") + key + ".", Unit::kDimensionless);
    if (std::string(key) == "ke") {
      map.ke_from = grid.from, map.ke_to = grid.to, map.ke_count = grid.count;
    } else {
      map.ratio_from = grid.from, map.ratio_to = grid.to, map.ratio_count = grid.count;
    }
  }
  if (params["kick_speed"]) map.kick_speed = yaml::ReadQuantity(params, "kick_speed", Unit::kRadianPerSecond, path, "parameters.");
  if (params["tolerance"]) map.tolerance = yaml::ReadQuantity(params, "tolerance", Unit::kMeter, path, "parameters.");
  if (params["threads"]) {
    const double t = yaml::ReadQuantity(params, "threads", Unit::kDimensionless, path, "parameters.");
    if (t < 1 || t > 256 || t != std::floor(t)) throw InputError(path, "parameters.threads", "expected an integer from 1 to 256");
    map.threads = static_cast<int>(t);
  }
  if (!(map.kick_speed != 0.0) || !(map.tolerance > 0.0 && map.tolerance <= 0.2)) {
    throw InputError(path, "parameters", "kick_speed must be non-zero and tolerance in (0, 0.2] m");
  }
}

}  // namespace

Study LoadStudy(const std::string& path) {
  return ParseStudy(io::ReadRegularFile(path, "study"), path);
}

Study ParseStudy(const std::string& text, const std::string& path) {
  // The text goes into the manifest, JSON, which holds UTF-8 text only.
  if (const std::size_t bad = yaml::FirstNonUtf8(text); bad != std::string::npos) {
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(bad), '\n');
    throw InputError(path, fmt::format("line {}", line), "not UTF-8 text; brachio reads UTF-8 study files");
  }
  Study s;
  s.source = path;
  s.text = text;
  const YAML::Node root = yaml::Parse(s.text, path);
  if (!root.IsMap()) throw InputError(path, "", "expected a YAML map (a brachio study)");
  yaml::RejectUnknownKeys(root, {"study", "description", "command", "parameters", "outputs"}, path, "");
  s.name = yaml::ReadText(root, "study", path, "", true);
  if (!SafeFileName(s.name)) throw InputError(path, "study", "expected a plain name (it names the output folder)");
  s.description = yaml::ReadText(root, "description", path, "", false);
  const std::string command = yaml::ReadText(root, "command", path, "", true);
  const YAML::Node params = root["parameters"];
  if (!params || !params.IsMap()) throw InputError(path, "parameters", "missing (expected a map)");
  if (command == StudyKindName(StudyKind::kDesignLadder)) {
    s.command = StudyKind::kDesignLadder;
    LoadLadderSweep(params, path, s.sweep);
  } else if (command == StudyKindName(StudyKind::kMapSwingUp)) {
    s.command = StudyKind::kMapSwingUp;
    LoadMapSweep(params, path, s.map);
  } else {
    throw InputError(path, "command", fmt::format("'{}': expected design-ladder or map-swingup", command));
  }
  const YAML::Node outputs = root["outputs"];
  if (!outputs || !outputs.IsMap()) throw InputError(path, "outputs", "missing (expected {table, plot})");
  yaml::RejectUnknownKeys(outputs, {"table", "plot"}, path, "outputs.");
  s.table = yaml::ReadText(outputs, "table", path, "outputs.", true);
  s.plot = yaml::ReadText(outputs, "plot", path, "outputs.", false);
  if (!SafeFileName(s.table)) throw InputError(path, "outputs.table", "expected a plain file name (no folders)");
  // The output folder also holds the manifest; no output may take its name, nor another's.
  if (s.table == kManifestName) throw InputError(path, "outputs.table", "'manifest.json' is the study's manifest; name the table otherwise");
  if (s.plot == kManifestName) throw InputError(path, "outputs.plot", "'manifest.json' is the study's manifest; name the plot otherwise");
  if (!s.plot.empty() && s.plot == s.table) throw InputError(path, "outputs.plot", "the plot and the table need two names");
  if (!s.plot.empty()) {
    if (!SafeFileName(s.plot)) throw InputError(path, "outputs.plot", "expected a plain file name (no folders)");
    io::TerminalFor(s.plot, path + ": outputs.plot");
  }
  return s;
}

namespace {

// The ω(d) families of a design-ladder study: writes the table and the plot, returns the
// manifest's per-series records.
nlohmann::json RunLadder(const Study& s, const std::filesystem::path& dir, const Progress& progress,
                         StudyResult& result) {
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
    const design::LadderProblem problem =
        design::LadderProblemFor(m, 0.0, design::ParseLadderCondition(s.sweep.condition, "condition"));
    design::FamilySeries one{m.name, {}};
    one.table.columns = design::FamilyColumns();
    int converged = 0;
    double seconds = 0.0;
    design::DesignLadderFamily(problem, spacings, design::LadderOptions{},
                               [&](std::size_t i, const design::LadderDesign& design) {
                                 if (design.report.converged()) ++converged;
                                 seconds += design.report.solve_seconds;
                                 one.table.rows.push_back(design::FamilyRow(design, spacings[i]));
                                 ++result.points;
                                 if (progress) progress(result.points, total, fmt::format("{} d = {:.3f} m", m.name, spacings[i]));
                               });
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
  if (!s.plot.empty()) {  // the figure first: it can still fail, and then no table is left
    const std::string plot_path = (dir / s.plot).string();
    design::PlotFamily(series, plot_path, fmt::format("{}: ladder omega against bar spacing ({} condition)", s.name,
                                                      s.sweep.condition));
    result.written.push_back(plot_path);
  }
  const std::string table_path = (dir / s.table).string();
  io::WriteFileAtomically(table_path, csv);
  result.written.push_back(table_path);
  return per_model;
}

// A swing-up capture map: ω from the ladder design for the spacing, the grid in parallel.
nlohmann::json RunMap(const Study& s, const std::filesystem::path& dir, const Progress& progress, StudyResult& result) {
  const MapSweep& m = s.map;
  const model::RobotModel robot = model::LoadModel(m.model);
  const design::LadderDesign ld = design::DesignSwingUpLadder(robot, robot, m.spacing);
  if (!ld.report.converged()) {
    throw InputError(s.source, "parameters.spacing", "no ladder omega for this spacing: " + ld.report.message);
  }
  design::SwingUpProblem p = design::SwingUpProblemFor(robot, m.spacing, ld.omega);
  p.kick.speed = m.kick_speed;
  p.tolerance = m.tolerance;
  std::vector<double> ke, ratio;
  for (int i = 0; i < m.ke_count; ++i) ke.push_back(m.ke_from + (m.ke_to - m.ke_from) * i / (m.ke_count - 1));
  for (int i = 0; i < m.ratio_count; ++i) ratio.push_back(m.ratio_from + (m.ratio_to - m.ratio_from) * i / (m.ratio_count - 1));
  const design::CaptureMap map = design::EvaluateCaptureMap(p, ke, ratio, m.threads, [&](std::size_t done, std::size_t total) {
    if (progress && (done % 20 == 0 || done == total)) progress(static_cast<int>(done), static_cast<int>(total), m.model);
  });
  result.points = static_cast<int>(map.cells.size());
  int consistent = 0;
  for (const auto& c : map.cells) consistent += c.capture_consistent;
  result.converged = result.points;  // every rollout ran; capture is the result, not a failure
  if (!s.plot.empty()) {
    const std::string plot_path = (dir / s.plot).string();
    design::PlotCaptureMap(map, plot_path, fmt::format("{}: {} at d = {} m, omega {:.4f} rad/s, kick {} rad/s", s.name,
                                                       robot.name, m.spacing, p.omega, m.kick_speed));
    result.written.push_back(plot_path);
  }
  const std::string table_path = (dir / s.table).string();
  io::WriteCsv(table_path, design::CaptureMapTable(map));
  result.written.push_back(table_path);
  return nlohmann::json::array({{{"model", robot.name}, {"omega", p.omega}, {"rollouts", map.cells.size()},
                                 {"capture_consistent", consistent}, {"threads", m.threads},
                                 {"wall_seconds", map.wall_seconds}}});
}

}  // namespace

StudyWork EstimateWork(const Study& s) {
  StudyWork w;
  if (s.command == StudyKind::kMapSwingUp) {
    design::SwingUpProblem p;  // the horizon the map runs with (the default)
    w.rollouts = static_cast<long>(s.map.ke_count) * s.map.ratio_count;
    w.seconds = static_cast<double>(w.rollouts) * design::EstimatedRolloutSeconds(p) / std::max(1, s.map.threads);
  } else {
    // A ladder design is about 7 simulations of one swing, about 2 ms in all.
    w.rollouts = 7L * s.sweep.count * static_cast<long>(s.sweep.models.size());
    w.seconds = 2e-3 * s.sweep.count * static_cast<double>(s.sweep.models.size());
  }
  return w;
}

StudyResult RunStudy(const Study& s, const std::string& output_dir, const std::string& command_line,
                     const Progress& progress) {
  if (!s.plot.empty() && !io::GnuplotAvailable()) {
    throw InputError(s.source, "outputs.plot", "gnuplot is not installed (Debian package gnuplot-nox)");
  }
  std::error_code ec;
  const bool existed = std::filesystem::exists(output_dir, ec);
  std::filesystem::create_directories(output_dir, ec);
  if (ec || !std::filesystem::is_directory(output_dir)) {
    throw InputError(output_dir, "", "cannot create the output folder: " + ec.message());
  }
  const auto start = std::chrono::steady_clock::now();
  StudyResult result;
  const std::filesystem::path dir(output_dir);
  nlohmann::json series;
  try {
    series = s.command == StudyKind::kMapSwingUp ? RunMap(s, dir, progress, result) : RunLadder(s, dir, progress, result);
  } catch (...) {
    // A study that fails leaves nothing behind: not its outputs, nor a folder it created.
    for (const auto& w : result.written) std::filesystem::remove(w, ec);
    if (!existed) std::filesystem::remove(output_dir, ec);
    throw;
  }
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const config::Provenance provenance = config::MakeProvenance(command_line);
  nlohmann::json outputs = nlohmann::json::array();
  for (const auto& w : result.written) outputs.push_back(std::filesystem::path(w).filename().string());
  const nlohmann::json manifest = {
      {"study", s.name},           {"description", s.description},
      {"study_file", s.source},    {"study_text", s.text},
      {"command_kind", StudyKindName(s.command)}, {"tool", provenance.tool},
      {"git_revision", provenance.git_revision}, {"created", provenance.created},
      {"command", command_line},   {"outputs", outputs},
      {"points", result.points},   {"converged", result.converged},
      {"wall_seconds", result.wall_seconds}, {"series", series},
  };
  const std::string manifest_path = (dir / kManifestName).string();
  io::WriteFileAtomically(manifest_path, manifest.dump(2) + "\n");
  result.written.push_back(manifest_path);
  return result;
}

}  // namespace brachio::study
