#include "brachio/study/study.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <memory>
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
#include "brachio/runtime/supervisor.h"
#include "brachio/study/capture_map.h"
#include "brachio/study/distributed.h"
#include "brachio/study/results_file.h"
#include "brachio/study/uncertainty.h"
#include "brachio/study/verify.h"
#include "common/yaml_io.h"

namespace brachio::study {
namespace {
constexpr const char* kManifestName = "manifest.json";
}  // namespace

const char* StudyKindName(StudyKind kind) noexcept {
  switch (kind) {
    case StudyKind::kDesignLadder: return "design-ladder";
    case StudyKind::kMapSwingUp: return "map-swingup";
    case StudyKind::kVerify: return "verify";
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

// An integer field of `params` in [lo, hi].
long ReadInteger(const YAML::Node& params, const char* key, long lo, long hi, const std::string& path) {
  const double v = yaml::ReadQuantity(params, key, Unit::kDimensionless, path, "parameters.");
  if (!(v >= static_cast<double>(lo) && v <= static_cast<double>(hi)) || v != std::floor(v)) {
    throw InputError(path, std::string("parameters.") + key,
                     fmt::format("{}: expected an integer from {} to {}", FormatNumber(v), lo, hi));
  }
  return static_cast<long>(v);
}

// A list of error sizes such as [0 %, 10 %, 0.2]: fractions from 0 to 0.9, none twice.
std::vector<double> ReadErrors(const YAML::Node& params, const char* key, const std::string& path) {
  const std::string field = std::string("parameters.") + key;
  const YAML::Node list = params[key];
  if (!list || !list.IsSequence() || list.size() == 0 || list.size() > 100) {
    throw InputError(path, field, "missing (expected a list of 1 to 100 error sizes such as [0 %, 10 %])");
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = fmt::format("{}[{}]", field, i);
    if (!list[i].IsScalar()) throw InputError(path, where, "expected an error size such as 10 %");
    const double v = ParseFraction(list[i].Scalar(), path, where);
    if (!(v >= 0.0 && v <= 0.9)) {
      throw InputError(path, where, fmt::format("'{}': expected an error size from 0 to 90 %", list[i].Scalar()));
    }
    if (std::find(out.begin(), out.end(), v) != out.end()) throw InputError(path, where, "given twice");
    out.push_back(v);
  }
  return out;
}

void LoadVerifySweep(const YAML::Node& params, const std::string& path, VerifySweep& v) {
  yaml::RejectUnknownKeys(params,
                          {"configs", "c2_error", "mass_error", "samples", "first_sample", "rungs", "seed", "threads"},
                          path, "parameters.");
  const YAML::Node configs = params["configs"];
  if (!configs || !configs.IsSequence() || configs.size() == 0) {
    throw InputError(path, "parameters.configs", "missing (expected a list of {name, file, start})");
  }
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const std::string where = fmt::format("parameters.configs[{}]", i);
    if (!configs[i].IsMap()) throw InputError(path, where, "expected {name, file, start}");
    yaml::RejectUnknownKeys(configs[i], {"name", "file", "start"}, path, where + ".");
    VerifyStudyConfig c;
    c.name = yaml::ReadText(configs[i], "name", path, where + ".", true);
    if (c.name.find_first_of(",\"\n") != std::string::npos) throw InputError(path, where + ".name", "expected a name without commas or quotes");
    for (const auto& other : v.configs) {
      if (other.name == c.name) throw InputError(path, where + ".name", fmt::format("'{}' is named twice", c.name));
    }
    c.file = yaml::ReadText(configs[i], "file", path, where + ".", true);
    const std::string start = configs[i]["start"] ? yaml::ReadText(configs[i], "start", path, where + ".", true) : "ceiling";
    if (start != "ceiling" && start != "hanging") {
      throw InputError(path, where + ".start", fmt::format("'{}': expected ceiling or hanging", start));
    }
    c.hanging = start == "hanging";
    try {
      (void)config::LoadConfig(c.file);  // it exists and is a config
    } catch (const InputError& e) {
      throw InputError(path, where + ".file", e.what());
    }
    v.configs.push_back(std::move(c));
  }
  v.c2_errors = ReadErrors(params, "c2_error", path);
  v.mass_errors = ReadErrors(params, "mass_error", path);
  v.samples = static_cast<int>(ReadInteger(params, "samples", 1, 1000000, path));
  if (params["first_sample"]) v.first_sample = static_cast<std::uint64_t>(ReadInteger(params, "first_sample", 0, 1000000000000L, path));
  if (params["rungs"]) v.rungs = static_cast<int>(ReadInteger(params, "rungs", 1, 1000, path));
  if (params["seed"]) v.seed = static_cast<std::uint64_t>(ReadInteger(params, "seed", 0, 1000000000000L, path));
  if (params["threads"]) v.threads = static_cast<int>(ReadInteger(params, "threads", 1, 256, path));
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
  } else if (command == StudyKindName(StudyKind::kVerify)) {
    s.command = StudyKind::kVerify;
    LoadVerifySweep(params, path, s.verify);
  } else {
    throw InputError(path, "command", fmt::format("'{}': expected design-ladder, map-swingup or verify", command));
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

std::string ParametersText(const model::Parameters& p) {
  return fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}",
                     p.m1, p.m2, p.I1, p.I2, p.l1, p.l2, p.lc1, p.lc2, p.d1, p.d2, p.c1, p.c2, p.K, p.g);
}

// What a study's results file hashes: the study file's text and what it names (a model named
// by a path, a config file can change under the same text).
std::string ResultsKey(const Study& s) {
  std::string key = s.text + "\n";
  switch (s.command) {
    case StudyKind::kDesignLadder:
      for (const std::string& name : s.sweep.models) key += ParametersText(model::LoadModel(name).parameters) + "\n";
      break;
    case StudyKind::kMapSwingUp: key += ParametersText(model::LoadModel(s.map.model).parameters) + "\n"; break;
    case StudyKind::kVerify:
      for (const VerifyStudyConfig& c : s.verify.configs) key += config::ConfigToYaml(config::LoadConfig(c.file)) + "\n";
      break;
  }
  return key;
}

// Work items on the threads and ranks, resumed from and appended to the study's results file:
// `run(i)` gives item i's text (one line), `use(i, text)` takes each on rank 0 (those from the
// file first). Returns false on MPI ranks other than 0.
struct Items {
  const Study& study;
  std::string results_path;  // "" on ranks other than 0 too: only rank 0 writes
  int threads = 1;
  StudyResult& result;

