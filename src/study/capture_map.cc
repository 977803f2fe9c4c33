#include "brachio/study/capture_map.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <sstream>
#include <string>

#include "brachio/study/distributed.h"

namespace brachio::study {
namespace {

std::string Serialize(const design::SwingUpEvaluation& e) {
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

design::SwingUpEvaluation Deserialize(const std::string& text) {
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

}  // namespace

design::CaptureMap EvaluateCaptureMapDistributed(const design::SwingUpProblem& base, const std::vector<double>& ke,
                                                 const std::vector<double>& energy_ratio, int threads,
                                                 const design::MapProgress& progress, bool* gathered) {
  const auto start = std::chrono::steady_clock::now();
  design::CaptureMap map;
  map.ke = ke;
  map.energy_ratio = energy_ratio;
  const long total = static_cast<long>(ke.size() * energy_ratio.size());
  std::vector<design::SwingUpEvaluation> cells(static_cast<std::size_t>(total));
  const bool here = RunItems(
      total, threads,
      [&](long k) {
        design::SwingUpProblem p = base;
        p.ke = ke[static_cast<std::size_t>(k) / energy_ratio.size()];
        p.energy_ratio = energy_ratio[static_cast<std::size_t>(k) % energy_ratio.size()];
        return Serialize(design::EvaluateSwingUp(p));
      },
      [&](long k, const std::string& bytes) { cells[static_cast<std::size_t>(k)] = Deserialize(bytes); },
      progress ? std::function<void(long, long)>([&](long done, long n) {
        progress(static_cast<std::size_t>(done), static_cast<std::size_t>(n));
      })
               : std::function<void(long, long)>());
  if (gathered) *gathered = here;
  if (here) map.cells = std::move(cells);
  map.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return map;
}

}  // namespace brachio::study
