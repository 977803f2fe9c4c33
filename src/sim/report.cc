#include "brachio/sim/report.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "brachio/common/error.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/plot.h"
#include "brachio/model/dynamics.h"

namespace brachio::sim {

const std::array<const char*, kTrajectoryColumns>& TrajectoryColumnNames() {
  static const std::array<const char*, kTrajectoryColumns> names = {
      "t", "theta1", "theta2", "theta1_dot", "theta2_dot", "voltage", "r", "theta", "theta_dot", "gripper_x",
      "gripper_y", "energy"};
  return names;
}

std::array<double, kTrajectoryColumns> TrajectoryRow(const model::Parameters& plant, const Sample& s) {
  const model::Polar polar = model::PolarCoordinates(plant, s.x);
  const Vector2 p = model::GripperPosition(plant, s.x.head<2>());
  return {s.t,     s.x[0],      s.x[1],          s.x[2], s.x[3], s.voltage, polar.r,
          polar.theta, polar.theta_dot, p[0], p[1], model::MechanicalEnergy(plant, s.x)};
}

io::Table TrajectoryTable(const model::Parameters& plant, const std::vector<Sample>& samples) {
  io::Table table;
  table.columns.assign(TrajectoryColumnNames().begin(), TrajectoryColumnNames().end());
  table.rows.reserve(samples.size());
  for (const Sample& s : samples) {
    const auto row = TrajectoryRow(plant, s);
    table.rows.emplace_back(row.begin(), row.end());
  }
  return table;
}

TrajectoryCsvWriter::TrajectoryCsvWriter(const model::Parameters& plant, std::ostream& out, std::string path)
    : plant_(plant), out_(out), path_(std::move(path)) {
  for (const char* name : TrajectoryColumnNames()) text_ += (text_.empty() ? "" : ",") + std::string(name);
  text_ += '\n';
  out_ << text_;
}

void TrajectoryCsvWriter::Consume(const Sample* samples, std::size_t count) {
  text_.clear();
  for (std::size_t i = 0; i < count; ++i) {
    const auto row = TrajectoryRow(plant_, samples[i]);
    io::AppendCsvRow(text_, row.data(), row.size());
  }
  out_ << text_;
  if (!out_) throw InputError(path_, "", "write failed (disk full?)");
}

void DecimatedTrajectory::Consume(const Sample* samples, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i, ++seen_) {
    last_ = samples[i];
    if (seen_ % stride_ != 0) continue;
    kept_.push_back(samples[i]);
    if (kept_.size() < kMaxPlotSamples) continue;
    // Full: keep every second one, and from now on every second one of what arrives.
    std::size_t n = 0;
    for (std::size_t k = 0; k < kept_.size(); k += 2) kept_[n++] = kept_[k];
    kept_.resize(n);
    stride_ *= 2;
  }
}

std::vector<Sample> DecimatedTrajectory::Samples() const {
  std::vector<Sample> out = kept_;
  if (seen_ > 0 && (out.empty() || out.back().t != last_.t)) out.push_back(last_);
  return out;
}

namespace {
nlohmann::json StateJson(const State& x) {
  return {{"theta1", x[0]}, {"theta2", x[1]}, {"theta1_dot", x[2]}, {"theta2_dot", x[3]}};
}
}  // namespace

nlohmann::json EventJson(const Event& e) {
  nlohmann::json j = {{"kind", EventKindName(e.kind)}, {"t", e.t}};
  switch (e.kind) {
    case EventKind::kCapture:
    case EventKind::kClosestApproach:
      j["bar"] = e.index;
      j["distance"] = e.distance;
      j["gripper_velocity"] = {e.gripper_velocity[0], e.gripper_velocity[1]};
      j["gripper_speed"] = e.gripper_velocity.norm();
      break;
    case EventKind::kStick:
      j["joint"] = e.index + 1;
      break;
    case EventKind::kSlip:
      j["joint"] = e.index + 1;
      j["direction"] = e.direction;
      break;
    case EventKind::kJointLimit:
      j["joint"] = 2;
      j["side"] = e.direction;
      break;
  }
  j["state"] = StateJson(e.state);
  return j;
}

