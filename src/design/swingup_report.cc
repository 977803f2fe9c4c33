#include "brachio/design/swingup_report.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "brachio/io/atomic_file.h"
#include "brachio/io/plot.h"

namespace brachio::design {

nlohmann::json SwingUpEvaluationJson(const SwingUpEvaluation& e) {
  const auto when = [&](double v) { return e.captured ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"captured", e.captured},
          {"capture_consistent", e.capture_consistent},
          {"capture_time", when(e.capture_time)},
          {"side", e.side > 0 ? "front" : (e.side < 0 ? "rear" : "none")},
          {"swings", e.swings},
          {"min_miss", e.min_miss},
          {"min_miss_time", e.min_miss_time},
          {"capture_speed", when(e.capture_speed)},
          {"peak_voltage", e.peak_voltage},
          {"peak_elbow_speed", e.peak_elbow_speed},
          {"voltage_limit_exceeded", e.voltage_exceeded},
          {"elbow_speed_limit_exceeded", e.elbow_speed_exceeded},
          {"joint_limit_reached", e.joint_limit_reached},
          {"t_end", e.t_end},
          {"steps", e.steps},
          {"simulation_ok", e.ok}};
}

io::Table CaptureMapTable(const CaptureMap& map) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  io::Table t;
  t.columns = {"ke", "energy_ratio", "captured", "capture_time", "min_miss", "capture_speed", "swings",
               "capture_consistent", "joint_limit", "peak_voltage", "peak_elbow_speed"};
  for (std::size_t i = 0; i < map.ke.size(); ++i) {
    for (std::size_t j = 0; j < map.energy_ratio.size(); ++j) {
      const SwingUpEvaluation& e = map.at(i, j);
      t.rows.push_back({map.ke[i], map.energy_ratio[j], e.captured ? 1.0 : 0.0, e.captured ? e.capture_time : nan,
                        e.min_miss, e.captured ? e.capture_speed : nan, static_cast<double>(e.swings),
                        e.capture_consistent ? 1.0 : 0.0, e.joint_limit_reached ? 1.0 : 0.0, e.peak_voltage,
                        e.peak_elbow_speed});
    }
  }
  return t;
}

void PlotCaptureMap(const CaptureMap& map, const std::string& output_path, const std::string& title) {
  // gnuplot's image plot wants blocks of equal K_e separated by blank lines.
  const std::string data = io::TemporaryPathFor(output_path) + ".dat";
  {
    std::ofstream out(data);
    for (std::size_t i = 0; i < map.ke.size(); ++i) {
      for (std::size_t j = 0; j < map.energy_ratio.size(); ++j) {
        const SwingUpEvaluation& e = map.at(i, j);
        out << fmt::format("{} {} {} {}\n", map.ke[i], map.energy_ratio[j],
                           e.capture_consistent ? fmt::format("{}", e.capture_time) : std::string("NaN"),
                           std::log10(std::max(e.min_miss, 1e-4)));
      }
    }
  }
  // Cells as filled boxes (missing capture times simply leave the cell white).
  const double half_dk = map.ke.size() > 1 ? 0.5 * (map.ke[1] - map.ke[0]) : 0.05;
  const double half_dr = map.energy_ratio.size() > 1 ? 0.5 * (map.energy_ratio[1] - map.energy_ratio[0]) : 0.05;
  const std::string script = fmt::format(R"GP({terminal}
set output '@OUTPUT@'
set multiplot layout 1,2 title "{title}"
set xlabel 'K_e (s/rad^2)'
set ylabel 'energy ratio R = E*/E*_{{nom}}'
set xrange [{kmin}:{kmax}]
set yrange [{rmin}:{rmax}]
set datafile missing 'NaN'
set style fill solid 1.0 noborder
set palette defined (0 '#2a9d8f', 0.5 '#e9c46a', 1 '#e76f51')
set cblabel 'capture time (s)'
set title 'capture time (capture-consistent designs; white: none)'
plot '{data}' using 1:2:({dk}):({dr}):3 with boxxyerror lc palette notitle
set palette defined (0 '#264653', 0.5 '#2a9d8f', 1 '#f4f1de')
set cblabel 'log_{{10}} closest approach (m)'
set title 'closest approach to a target bar'
plot '{data}' using 1:2:({dk}):({dr}):4 with boxxyerror lc palette notitle
unset multiplot
)GP",
                                         fmt::arg("terminal", io::TerminalFor(output_path, "figure path", 1300, 600)),
                                         fmt::arg("title", title), fmt::arg("data", data), fmt::arg("dk", half_dk),
                                         fmt::arg("dr", half_dr), fmt::arg("kmin", map.ke.front() - half_dk),
                                         fmt::arg("kmax", map.ke.back() + half_dk),
                                         fmt::arg("rmin", map.energy_ratio.front() - half_dr),
                                         fmt::arg("rmax", map.energy_ratio.back() + half_dr));
  std::error_code ignored;
  try {
    io::RunGnuplot(script, output_path);
  } catch (...) {
    std::filesystem::remove(data, ignored);
    throw;
  }
  std::filesystem::remove(data, ignored);
}

}  // namespace brachio::design
