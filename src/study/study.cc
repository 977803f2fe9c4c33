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
#include <type_traits>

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
#include "brachio/io/csv.h"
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

// --- the study file's fields ----------------------------------------------------------------------

namespace {

bool SafeFileName(const std::string& name) {
  return !name.empty() && name.find('/') == std::string::npos && name != "." && name != "..";
}

// An integer field: read as a dimensionless quantity, described with these bounds, and taken
// as an integer by WholeNumber.
struct IntegerRange {
  double lowest, highest;
  Bounds bounds() const { return Bounds::Between(lowest, highest); }
};
constexpr IntegerRange kGridCount{2, 10000};
constexpr IntegerRange kThreads{1, 256};
constexpr IntegerRange kSamples{1, 1000000};
constexpr IntegerRange kSampleIndex{0, 1e12};
constexpr IntegerRange kRungs{1, 1000};
// The most configs a verify study may compare.
constexpr std::size_t kMaxConfigs = 1000;

/// `value` as an integer in `range`; throws InputError(source, field, "X: expected an integer
/// from A to B") otherwise.
long WholeNumber(double value, IntegerRange range, const std::string& source, const std::string& field) {
  if (!(value >= range.lowest && value <= range.highest) || value != std::floor(value)) {
    throw InputError(source, field,
                     fmt::format("{}: expected an integer from {} to {}", FormatNumber(value),
                                 static_cast<long>(range.lowest), static_cast<long>(range.highest)));
  }
  return static_cast<long>(value);
}

// A sweep axis: `count` points from `from` to `to`, in `unit`.
struct GridFields {
  Unit unit = Unit::kDimensionless;
  double from = 0.0, to = 0.0, count = 0.0;

  template <class Self, class V>
  static void VisitFields(Self& g, V& v) {
    v.Quantity("from", g.from, g.unit, Bounds::Positive(), "first point");
    v.Quantity("to", g.to, g.unit, Bounds::Positive(), "last point, above from");
    v.Quantity("count", g.count, Unit::kDimensionless, kGridCount.bounds(), "points, an integer");
  }
};

// A design-ladder study's parameters (`models` is a list of model presets or YAML paths).
struct LadderFields {
  GridFields spacing{Unit::kMeter};
  std::string condition = LadderSweep{}.condition;

  template <class Self, class V>
  static void VisitFields(Self& f, V& v) {
    v.Group("spacing", "the bar spacings", [&] { GridFields::VisitFields(f.spacing, v); });
    v.Custom("models", "a list of model presets or YAML paths", "the robots swept");
    v.Text("condition", f.condition, "the ladder condition (design::ParseLadderCondition)", /*optional=*/true);
  }
};

// A map-swingup study's parameters.
struct MapFields {
  double spacing = MapSweep{}.spacing;
  std::string model;
  GridFields ke, energy_ratio;
  double kick_speed = MapSweep{}.kick_speed;
  double tolerance = MapSweep{}.tolerance;
  double threads = MapSweep{}.threads;

  template <class Self, class V>
  static void VisitFields(Self& f, V& v) {
    v.Quantity("spacing", f.spacing, Unit::kMeter, Bounds::Positive(), "the bar spacing");
    v.Text("model", f.model, "model preset or YAML path");
    v.Group("ke", "the energy gain's grid", [&] { GridFields::VisitFields(f.ke, v); });
    v.Group("energy_ratio", "the energy ratio's grid", [&] { GridFields::VisitFields(f.energy_ratio, v); });
    v.Quantity("kick_speed", f.kick_speed, Unit::kRadianPerSecond, Bounds::NonZero(), "the kick's elbow speed",
               /*optional=*/true);
    v.Quantity("tolerance", f.tolerance, Unit::kMeter, Bounds::PositiveUpTo(0.2), "capture tolerance",
               /*optional=*/true);
    v.Quantity("threads", f.threads, Unit::kDimensionless, kThreads.bounds(), "worker threads per process",
               /*optional=*/true);
  }
};

// One config of a verify study.
struct ConfigEntryFields {
  std::string name, file;
  runtime::StartPose start = runtime::StartPose::kCeiling;

  template <class Self, class V>
  static void VisitFields(Self& f, V& v) {
    v.Text("name", f.name, "its name in the table");
    v.Text("file", f.file, "the controller config's path");
    v.Choice("start", f.start, runtime::kStartPoseNames, "the task's start pose", /*optional=*/true);
  }
};

// A verify study's parameters (`c2_error` and `mass_error` are lists of fractions).
struct VerifyFields {
  std::vector<ConfigEntryFields> configs;
  double samples = 0.0;
  double first_sample = static_cast<double>(VerifySweep{}.first_sample);
  double rungs = VerifySweep{}.rungs;
  double seed = static_cast<double>(VerifySweep{}.seed);
  double threads = VerifySweep{}.threads;