nlohmann::json SummaryJson(const model::RobotModel& plant, const SimulationResult& r,
                           const SimulationOptions& options) {
  nlohmann::json events = nlohmann::json::array();
  for (const Event& e : r.events) events.push_back(EventJson(e));
  nlohmann::json bars = nlohmann::json::array();
  for (std::size_t b = 0; b < options.bars.size(); ++b) {
    bars.push_back({{"position", {options.bars[b][0], options.bars[b][1]}},
                    {"closest_approach", r.closest_approach[b]},
                    {"closest_approach_time", r.closest_approach_time[b]}});
  }
  const double energy_change = model::MechanicalEnergy(plant.parameters, r.final_state) -
                               model::MechanicalEnergy(plant.parameters, r.start_state);
  nlohmann::json j = {
      {"status", SimulationStatusName(r.status)},
      {"message", r.message},
      {"t_end", r.t_end},
      {"final_state", StateJson(r.final_state)},
      {"events", events},
      {"bars", bars},
      {"capture_tolerance", options.capture_tolerance},
      {"peak_voltage", r.peak_voltage},
      {"peak_elbow_speed", r.peak_elbow_speed},
      {"voltage_limit", plant.limits.voltage},
      {"elbow_speed_limit", plant.limits.elbow_speed},
      {"voltage_limit_exceeded", r.peak_voltage > plant.limits.voltage},
      {"elbow_speed_limit_exceeded", r.peak_elbow_speed > plant.limits.elbow_speed},
      {"actuator_work", r.actuator_work},
      {"friction_loss", r.friction_loss},
      {"energy_change", energy_change},
      {"samples", r.stats.samples},
      {"method", OdeMethodName(options.integrator.method)},
      {"steps", r.stats.steps},
      {"rhs_evaluations", r.stats.rhs_evaluations},
      {"resets", r.stats.resets},
      {"wall_seconds", r.stats.wall_seconds},
      {"output_seconds", r.stats.output_seconds},
      {"realtime_factor", r.stats.wall_seconds > 0.0 ? r.t_end / r.stats.wall_seconds : 0.0},
  };
  if (const Event* c = r.FirstCapture()) {
    j["capture_time"] = c->t;
    j["capture_speed"] = c->gripper_velocity.norm();
  }
  return j;
}

void PlotTrajectory(const model::Parameters& plant, const std::vector<Sample>& samples,
                    const std::vector<Event>& captures, const std::string& output_path, const std::string& title) {
  const std::string data_path = io::TemporaryPathFor(output_path) + ".csv";
  io::WriteCsv(data_path, TrajectoryTable(plant, samples));
  std::string events;
  for (const Event& e : captures) {
    if (e.kind == EventKind::kCapture) {
      events += fmt::format("set arrow from {0},graph 0 to {0},graph 1 nohead dt 2 lc rgb '#2a9d8f'\n", e.t);
      events += fmt::format("set label 'capture' at {},graph 0.95 right offset -0.5,0 tc rgb '#2a9d8f'\n", e.t);
    }
  }
  const std::string script = fmt::format(R"GP({terminal}
set output '@OUTPUT@'
set datafile separator ','
set key autotitle columnhead
set multiplot layout 2,1 title "{title}"
set grid
set ylabel 'angle (rad)'
set key top left
{events}plot '{data}' using 1:2 with lines lw 2 lc rgb '#264653' title '{{/Symbol q}}_1', \
     '' using 1:3 with lines lw 2 lc rgb '#e76f51' title '{{/Symbol q}}_2', \
     '' using 1:8 with lines lw 1.5 dt 3 lc rgb '#2a9d8f' title '{{/Symbol q}} = {{/Symbol q}}_1 + {{/Symbol q}}_2/2'
unset arrow
unset label
set xlabel 'time (s)'
set ylabel 'voltage command v_r (V)'
plot '{data}' using 1:6 with lines lw 2 lc rgb '#6a4c93' title 'v_r'
unset multiplot
)GP",
      fmt::arg("terminal", io::TerminalFor(output_path, "figure path", 900, 700)), fmt::arg("title", title),
      fmt::arg("events", events), fmt::arg("data", data_path));
  try {
    io::RunGnuplot(script, output_path);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(data_path, ignored);
    throw;
  }
  std::error_code ignored;
  std::filesystem::remove(data_path, ignored);
}

}  // namespace brachio::sim