  bool Run(long count, const std::function<std::string(long)>& run, const std::function<void(long, const std::string&)>& use,
           const std::function<void(long, long)>& progress) {
    const std::string header = ResultsHeader("study", ResultsKey(study));
    std::vector<char> have(static_cast<std::size_t>(count), 0);
    for (const auto& [i, text] : ResultsFile::Read(results_path, header, count, "the study file or what it names",
                                                   "another study", "remove it or choose another output folder")) {
      use(i, text);
      have[static_cast<std::size_t>(i)] = 1;
      ++result.resumed;
    }
    std::unique_ptr<ResultsFile> file = ResultsFile::OpenOnRank0(results_path, header);
    std::vector<long> missing;
    for (long i = 0; i < count; ++i) {
      if (!have[static_cast<std::size_t>(i)]) missing.push_back(i);
    }
    const long resumed = result.resumed;
    return RunItems(
        static_cast<long>(missing.size()), threads, [&](long k) { return run(missing[static_cast<std::size_t>(k)]); },
        [&](long k, const std::string& text) {
          const long i = missing[static_cast<std::size_t>(k)];
          use(i, text);
          if (file) file->Append(i, text);
        },
        [&](long done, long) {
          if (progress) progress(resumed + done, count);
        });
  }
};

// A number as text that reads back to the same double ("nan" included).
double Number(std::istringstream& in) {
  std::string word;
  in >> word;
  return std::strtod(word.c_str(), nullptr);
}

// The ω(d) families of a design-ladder study: writes the table and the plot, returns the
// manifest's per-series records. One work item per model (continuation: each spacing starts
// from the last converged ω, so a model's spacings run in order).
nlohmann::json RunLadder(const Study& s, const std::filesystem::path& dir, Items& items, const Progress& progress,
                         StudyResult& result) {
  std::vector<double> spacings;
  for (int i = 0; i < s.sweep.count; ++i) {
    spacings.push_back(s.sweep.spacing_from + (s.sweep.spacing_to - s.sweep.spacing_from) * i / (s.sweep.count - 1));
  }
  const std::size_t columns = design::FamilyColumns().size();
  // Each model's family as text: its rows' numbers with round-trip precision.
  const auto run = [&](long k) {
    const model::RobotModel m = model::LoadModel(s.sweep.models[static_cast<std::size_t>(k)]);
    const design::LadderProblem problem =
        design::LadderProblemFor(m, 0.0, design::ParseLadderCondition(s.sweep.condition, "condition"));
    const std::vector<design::LadderDesign> designs = design::DesignLadderFamily(problem, spacings, design::LadderOptions{});
    int converged = 0;
    double seconds = 0.0;
    std::string rows;
    for (std::size_t i = 0; i < designs.size(); ++i) {
      converged += designs[i].report.converged() ? 1 : 0;
      seconds += designs[i].report.solve_seconds;
      for (const double v : design::FamilyRow(designs[i], spacings[i])) rows += fmt::format(" {:.17g}", v);
    }
    return fmt::format("{} {:.17g}{}", converged, seconds, rows);
  };
  const std::size_t n = s.sweep.models.size();
  std::vector<design::FamilySeries> series(n);
  std::vector<int> converged(n, 0);
  std::vector<double> seconds(n, 0.0);
  std::vector<std::string> names(n), sources(n);
  for (std::size_t k = 0; k < n; ++k) {
    const model::RobotModel m = model::LoadModel(s.sweep.models[k]);
    names[k] = m.name;
    sources[k] = m.source;
    series[k].name = m.name;
    series[k].table.columns = design::FamilyColumns();
  }
  const auto use = [&](long k, const std::string& text) {
    const auto i = static_cast<std::size_t>(k);
    std::istringstream in(text);
    in >> converged[i];
    seconds[i] = Number(in);
    series[i].table.rows.assign(spacings.size(), std::vector<double>(columns));
    for (auto& row : series[i].table.rows) {
      for (double& v : row) v = Number(in);
    }
  };
  const bool here = items.Run(static_cast<long>(n), run, use, [&](long done, long total) {
    if (progress) progress(static_cast<int>(done), static_cast<int>(total), "models");
  });
  if (!here) return nullptr;
  nlohmann::json per_model = nlohmann::json::array();
  std::string csv = "model";
  for (const auto& c : design::FamilyColumns()) csv += "," + c;
  csv += "\n";
  for (std::size_t k = 0; k < n; ++k) {
    result.points += static_cast<int>(spacings.size());
    result.converged += converged[k];
    for (const auto& row : series[k].table.rows) {
      csv += names[k];
      for (const double v : row) csv += fmt::format(",{}", v);
      csv += "\n";
    }
    per_model.push_back({{"model", names[k]}, {"source", sources[k]}, {"spacings", spacings.size()},
                         {"converged", converged[k]}, {"solve_seconds", seconds[k]}});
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

// A swing-up capture map: ω from the ladder design for the spacing, one work item per cell.
nlohmann::json RunMap(const Study& s, const std::filesystem::path& dir, Items& items, const Progress& progress,
                      StudyResult& result) {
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

  // One work item per cell (row-major, ke outer), each evaluation as text.
  const auto start = std::chrono::steady_clock::now();
  design::CaptureMap map;
  map.ke = ke;
  map.energy_ratio = ratio;
  map.cells.resize(ke.size() * ratio.size());
  const auto run = [&](long k) {
    design::SwingUpProblem cell = p;
    cell.ke = ke[static_cast<std::size_t>(k) / ratio.size()];
    cell.energy_ratio = ratio[static_cast<std::size_t>(k) % ratio.size()];
    return CellText(design::EvaluateSwingUp(cell));
  };
  const auto use = [&](long k, const std::string& text) { map.cells[static_cast<std::size_t>(k)] = CellFromText(text); };
  const bool here = items.Run(static_cast<long>(map.cells.size()), run, use, [&](long done, long total) {
    if (progress && (done % 20 == 0 || done == total)) progress(static_cast<int>(done), static_cast<int>(total), m.model);
  });
  map.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!here) return nullptr;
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
                                 {"capture_consistent", consistent}, {"threads", items.threads},
                                 {"wall_seconds", map.wall_seconds}}});
}