  template <class Self, class V>
  static void VisitFields(Self& f, V& v) {
    v.List("configs", f.configs, 1, kMaxConfigs, "the controller configs verified");
    v.Custom("c2_error", "a list of 1 to 100 fractions from 0 to 90 %", "the joint-2 Coulomb friction errors");
    v.Custom("mass_error", "a list of 1 to 100 fractions from 0 to 90 %", "the mass errors");
    v.Quantity("samples", f.samples, Unit::kDimensionless, kSamples.bounds(), "per (config, c2 error, mass error)");
    v.Quantity("first_sample", f.first_sample, Unit::kDimensionless, kSampleIndex.bounds(), "sample indices from here",
               /*optional=*/true);
    v.Quantity("rungs", f.rungs, Unit::kDimensionless, kRungs.bounds(), "rungs of the task", /*optional=*/true);
    v.Quantity("seed", f.seed, Unit::kDimensionless, kSampleIndex.bounds(), "the uncertainty's seed",
               /*optional=*/true);
    v.Quantity("threads", f.threads, Unit::kDimensionless, kThreads.bounds(), "worker threads per process",
               /*optional=*/true);
  }
};

struct GridSpec {
  double from = 0.0, to = 0.0;
  int count = 0;
};

// A grid read by GridFields, checked: an integer count, 0 < from < to. `field` names it.
GridSpec ToGrid(const GridFields& f, const std::string& path, const std::string& field) {
  GridSpec g;
  g.count = static_cast<int>(WholeNumber(f.count, kGridCount, path, field + ".count"));
  g.from = f.from;
  g.to = f.to;
  if (!(g.to > g.from) || !(g.from > 0.0)) throw InputError(path, field, "expected 0 < from < to");
  return g;
}

model::RobotModel LoadStudyModel(const std::string& name, const std::string& path, const std::string& field) {
  try {
    return model::LoadModel(name);
  } catch (const InputError& e) {
    throw InputError(path, field, e.what());
  }
}

void ReadLadderSweep(const YAML::Node& params, const LadderFields& f, const std::string& path, LadderSweep& sweep) {
  const GridSpec grid = ToGrid(f.spacing, path, "parameters.spacing");
  yaml::CheckFields(f, path, "parameters.");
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
  sweep.condition = f.condition;
  design::ParseLadderCondition(sweep.condition, path + ": parameters.condition");
}

void ReadMapSweep(const MapFields& f, const std::string& path, MapSweep& map) {
  const GridSpec ke = ToGrid(f.ke, path, "parameters.ke");
  const GridSpec ratio = ToGrid(f.energy_ratio, path, "parameters.energy_ratio");
  map.threads = static_cast<int>(WholeNumber(f.threads, kThreads, path, "parameters.threads"));
  yaml::CheckFields(f, path, "parameters.");
  map.spacing = f.spacing;
  map.model = f.model;
  const model::RobotModel m = LoadStudyModel(map.model, path, "parameters.model");
  model::RequireReachable(m.parameters, map.spacing, path, "parameters.spacing");
  map.ke_from = ke.from, map.ke_to = ke.to, map.ke_count = ke.count;
  map.ratio_from = ratio.from, map.ratio_to = ratio.to, map.ratio_count = ratio.count;
  map.kick_speed = f.kick_speed;
  map.tolerance = f.tolerance;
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

// The configs read by VerifyFields, checked: names unique and plain, each file a controller config.
std::vector<VerifyStudyConfig> CheckVerifyConfigs(const std::vector<ConfigEntryFields>& configs, const std::string& path) {
  std::vector<VerifyStudyConfig> out;
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const std::string where = fmt::format("parameters.configs[{}]", i);
    const ConfigEntryFields& f = configs[i];
    VerifyStudyConfig c;
    c.name = f.name;
    if (c.name.find_first_of(",\"\n") != std::string::npos) throw InputError(path, where + ".name", "expected a name without commas or quotes");
    for (const auto& other : out) {
      if (other.name == c.name) throw InputError(path, where + ".name", fmt::format("'{}' is named twice", c.name));
    }
    c.file = f.file;
    c.start = f.start;
    try {
      (void)config::LoadConfig(c.file);  // it exists and is a config
    } catch (const InputError& e) {
      throw InputError(path, where + ".file", e.what());
    }
    out.push_back(std::move(c));
  }
  return out;
}

void ReadVerifySweep(const YAML::Node& params, const VerifyFields& f, const std::string& path, VerifySweep& v) {
  v.c2_errors = ReadErrors(params, "c2_error", path);
  v.mass_errors = ReadErrors(params, "mass_error", path);
  v.samples = static_cast<int>(WholeNumber(f.samples, kSamples, path, "parameters.samples"));
  v.first_sample =
      static_cast<std::uint64_t>(WholeNumber(f.first_sample, kSampleIndex, path, "parameters.first_sample"));
  v.rungs = static_cast<int>(WholeNumber(f.rungs, kRungs, path, "parameters.rungs"));
  v.seed = static_cast<std::uint64_t>(WholeNumber(f.seed, kSampleIndex, path, "parameters.seed"));
  v.threads = static_cast<int>(WholeNumber(f.threads, kThreads, path, "parameters.threads"));
  yaml::CheckFields(f, path, "parameters.");
  v.configs = CheckVerifyConfigs(f.configs, path);
}

// The parameters' fields of every kind (those of the study's command are read).
struct KindFields {
  LadderFields ladder;
  MapFields map;
  VerifyFields verify;
};

// The outputs' names: plain file names beside the manifest, none taking another's name.
void CheckOutputNames(const Study& s, const std::string& path) {
  if (!SafeFileName(s.name)) throw InputError(path, "study", "expected a plain name (it names the output folder)");
  if (!SafeFileName(s.table)) throw InputError(path, "outputs.table", "expected a plain file name (no folders)");
  // The output folder also holds the manifest; no output may take its name, nor another's.
  if (s.table == kManifestName) throw InputError(path, "outputs.table", "'manifest.json' is the study's manifest; name the table otherwise");
  if (s.plot == kManifestName) throw InputError(path, "outputs.plot", "'manifest.json' is the study's manifest; name the plot otherwise");
  if (!s.plot.empty() && s.plot == s.table) throw InputError(path, "outputs.plot", "the plot and the table need two names");
  if (!s.plot.empty()) {
    if (!SafeFileName(s.plot)) throw InputError(path, "outputs.plot", "expected a plain file name (no folders)");
    io::TerminalFor(s.plot, path + ": outputs.plot");
  }
}

}  // namespace

