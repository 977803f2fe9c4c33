#include "brachio/study/capture_map.h"

#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <cstdlib>
#include <sstream>
#include <string>

#include "brachio/study/distributed.h"
#include "brachio/study/results_file.h"

namespace brachio::study {
namespace {

std::string SerializeCell(const design::SwingUpEvaluation& e) {
  return fmt::format("{} {} {} {:.17g} {} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {} {} {} {:.17g} {} {}", e.ok ? 1 : 0,
                     e.captured ? 1 : 0, e.capture_consistent ? 1 : 0, e.capture_time, e.side, e.swings, e.min_miss,
                     e.min_miss_time, e.capture_speed, e.peak_voltage, e.peak_elbow_speed, e.voltage_exceeded ? 1 : 0,
                     e.elbow_speed_exceeded ? 1 : 0, e.joint_limit_reached ? 1 : 0, e.t_end, e.steps, e.message);
}

// strtod reads what {:.17g} writes, "nan" and "inf" included.
double Number(std::istringstream& in) {
  std::string word;
  in >> word;
  return std::strtod(word.c_str(), nullptr);
}

design::SwingUpEvaluation DeserializeCell(const std::string& text) {
  design::SwingUpEvaluation e;
  std::istringstream in(text);
  int ok = 0, captured = 0, consistent = 0, voltage = 0, speed = 0, limit = 0;
  in >> ok >> captured >> consistent;
  e.capture_time = Number(in);
  in >> e.side >> e.swings;
  e.min_miss = Number(in);
  e.min_miss_time = Number(in);
  e.capture_speed = Number(in);
  e.peak_voltage = Number(in);
  e.peak_elbow_speed = Number(in);
  in >> voltage >> speed >> limit;
  e.t_end = Number(in);
  in >> e.steps;
  in.get();
  std::getline(in, e.message);
  e.ok = ok != 0;
  e.captured = captured != 0;
  e.capture_consistent = consistent != 0;
  e.voltage_exceeded = voltage != 0;
  e.elbow_speed_exceeded = speed != 0;
  e.joint_limit_reached = limit != 0;
  return e;
}

std::string Parameters(const model::Parameters& p) { return model::ParametersKey(p); }

// What a map's results file hashes: every field of the problem a cell's evaluation reads, and the grids.
std::string Key(const design::SwingUpProblem& b, const std::vector<double>& ke, const std::vector<double>& ratio) {
  std::string key = fmt::format("{}\n{}\n{:.17g} {:.17g} {:.17g}\n{:.17g} {:.17g} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {} "
                                "{:.17g} {:.17g} {:.17g}\n",
                                Parameters(b.plant), Parameters(b.controller), b.limits.voltage, b.limits.elbow_speed,
                                b.limits.theta2, b.spacing, b.omega, static_cast<int>(b.pumping), b.kick.speed, b.kick.voltage,
                                b.kick.duration, b.tolerance, b.horizon, static_cast<int>(b.side), b.rtol, b.output_rate,
                                b.limit_margin);
  for (double v : ke) key += fmt::format("{:.17g} ", v);
  key += "\n";
  for (double v : ratio) key += fmt::format("{:.17g} ", v);
  return key;
}

}  // namespace

std::string CellText(const design::SwingUpEvaluation& e) { return SerializeCell(e); }
design::SwingUpEvaluation CellFromText(const std::string& text) { return DeserializeCell(text); }

design::CaptureMap EvaluateCaptureMapDistributed(const design::SwingUpProblem& base, const std::vector<double>& ke,
                                                 const std::vector<double>& energy_ratio, int threads,
                                                 const design::MapProgress& progress, const std::string& results_path,
                                                 const WorkHooks& hooks, WorkEnd* end) {
  const auto start = std::chrono::steady_clock::now();
  design::CaptureMap map;
  map.ke = ke;
  map.energy_ratio = energy_ratio;
  const long total = static_cast<long>(ke.size() * energy_ratio.size());
  std::vector<design::SwingUpEvaluation> cells(static_cast<std::size_t>(total));
  ResultsSpec file;
  if (!results_path.empty()) {
    file.path = results_path;
    file.header = ResultsHeader("capture map", Key(base, ke, energy_ratio));
    file.inputs = "the model, the problem or the grids";
  }
  const WorkEnd work = RunResumable(
      total, threads, file,
      [&](long i) {
        const auto k = static_cast<std::size_t>(i);
        design::SwingUpProblem p = base;
        p.ke = ke[k / energy_ratio.size()];
        p.energy_ratio = energy_ratio[k % energy_ratio.size()];
        return SerializeCell(design::EvaluateSwingUp(p));
      },
      [&](long i, const std::string& bytes) { cells[static_cast<std::size_t>(i)] = DeserializeCell(bytes); },
      progress ? std::function<void(long, long)>([&](long done, long count) {
        progress(static_cast<std::size_t>(done), static_cast<std::size_t>(count));
      })
               : std::function<void(long, long)>(),
      hooks);
  if (end) *end = work;
  if (work.here && !work.stopped()) map.cells = std::move(cells);
  map.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return map;
}

}  // namespace brachio::study