// The uncertainty of one cell of a verify study: m1, m2 within ±mass, c2 within ±c2, uniform.
Uncertainty CellUncertainty(const VerifySweep& v, double c2, double mass) {
  return ParseUncertainty(fmt::format("uncertainty: cell\nseed: {}\nplant:\n  m1: {{distribution: uniform, relative: {:.17g}}}\n"
                                      "  m2: {{distribution: uniform, relative: {:.17g}}}\n"
                                      "  c2: {{distribution: uniform, relative: {:.17g}}}\n",
                                      v.seed, mass, mass, c2),
                          "verify study");
}

// A verify study: one work item per (config, c2 error, mass error, sample), each the whole task
// through the runtime stack (study::RunSample, what study::Verify runs per sample).
nlohmann::json RunVerifyStudy(const Study& s, const std::filesystem::path& dir, Items& items, const Progress& progress,
                              StudyResult& result) {
  const VerifySweep& v = s.verify;
  struct Prepared {
    config::ControllerConfig config;
    model::Parameters plant;
    std::string plant_name;
    runtime::SupervisorOptions task;
    runtime::SimulatedRobotOptions robot;
  };
  std::vector<Prepared> configs;
  for (std::size_t c = 0; c < v.configs.size(); ++c) {
    const std::string field = fmt::format("parameters.configs[{}].file", c);
    Prepared p;
    p.config = config::LoadConfig(v.configs[c].file);
    // The robot's nominal model: the one a robust design recorded (its own is the compensated
    // one the law uses), else the config's (as `brachio verify` chooses).
    model::RobotModel plant = p.config.model;
    if (!p.config.provenance.nominal_robot.empty()) plant = LoadStudyModel(p.config.provenance.nominal_robot, s.source, field);
    p.plant = plant.parameters;
    p.plant_name = plant.name;
    p.task.start = v.configs[c].hanging ? runtime::TaskStart::kHanging : runtime::TaskStart::kCeiling;
    p.task.rungs = v.rungs;
    try {
      runtime::Supervisor check;  // a config the task cannot run is refused before any sample runs
      check.Configure(p.config, p.task);
    } catch (const InputError& e) {
      throw InputError(s.source, field, e.what());
    }
    p.robot = runtime::SimulatedRobotOptionsFor(p.config, plant, 1);
    configs.push_back(std::move(p));
  }
  std::vector<Uncertainty> cells;  // c2 outer, mass inner
  for (const double c2 : v.c2_errors) {
    for (const double mass : v.mass_errors) cells.push_back(CellUncertainty(v, c2, mass));
  }
  const long per_config = static_cast<long>(cells.size()) * v.samples;
  const long count = static_cast<long>(configs.size()) * per_config;
  // Every sample is drawn before anything runs: one that cannot be drawn is an input error.
  const auto draw = [&](long k) {
    const Prepared& p = configs[static_cast<std::size_t>(k / per_config)];
    const Uncertainty& u = cells[static_cast<std::size_t>((k % per_config) / v.samples)];
    const config::Kick* kick = p.config.swingup ? config::KickOf(*p.config.swingup) : nullptr;
    return DrawSample(u, v.first_sample + static_cast<std::uint64_t>(k % v.samples), p.plant, p.robot, kick);
  };
  for (long k = 0; k < count; ++k) (void)draw(k);
  // An item's text: its outcome's code and reason.
  const auto run = [&](long k) {
    const Prepared& p = configs[static_cast<std::size_t>(k / per_config)];
    const SampleOutcome o = RunSample(p.config, p.task, draw(k));
    return fmt::format("{} {}", o.success() ? 1 : 0, o.reason);
  };
  std::vector<char> success(static_cast<std::size_t>(count), 0);
  std::vector<std::string> reasons(static_cast<std::size_t>(count));
  const auto use = [&](long k, const std::string& text) {
    success[static_cast<std::size_t>(k)] = text.compare(0, 1, "1") == 0;
    reasons[static_cast<std::size_t>(k)] = text.size() > 2 ? text.substr(2) : "";
  };
  const bool here = items.Run(count, run, use, [&](long done, long total) {
    if (progress) progress(static_cast<int>(done), static_cast<int>(total), "samples");
  });
  if (!here) return nullptr;
  std::string csv = "config,c2_error,mass_error,samples,successes,p,ci_low,ci_high\n";
  nlohmann::json per_config_json = nlohmann::json::array();
  struct Row {
    std::string config;
    double c2, mass, p, low, high;
  };
  std::vector<Row> rows;
  for (std::size_t c = 0; c < configs.size(); ++c) {
    nlohmann::json failures = nlohmann::json::object();
    long config_successes = 0;
    for (std::size_t u = 0; u < cells.size(); ++u) {
      long successes = 0;
      for (long i = 0; i < v.samples; ++i) {
        const auto k = static_cast<std::size_t>(static_cast<long>(c) * per_config + static_cast<long>(u) * v.samples + i);
        if (success[k]) {
          ++successes;
        } else {
          failures[reasons[k]] = failures.value(reasons[k], 0L) + 1;
        }
      }
      config_successes += successes;
      const double c2 = v.c2_errors[u / v.mass_errors.size()], mass = v.mass_errors[u % v.mass_errors.size()];
      const Interval ci = WilsonInterval(successes, v.samples);
      const double probability = static_cast<double>(successes) / v.samples;
      csv += fmt::format("{},{},{},{},{},{},{},{}\n", v.configs[c].name, 100.0 * c2, 100.0 * mass, v.samples, successes,
                         probability, ci.low, ci.high);
      rows.push_back({v.configs[c].name, 100.0 * c2, 100.0 * mass, probability, ci.low, ci.high});
      result.points += v.samples;
      result.converged += v.samples;  // every task ran; success is the result, not a failure
    }
    per_config_json.push_back({{"config", v.configs[c].name}, {"file", v.configs[c].file},
                               {"start", v.configs[c].hanging ? "hanging" : "ceiling"},
                               {"robot_model", configs[c].plant_name}, {"samples", per_config},
                               {"successes", config_successes}, {"failures", failures}});
  }
  if (!s.plot.empty()) {
    // p against the c2 error: a colour per config, a dash per mass error.
    const std::string plot_path = (dir / s.plot).string();
    std::string script = io::TerminalFor(plot_path, "outputs.plot", 1150, 600) + "\nset output '@OUTPUT@'\n";
    script += "set grid lc rgb '#dddddd'\nset xlabel 'elbow Coulomb friction error c2, uniform ±s (%)'\n"
              "set ylabel 'probability of completing the task'\nset yrange [0:1.05]\nset key outside right top box\n";
    script += fmt::format("set xrange [-2:{}]\n",
                          100.0 * *std::max_element(v.c2_errors.begin(), v.c2_errors.end()) + 2.0);
    script += fmt::format("set title '{}: {} samples per point, 95 % Wilson intervals'\n", s.name, v.samples);
    const char* colours[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f"};
    std::string plot = "plot ";
    int block = 0;
    for (std::size_t c = 0; c < configs.size(); ++c) {
      for (std::size_t m = 0; m < v.mass_errors.size(); ++m, ++block) {
        script += fmt::format("$d{} << EOD\n", block);
        for (const Row& r : rows) {
          if (r.config == v.configs[c].name && r.mass == 100.0 * v.mass_errors[m]) {
            script += fmt::format("{} {} {} {}\n", r.c2, r.p, r.low, r.high);
          }
        }
        script += "EOD\n";
        plot += fmt::format("{}$d{} using 1:2:3:4 with yerrorlines lw 2 dt {} lc rgb '{}' title '{}, masses ±{} %'",
                            block ? ", " : "", block, 1 + m % 5, colours[c % 8], v.configs[c].name,
                            100.0 * v.mass_errors[m]);
      }
    }
    io::RunGnuplot(script + plot + "\n", plot_path);
    result.written.push_back(plot_path);
  }
  const std::string table_path = (dir / s.table).string();
  io::WriteFileAtomically(table_path, csv);
  result.written.push_back(table_path);
  return per_config_json;
}

}  // namespace