Study LoadStudy(const std::string& path) {
  return ParseStudy(yaml::ReadFileText(path, "study"), path);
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
  // The header's fields and the command's parameters; without a command, no parameters are
  // read (the missing command is reported once the keys are checked).
  KindFields params;
  {
    yaml::FieldReader reader(root, path, "");
    Study::VisitFields(s, reader);
    if (!root["command"]) {
      reader.Allow("parameters");
    } else {
      reader.Group("parameters", "what each point runs with", [&] {
        switch (s.command) {
          case StudyKind::kDesignLadder: LadderFields::VisitFields(params.ladder, reader); break;
          case StudyKind::kMapSwingUp: MapFields::VisitFields(params.map, reader); break;
          case StudyKind::kVerify: VerifyFields::VisitFields(params.verify, reader); break;
        }
      });
    }
    reader.Finish();
  }
  const YAML::Node parameters = root["parameters"];
  switch (s.command) {
    case StudyKind::kDesignLadder: ReadLadderSweep(parameters, params.ladder, path, s.sweep); break;
    case StudyKind::kMapSwingUp: ReadMapSweep(params.map, path, s.map); break;
    case StudyKind::kVerify: ReadVerifySweep(parameters, params.verify, path, s.verify); break;
  }
  CheckOutputNames(s, path);
  return s;
}

// --- the study kinds --------------------------------------------------------------------------------

namespace {

std::string ParametersText(const model::Parameters& p) { return model::ParametersKey(p); }

// A number as text that reads back to the same double ("nan" included).
double Number(std::istringstream& in) {
  std::string word;
  in >> word;
  return std::strtod(word.c_str(), nullptr);
}

// `count` points from `from` to `to`, evenly spaced.
std::vector<double> GridPoints(double from, double to, int count) {
  std::vector<double> points;
  for (int i = 0; i < count; ++i) points.push_back(from + (to - from) * i / (count - 1));
  return points;
}

// What one kind of study supplies to the runner (RunKind): its work items, how one is computed
// and taken back, and what the results become (the manifest's series, the table, the figure).
// The runner resumes, distributes and writes; a kind never touches the results file.
class StudyRun {
 public:
  explicit StudyRun(const Study& study) : study_(study) {}
  virtual ~StudyRun() = default;

  /// The study file's threads per process (1 when it has none).
  virtual int FileThreads() const { return 1; }
  /// The rollouts the study asks for and about how long they take (EstimateWork).
  virtual StudyWork Work() const = 0;
  /// What the results file's header hashes besides the study file's text: what the file names
  /// (a model named by a path, a config file can change under the same text).
  virtual std::string NamedInputs() const = 0;
  /// Loads and checks what the items need (InputError naming the study file's field) and
  /// returns how many work items there are.
  virtual long Prepare() = 0;
  /// Item i's result as one line of text (on worker threads, concurrently).
  virtual std::string Run(long i) const = 0;
  /// Takes item i's text on rank 0 (those from the results file first).
  virtual void Use(long i, const std::string& text) = 0;
  /// Shows `done` of `total` items (the resumed ones included).
  virtual void ShowProgress(const Progress& progress, long done, long total) const = 0;
  /// Once every item is in: adds the points and the converged ones to `result` and returns the
  /// manifest's per-series records. `threads` is what the items ran on per process.
  virtual nlohmann::json Gather(StudyResult& result, int threads) = 0;
  /// Writes the figure to `path` (gnuplot).
  virtual void WritePlot(const std::string& path) const = 0;
  /// The table's CSV text.
  virtual std::string Table() const = 0;

