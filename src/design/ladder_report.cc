#include "brachio/design/ladder_report.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "brachio/io/atomic_file.h"
#include "brachio/io/plot.h"

namespace brachio::design {

nlohmann::json LadderDesignJson(const LadderDesign& d, const LadderProblem& p, const std::string& model_name) {
  const bool ok = d.report.converged();
  const auto number = [ok](double v) { return ok ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json roots = nlohmann::json::array();
  for (const LadderRoot& r : d.roots) {
    roots.push_back({{"omega", r.omega}, {"converged", r.converged}, {"physical", r.physical},
                     {"verdict", RootVerdictName(r.verdict)},
                     {"rejection", r.rejection}, {"capture_error", r.capture_error},
                     {"arrival_speed", r.arrival_speed}});
  }
  nlohmann::json j = {
      {"omega", number(d.omega)},
      {"locomotion_time", number(d.locomotion_time)},
      {"arrival_time", number(d.arrival_time)},
      {"spacing", p.Distance()},
      {"target", {{"x", p.target[0]}, {"y", p.target[1]}}},
      {"rear", {{"x", p.rear[0]}, {"y", p.rear[1]}}},
      {"center", p.Center()},
      {"max_arrival_speed", p.max_arrival_speed},
      {"model", model_name},
      {"condition", LadderConditionName(p.condition)},
      {"converged", ok},
      {"status", SolverStatusName(d.report.status)},
      {"message", d.report.message},
      {"residual", number(d.report.residual)},
      {"capture_error", number(d.capture_error)},
      {"arrival_speed", number(d.arrival_speed)},
      {"peak_voltage", number(d.peak_voltage)},
      {"peak_elbow_speed", number(d.peak_elbow_speed)},
      {"voltage_limit", p.limits.voltage},
      {"elbow_speed_limit", p.limits.elbow_speed},
      {"within_limits", ok && d.within_limits},
      {"iterations", d.report.iterations},
      {"simulations", d.report.simulations},
      {"rhs_evaluations", d.report.rhs_evaluations},
      {"solve_seconds", d.report.solve_seconds},
      {"roots", roots},
  };
  if (ok) {
    const model::State& x = d.arrival_state;
    j["arrival_state"] = {{"theta1", x[0]}, {"theta2", x[1]}, {"theta1_dot", x[2]}, {"theta2_dot", x[3]}};
  } else {
    j["closest_omega"] = d.closest_omega;
    j["closest_residual"] = d.closest_residual;
  }
  return j;
}

const std::vector<std::string>& FamilyColumns() {
  static const std::vector<std::string> columns = {
      "spacing", "omega", "locomotion_time", "converged", "residual", "capture_error",
      "arrival_speed", "peak_voltage", "peak_elbow_speed", "within_limits", "solve_seconds"};
  return columns;
}

std::vector<double> FamilyRow(const LadderDesign& d, double spacing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool ok = d.report.converged();
  return {spacing,
          ok ? d.omega : nan,
          ok ? d.locomotion_time : nan,
          ok ? 1.0 : 0.0,
          ok ? d.report.residual : nan,
          ok ? d.capture_error : nan,
          ok ? d.arrival_speed : nan,
          ok ? d.peak_voltage : nan,
          ok ? d.peak_elbow_speed : nan,
          ok && d.within_limits ? 1.0 : 0.0,
          d.report.solve_seconds};
}

void PlotFamily(const std::vector<FamilySeries>& series, const std::string& output_path, const std::string& title) {
  static const char* kColours[] = {"#264653", "#e76f51", "#2a9d8f", "#6a4c93", "#e9c46a"};
  std::vector<std::string> data_paths;
  std::string plot_omega, plot_time;
  for (std::size_t i = 0; i < series.size(); ++i) {
    data_paths.push_back(io::TemporaryPathFor(output_path) + fmt::format("-{}.csv", i));
    io::WriteCsv(data_paths.back(), series[i].table);
    const char* colour = kColours[i % 5];
    plot_omega += fmt::format("{}'{}' using 1:2 with linespoints lw 2 pt 7 ps 0.5 lc rgb '{}' title '{}'",
                              i ? ", \\\n     " : "", data_paths[i], colour, series[i].name);
    plot_time += fmt::format("{}'{}' using 1:3 with lines lw 2 lc rgb '{}' title '{}'", i ? ", \\\n     " : "",
                             data_paths[i], colour, series[i].name);
  }
  const std::string script = fmt::format(R"GP({terminal}
set output '@OUTPUT@'
set datafile separator ','
set multiplot layout 2,1 title "{title}"
set grid
set key top left
set ylabel '{{/Symbol w}} (rad/s)'
plot {omega}
set xlabel 'bar spacing d (m)'
set ylabel 'locomotion time {{/Symbol p}}/{{/Symbol w}} (s)'
plot {time}
unset multiplot
)GP",
                                         fmt::arg("terminal", io::TerminalFor(output_path, "figure path", 900, 700)),
                                         fmt::arg("title", title), fmt::arg("omega", plot_omega),
                                         fmt::arg("time", plot_time));
  auto cleanup = [&] {
    std::error_code ignored;
    for (const auto& path : data_paths) std::filesystem::remove(path, ignored);
  };
  try {
    io::RunGnuplot(script, output_path);
  } catch (...) {
    cleanup();
    throw;
  }
  cleanup();
}

}  // namespace brachio::design