StudyWork EstimateWork(const Study& s) {
  StudyWork w;
  if (s.command == StudyKind::kMapSwingUp) {
    design::SwingUpProblem p;  // the horizon the map runs with (the default)
    w.rollouts = static_cast<long>(s.map.ke_count) * s.map.ratio_count;
    w.seconds = static_cast<double>(w.rollouts) * design::EstimatedRolloutSeconds(p) / std::max(1, s.map.threads);
  } else if (s.command == StudyKind::kVerify) {
    const VerifySweep& v = s.verify;
    w.rollouts = static_cast<long>(v.configs.size() * v.c2_errors.size() * v.mass_errors.size()) * v.samples;
    // About 1 ms a task on one thread (a ladder task; a swing-up from hanging takes longer).
    w.seconds = 1e-3 * static_cast<double>(w.rollouts) / std::max(1, v.threads);
  } else {
    // A ladder design is about 7 simulations of one swing, about 2 ms in all.
    w.rollouts = 7L * s.sweep.count * static_cast<long>(s.sweep.models.size());
    w.seconds = 2e-3 * s.sweep.count * static_cast<double>(s.sweep.models.size());
  }
  return w;
}

StudyResult RunStudy(const Study& s, const std::string& output_dir, const std::string& command_line,
                     const Progress& progress, int threads) {
  const bool writer = Place().rank == 0;  // under MPI the other ranks only run items
  std::error_code ec;
  const bool existed = std::filesystem::exists(output_dir, ec);
  const std::filesystem::path dir(output_dir);
  const std::string results_path = (dir / kResultsName).string();
  const bool had_results = std::filesystem::exists(results_path, ec);
  // What only rank 0 needs (gnuplot, a writable folder); every rank stops when it fails there
  // (none may be left waiting for it in a collective).
  std::string failed_path, failed_field, failed;
  if (writer && !s.plot.empty() && !io::GnuplotAvailable()) {
    failed_path = s.source, failed_field = "outputs.plot", failed = "gnuplot is not installed (Debian package gnuplot-nox)";
  } else if (writer) {
    std::filesystem::create_directories(output_dir, ec);
    if (ec || !std::filesystem::is_directory(output_dir)) failed_path = output_dir, failed = "cannot create the output folder: " + ec.message();
  }
  failed = FromRank0(failed);
  if (!failed.empty()) {
    failed_path = FromRank0(failed_path);
    failed_field = FromRank0(failed_field);
    throw InputError(failed_path, failed_field, failed);
  }
  const auto start = std::chrono::steady_clock::now();
  StudyResult result;
  const int file_threads = s.command == StudyKind::kMapSwingUp ? s.map.threads
                           : s.command == StudyKind::kVerify   ? s.verify.threads
                                                               : 1;
  Items items{s, results_path, threads > 0 ? threads : file_threads, result};
  nlohmann::json series;
  try {
    switch (s.command) {
      case StudyKind::kDesignLadder: series = RunLadder(s, dir, items, progress, result); break;
      case StudyKind::kMapSwingUp: series = RunMap(s, dir, items, progress, result); break;
      case StudyKind::kVerify: series = RunVerifyStudy(s, dir, items, progress, result); break;
    }
  } catch (...) {
    // A study that fails leaves nothing behind: not its outputs, nor a results file it started,
    // nor a folder it created. (A killed one runs none of this: its results file stays.)
    if (writer) {
      for (const auto& w : result.written) std::filesystem::remove(w, ec);
      if (!had_results) std::filesystem::remove(results_path, ec);
      if (!existed) std::filesystem::remove(output_dir, ec);
    }
    throw;
  }
  if (!writer) {
    result.gathered = false;
    return result;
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
      {"results", kResultsName},   {"resumed", result.resumed},
      {"ranks", Place().size},     {"threads", items.threads},
      {"points", result.points},   {"converged", result.converged},
      {"wall_seconds", result.wall_seconds}, {"series", series},
  };
  const std::string manifest_path = (dir / kManifestName).string();
  io::WriteFileAtomically(manifest_path, manifest.dump(2) + "\n");
  result.written.push_back(manifest_path);
  return result;
}

}  // namespace brachio::study