 protected:
  const Study& study_;
};

// The ω(d) families of a design-ladder study. One work item per model (continuation: each
// spacing starts from the last converged ω, so a model's spacings run in order).
class LadderRun final : public StudyRun {
 public:
  using StudyRun::StudyRun;

  StudyWork Work() const override {
    // A ladder design is about 7 simulations of one swing, about 2 ms in all.
    const LadderSweep& s = study_.sweep;
    return {7L * s.count * static_cast<long>(s.models.size()), 2e-3 * s.count * static_cast<double>(s.models.size()),
            "parameters.spacing.count * parameters.models"};
  }

  std::string NamedInputs() const override {
    std::string key;
    for (const std::string& name : study_.sweep.models) key += ParametersText(model::LoadModel(name).parameters) + "\n";
    return key;
  }

  long Prepare() override {
    const LadderSweep& s = study_.sweep;
    spacings_ = GridPoints(s.spacing_from, s.spacing_to, s.count);
    const std::size_t n = s.models.size();
    series_.assign(n, {});
    converged_.assign(n, 0);
    seconds_.assign(n, 0.0);
    sources_.assign(n, "");
    for (std::size_t k = 0; k < n; ++k) {
      const model::RobotModel m = model::LoadModel(s.models[k]);
      sources_[k] = m.source;
      series_[k].name = m.name;
      series_[k].table.columns = design::FamilyColumns();
    }
    return static_cast<long>(n);
  }

  // A model's family as text: its rows' numbers with round-trip precision.
  std::string Run(long k) const override {
    const model::RobotModel m = model::LoadModel(study_.sweep.models[static_cast<std::size_t>(k)]);
    const design::LadderProblem problem =
        design::LadderProblemFor(m, 0.0, design::ParseLadderCondition(study_.sweep.condition, "condition"));
    const std::vector<design::LadderDesign> designs =
        design::DesignLadderFamily(problem, spacings_, design::LadderOptions{});
    int converged = 0;
    double seconds = 0.0;
    std::string rows;
    for (std::size_t i = 0; i < designs.size(); ++i) {
      converged += designs[i].report.converged() ? 1 : 0;
      seconds += designs[i].report.solve_seconds;
      for (const double v : design::FamilyRow(designs[i], spacings_[i])) rows += fmt::format(" {:.17g}", v);
    }
    return fmt::format("{} {:.17g}{}", converged, seconds, rows);
  }

  void Use(long k, const std::string& text) override {
    const auto i = static_cast<std::size_t>(k);
    std::istringstream in(text);
    in >> converged_[i];
    seconds_[i] = Number(in);
    series_[i].table.rows.assign(spacings_.size(), std::vector<double>(design::FamilyColumns().size()));
    for (auto& row : series_[i].table.rows) {
      for (double& v : row) v = Number(in);
    }
  }

  void ShowProgress(const Progress& progress, long done, long total) const override {
    progress(static_cast<int>(done), static_cast<int>(total), "models");
  }

  nlohmann::json Gather(StudyResult& result, int) override {
    nlohmann::json per_model = nlohmann::json::array();
    for (std::size_t k = 0; k < series_.size(); ++k) {
      result.points += static_cast<int>(spacings_.size());
      result.converged += converged_[k];
      per_model.push_back({{"model", series_[k].name}, {"source", sources_[k]}, {"spacings", spacings_.size()},
                           {"converged", converged_[k]}, {"solve_seconds", seconds_[k]}});
    }
    return per_model;
  }

  void WritePlot(const std::string& path) const override {
    design::PlotFamily(series_, path, fmt::format("{}: ladder omega against bar spacing ({} condition)", study_.name,
                                                  study_.sweep.condition));
  }

  std::string Table() const override {
    std::string csv = "model";
    for (const auto& c : design::FamilyColumns()) csv += "," + c;
    csv += "\n";
    for (const design::FamilySeries& s : series_) {
      for (const auto& row : s.table.rows) {
        csv += s.name;
        for (const double v : row) csv += fmt::format(",{}", v);
        csv += "\n";
      }
    }
    return csv;
  }

 private:
  std::vector<double> spacings_;
  std::vector<design::FamilySeries> series_;
  std::vector<int> converged_;
  std::vector<double> seconds_;
  std::vector<std::string> sources_;
};

// A swing-up capture map: ω from the ladder design for the spacing, one work item per cell
// (row-major, ke outer), each evaluation as text.
class MapRun final : public StudyRun {
 public:
  using StudyRun::StudyRun;

  int FileThreads() const override { return study_.map.threads; }

  StudyWork Work() const override {
    design::SwingUpProblem p;  // the horizon the map runs with (the default)
    const long rollouts = static_cast<long>(study_.map.ke_count) * study_.map.ratio_count;
    return {rollouts, static_cast<double>(rollouts) * design::EstimatedRolloutSeconds(p) / std::max(1, study_.map.threads),
            "parameters.ke.count * parameters.energy_ratio.count"};
  }

  std::string NamedInputs() const override {
    return ParametersText(model::LoadModel(study_.map.model).parameters) + "\n";
  }

  long Prepare() override {
    const MapSweep& m = study_.map;
    robot_ = model::LoadModel(m.model);
    const design::LadderDesign ld = design::DesignSwingUpLadder(robot_, robot_, m.spacing);
    if (!ld.report.converged()) {
      throw InputError(study_.source, "parameters.spacing", "no ladder omega for this spacing: " + ld.report.message);
    }
    problem_ = design::SwingUpProblemFor(robot_, m.spacing, ld.omega);
    problem_.kick.speed = m.kick_speed;
    problem_.tolerance = m.tolerance;
    map_.ke = GridPoints(m.ke_from, m.ke_to, m.ke_count);
    map_.energy_ratio = GridPoints(m.ratio_from, m.ratio_to, m.ratio_count);
    map_.cells.resize(map_.ke.size() * map_.energy_ratio.size());
    start_ = std::chrono::steady_clock::now();
    return static_cast<long>(map_.cells.size());
  }

  std::string Run(long k) const override {
    design::SwingUpProblem cell = problem_;
    cell.ke = map_.ke[static_cast<std::size_t>(k) / map_.energy_ratio.size()];
    cell.energy_ratio = map_.energy_ratio[static_cast<std::size_t>(k) % map_.energy_ratio.size()];
    return CellText(design::EvaluateSwingUp(cell));
  }

  void Use(long k, const std::string& text) override { map_.cells[static_cast<std::size_t>(k)] = CellFromText(text); }

  void ShowProgress(const Progress& progress, long done, long total) const override {
    progress(static_cast<int>(done), static_cast<int>(total), study_.map.model);  // at most every 50 ms (RunItems)
  }

  nlohmann::json Gather(StudyResult& result, int threads) override {
    map_.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    result.points = static_cast<int>(map_.cells.size());
    int consistent = 0;
    for (const auto& c : map_.cells) consistent += c.capture_consistent;
    result.converged = result.points;  // every rollout ran; capture is the result, not a failure
    return nlohmann::json::array({{{"model", robot_.name}, {"omega", problem_.omega}, {"rollouts", map_.cells.size()},
                                   {"capture_consistent", consistent}, {"threads", threads},
                                   {"wall_seconds", map_.wall_seconds}}});
  }

  void WritePlot(const std::string& path) const override {
    const std::string title = fmt::format("{}: {} at d = {} m, omega {:.4f} rad/s, kick {} rad/s", study_.name,
                                          robot_.name, study_.map.spacing, problem_.omega, study_.map.kick_speed);
    design::PlotCaptureMap(map_, path, title);
  }

  std::string Table() const override { return io::ToCsv(design::CaptureMapTable(map_)); }

 private:
  model::RobotModel robot_;
  design::SwingUpProblem problem_;
  design::CaptureMap map_;
  std::chrono::steady_clock::time_point start_;
};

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
class VerifyRun final : public StudyRun {
 public:
  using StudyRun::StudyRun;

  int FileThreads() const override { return study_.verify.threads; }

  StudyWork Work() const override {
    const VerifySweep& v = study_.verify;
    const long rollouts = static_cast<long>(v.configs.size() * v.c2_errors.size() * v.mass_errors.size()) * v.samples;
    // About 1 ms a task on one thread (a ladder task; a swing-up from hanging takes longer).
    return {rollouts, 1e-3 * static_cast<double>(rollouts) / std::max(1, v.threads),
            "parameters.configs * parameters.c2_error * parameters.mass_error * parameters.samples"};
  }

  std::string NamedInputs() const override {
    std::string key;
    for (const VerifyStudyConfig& c : study_.verify.configs) {
      key += config::ConfigToYaml(config::LoadConfig(c.file)) + "\n";
    }
    return key;
  }

  long Prepare() override {
    const VerifySweep& v = study_.verify;
    for (std::size_t c = 0; c < v.configs.size(); ++c) configs_.push_back(PrepareConfig(c));
    for (const double c2 : v.c2_errors) {  // c2 outer, mass inner
      for (const double mass : v.mass_errors) cells_.push_back(CellUncertainty(v, c2, mass));
    }
    per_config_ = static_cast<long>(cells_.size()) * v.samples;
    const long count = static_cast<long>(configs_.size()) * per_config_;
    // A distribution that cannot be drawn is an input error before anything runs: the first
    // samples of each config and cell are drawn here (each is drawn again when a thread takes it).
    for (long cell = 0; cell < count / v.samples; ++cell) {
      for (long i = 0; i < std::min<long>(v.samples, 16); ++i) (void)Draw(cell * v.samples + i);
    }
    successes_.assign(configs_.size() * cells_.size(), 0);
    failures_.assign(configs_.size(), nlohmann::json::object());
    return count;
  }

  // An item's text: its outcome's code and reason.
  std::string Run(long k) const override {
    const Prepared& p = configs_[static_cast<std::size_t>(k / per_config_)];
    const SampleOutcome o = RunSample(p.config, p.task, Draw(k));
    return fmt::format("{} {}", o.success() ? 1 : 0, o.reason);
  }

  // Counted per (config, cell): no item is kept.
  void Use(long k, const std::string& text) override {
    if (text.compare(0, 1, "1") == 0) {
      ++successes_[static_cast<std::size_t>(k / study_.verify.samples)];
      return;
    }
    nlohmann::json& failures = failures_[static_cast<std::size_t>(k / per_config_)];
    const std::string reason = text.size() > 2 ? text.substr(2) : "";
    failures[reason] = failures.value(reason, 0L) + 1;
  }

  void ShowProgress(const Progress& progress, long done, long total) const override {
    progress(static_cast<int>(done), static_cast<int>(total), "samples");
  }

  nlohmann::json Gather(StudyResult& result, int) override;
  void WritePlot(const std::string& path) const override;
  std::string Table() const override;

 private:
  struct Prepared {
    config::ControllerConfig config;
    model::Parameters plant;
    std::optional<model::Parameters> plant_b;  // the robot with arm B on the pivot, for arms that differ
    std::string plant_name;
    runtime::SupervisorOptions task;
    runtime::SimulatedRobotOptions robot;
  };
  // One row of the table: a (config, c2 error, mass error) cell.
  struct Row {
    std::string config;
    double c2, mass;  // %
    long successes;
    double p, low, high;
  };

  Prepared PrepareConfig(std::size_t c) const;

  // Sample k: its config's robot drawn from its cell's uncertainty.
  Sample Draw(long k) const {
    const VerifySweep& v = study_.verify;
    const Prepared& p = configs_[static_cast<std::size_t>(k / per_config_)];
    const Uncertainty& u = cells_[static_cast<std::size_t>((k % per_config_) / v.samples)];
    const config::Kick* kick = p.config.swingup ? config::KickOf(*p.config.swingup) : nullptr;
    return DrawSample(u, v.first_sample + static_cast<std::uint64_t>(k % v.samples), p.plant, p.robot, kick,
                      p.plant_b ? &*p.plant_b : nullptr);
  }

  std::vector<Prepared> configs_;
  std::vector<Uncertainty> cells_;  // c2 outer, mass inner
  long per_config_ = 0;
  std::vector<long> successes_;            // per (config, cell), config outer
  std::vector<nlohmann::json> failures_;  // per config: reason → count
  std::vector<Row> rows_;
};

// Config c, loaded, its robot's nominal model chosen, and checked to run the task.
VerifyRun::Prepared VerifyRun::PrepareConfig(std::size_t c) const {
  const VerifySweep& v = study_.verify;
  const std::string field = fmt::format("parameters.configs[{}].file", c);
  Prepared p;
  p.config = config::LoadConfig(v.configs[c].file);
  // The robot's nominal model: the one a robust design recorded (its own is the compensated
  // one the law uses), else the config's (as `brachio verify` chooses).
  model::RobotModel plant = p.config.model;
  if (!p.config.provenance.nominal_robot.empty()) {
    plant = LoadStudyModel(p.config.provenance.nominal_robot, study_.source, field);
  }
  p.plant = plant.parameters;
  p.plant_b = plant.pivot_b;
  p.plant_name = plant.name;
  p.task.start = v.configs[c].start;
  p.task.rungs = v.rungs;
  try {
    runtime::Supervisor check;  // a config the task cannot run is refused before any sample runs
    check.Configure(p.config, p.task);
    runtime::RequirePlantFits(p.config, p.task.rungs, plant, plant.name);  // nor a robot that cannot reach its bars
  } catch (const InputError& e) {
    throw InputError(study_.source, field, e.what());
  }
  p.robot = runtime::SimulatedRobotOptionsFor(p.config, plant, 1);
  return p;
}

nlohmann::json VerifyRun::Gather(StudyResult& result, int) {
  const VerifySweep& v = study_.verify;
  nlohmann::json per_config_json = nlohmann::json::array();
  for (std::size_t c = 0; c < configs_.size(); ++c) {
    long config_successes = 0;
    for (std::size_t u = 0; u < cells_.size(); ++u) {
      const long successes = successes_[c * cells_.size() + u];
      config_successes += successes;
      const double c2 = v.c2_errors[u / v.mass_errors.size()], mass = v.mass_errors[u % v.mass_errors.size()];
      const Interval ci = WilsonInterval(successes, v.samples);
      const double probability = static_cast<double>(successes) / v.samples;
      rows_.push_back({v.configs[c].name, 100.0 * c2, 100.0 * mass, successes, probability, ci.low, ci.high});
      result.points += v.samples;
      result.converged += v.samples;  // every task ran; success is the result, not a failure
    }
    per_config_json.push_back({{"config", v.configs[c].name}, {"file", v.configs[c].file},
                               {"start", NameOf(v.configs[c].start)},
                               {"robot_model", configs_[c].plant_name}, {"samples", per_config_},
                               {"successes", config_successes}, {"failures", failures_[c]}});
  }
  return per_config_json;
}

std::string VerifyRun::Table() const {
  std::string csv = "config,c2_error,mass_error,samples,successes,p,ci_low,ci_high\n";
  for (const Row& r : rows_) {
    csv += fmt::format("{},{},{},{},{},{},{},{}\n", r.config, r.c2, r.mass, study_.verify.samples, r.successes, r.p,
                       r.low, r.high);
  }
  return csv;
}

// p against the c2 error: a colour per config, a dash per mass error.
void VerifyRun::WritePlot(const std::string& path) const {
  const VerifySweep& v = study_.verify;
  std::string script = io::TerminalFor(path, "outputs.plot", 1150, 600) + "\nset output '@OUTPUT@'\n";
  script += "set grid lc rgb '#dddddd'\nset xlabel 'elbow Coulomb friction error c2, uniform ±s (%)'\n"
            "set ylabel 'probability of completing the task'\nset yrange [0:1.05]\nset key outside right top box\n";
  script += fmt::format("set xrange [-2:{}]\n",
                        100.0 * *std::max_element(v.c2_errors.begin(), v.c2_errors.end()) + 2.0);
  script += fmt::format("set title '{}: {} samples per point, 95 % Wilson intervals'\n", study_.name, v.samples);
  const char* colours[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f"};
  std::string plot = "plot ";
  int block = 0;
  for (std::size_t c = 0; c < configs_.size(); ++c) {
    for (std::size_t m = 0; m < v.mass_errors.size(); ++m, ++block) {
      script += fmt::format("$d{} << EOD\n", block);
      for (const Row& r : rows_) {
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
  io::RunGnuplot(script + plot + "\n", path);
}

std::unique_ptr<StudyRun> MakeStudyRun(const Study& s) {
  switch (s.command) {
    case StudyKind::kDesignLadder: return std::make_unique<LadderRun>(s);
    case StudyKind::kMapSwingUp: return std::make_unique<MapRun>(s);
    case StudyKind::kVerify: return std::make_unique<VerifyRun>(s);
  }
  return nullptr;
}

// --- the runner -------------------------------------------------------------------------------------

// A study's work items on the threads and ranks, resumed from and appended to its results file,
// then on rank 0 its figure (first: it can still fail, and then no table is left) and its table.
// Returns the manifest's series (null on MPI ranks other than 0).
nlohmann::json RunKind(StudyRun& kind, const Study& s, const std::filesystem::path& dir, int threads,
                       const Progress& progress, const WorkHooks& hooks, StudyResult& result) {
  const long count = kind.Prepare();
  ResultsSpec file;
  file.path = (dir / kResultsName).string();
  file.header = ResultsHeader("study", s.text + "\n" + kind.NamedInputs());
  file.inputs = "the study file or what it names";
  file.other = "another study";
  file.remedy = "remove it or choose another output folder";
  result.items = count;
  result.work = RunResumable(
      count, threads, file, [&](long i) { return kind.Run(i); },
      [&](long i, const std::string& text) { kind.Use(i, text); },
      [&](long done, long total) {
        if (progress) kind.ShowProgress(progress, done, total);
      },
      hooks);
  if (!result.work.here || result.work.stopped()) return nullptr;  // stopped: the results file is all it leaves
  nlohmann::json series = kind.Gather(result, threads);
  if (!s.plot.empty()) {
    const std::string plot_path = (dir / s.plot).string();
    kind.WritePlot(plot_path);
    result.written.push_back(plot_path);
  }
  const std::string table_path = (dir / s.table).string();
  io::WriteFileAtomically(table_path, kind.Table());
  result.written.push_back(table_path);
  return series;
}

// What only rank 0 needs before a study runs (gnuplot, a writable folder, the lock on its
// results file); every rank throws the same InputError when it fails there (none may be left
// waiting for it in a collective). `created`: rank 0 made the folder. The lock is held (on rank
// 0) for the whole study (the results file is made, empty, to hold it): a second study into the
// folder is refused before it touches anything.
io::OutputLock RequireOutputFolder(const Study& s, const std::string& output_dir, bool& created) {
  std::error_code ec;
  std::string failed_path, failed_field, failed;
  io::OutputLock lock;
  created = false;
  if (output_dir == "-") {
    throw InputError("--output", "", "'-': a study writes a folder (its table, figure, results and manifest); name a folder");
  }
  if (Place().rank == 0 && !s.plot.empty() && !io::GnuplotAvailable()) {
    failed_path = s.source, failed_field = "outputs.plot", failed = "gnuplot is not installed (Debian package gnuplot-nox)";
  } else if (Place().rank == 0) {
    created = std::filesystem::create_directories(output_dir, ec);
    if (ec || !std::filesystem::is_directory(output_dir)) {
      failed_path = output_dir, failed = "cannot create the output folder: " + ec.message();
    } else {
      const std::string results_path = (std::filesystem::path(output_dir) / kResultsName).string();
      try {
        lock = io::OutputLock(results_path, /*create=*/true);
      } catch (const InputError& e) {
        failed_path = e.source(), failed = e.message();
        if (created) std::filesystem::remove(output_dir, ec);  // only while empty: never another study's
      }
    }
  }
  failed = FromRank0(failed);
  if (!failed.empty()) {
    failed_path = FromRank0(failed_path);
    failed_field = FromRank0(failed_field);
    throw InputError(failed_path, failed_field, failed);
  }
  return lock;
}

// Writes the manifest (what produced the outputs) into `dir`.
void WriteManifest(const Study& s, const std::filesystem::path& dir, const std::string& command_line, int threads,
                   const nlohmann::json& series, StudyResult& result) {
  const config::Provenance provenance = config::MakeProvenance(command_line);
  nlohmann::json outputs = nlohmann::json::array();
  for (const auto& w : result.written) outputs.push_back(std::filesystem::path(w).filename().string());
  const nlohmann::json manifest = {
      {"study", s.name},           {"description", s.description},
      {"study_file", s.source},    {"study_text", s.text},
      {"command_kind", StudyKindName(s.command)}, {"tool", provenance.tool},
      {"git_revision", provenance.git_revision}, {"created", provenance.created},
      {"command", command_line},   {"outputs", outputs},
      {"results", kResultsName},   {"resumed", result.work.resumed},
      {"ranks", Place().size},     {"threads", threads},
      {"points", result.points},   {"converged", result.converged},
      {"wall_seconds", result.wall_seconds}, {"series", series},
  };
  const std::string manifest_path = (dir / kManifestName).string();
  io::WriteFileAtomically(manifest_path, manifest.dump(2) + "\n");
  result.written.push_back(manifest_path);
}

}  // namespace

StudyWork EstimateWork(const Study& s) { return MakeStudyRun(s)->Work(); }

StudyResult RunStudy(const Study& s, const std::string& output_dir, const std::string& command_line,
                     const Progress& progress, int threads, const WorkHooks& hooks) {
  const bool writer = Place().rank == 0;  // under MPI the other ranks only run items
  std::error_code ec;
  const std::filesystem::path dir(output_dir);
  const std::string results_path = (dir / kResultsName).string();
  bool created = false;
  io::OutputLock lock = RequireOutputFolder(s, output_dir, created);
  const bool had_results = !lock.created();  // made by the lock (on rank 0) when new: no other study's
  const auto start = std::chrono::steady_clock::now();
  const std::unique_ptr<StudyRun> kind = MakeStudyRun(s);
  const int item_threads = threads > 0 ? threads : kind->FileThreads();
  StudyResult result;
  nlohmann::json series;
  try {
    series = RunKind(*kind, s, dir, item_threads, progress, hooks, result);
  } catch (...) {
    // A study that fails leaves nothing behind: not its outputs, nor a results file it started,
    // nor a folder it created. (A killed one runs none of this: its results file stays; so does
    // one the disk filled, which holds whole lines to resume from.)
    const bool resumable = [] {
      try {
        throw;
      } catch (const io::OutputLost&) {
        return true;
      } catch (...) {
        return false;
      }
    }();
    if (writer) {
      for (const auto& w : result.written) std::filesystem::remove(w, ec);
      if (!had_results && !resumable) std::filesystem::remove(results_path, ec);
      lock = io::OutputLock();
      if (created) std::filesystem::remove(output_dir, ec);  // only while empty
    }
    throw;
  }
  if (!writer || result.work.stopped()) return result;
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WriteManifest(s, dir, command_line, item_threads, series, result);
  return result;
}

std::string StudyFormatReference() {
  // The header, then each command's parameters.
  const Study s;
  const KindFields params;
  yaml::FieldDoc doc;
  Study::VisitFields(s, doc);
  doc.Group("parameters", "command design-ladder", [&] { LadderFields::VisitFields(params.ladder, doc); });
  doc.Group("parameters", "command map-swingup", [&] { MapFields::VisitFields(params.map, doc); });
  doc.Group("parameters", "command verify", [&] { VerifyFields::VisitFields(params.verify, doc); });
  return yaml::ReferenceTable(doc.Rows());
}

}  // namespace brachio::study
