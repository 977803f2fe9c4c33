#pragma once
/// @file What a simulation shows its user: the trajectory table, a JSON summary, a figure.

#include <array>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "brachio/io/csv.h"
#include "brachio/model/parameters.h"
#include "brachio/sim/simulator.h"

namespace brachio::sim {

/// The trajectory table's columns:
/// t, theta1, theta2, theta1_dot, theta2_dot, voltage, r, theta, theta_dot, gripper_x,
/// gripper_y, energy (SI units: s, rad, rad/s, V, m, J).
inline constexpr std::size_t kTrajectoryColumns = 12;
const std::array<const char*, kTrajectoryColumns>& TrajectoryColumnNames();

/// One sample's row of the trajectory table (the derived columns computed from its state).
std::array<double, kTrajectoryColumns> TrajectoryRow(const model::Parameters& plant, const Sample& sample);

/// The sampled trajectory (SimulationResult::trajectory) as a table of the columns above.
io::Table TrajectoryTable(const model::Parameters& plant, const std::vector<Sample>& samples);
inline io::Table TrajectoryTable(const model::Parameters& plant, const SimulationResult& result) {
  return TrajectoryTable(plant, result.trajectory);
}

/// About how many bytes one row of the trajectory CSV takes (12 numbers at full precision:
/// 3.3 MB for the 15001 rows of a 15 s swing-up at 1 kHz),
/// for the estimate a long run states.
inline constexpr double kTrajectoryCsvBytesPerRow = 220.0;

/// Streams the trajectory table as CSV into `out` as the run produces it: the header on
/// construction, then each batch's rows in one write. Holds one batch's text, whatever the
/// run's length. Throws InputError(path, ...) when the stream fails (a full disk); `path`
/// names the output in that message.
class TrajectoryCsvWriter final : public SampleSink {
 public:
  TrajectoryCsvWriter(const model::Parameters& plant, std::ostream& out, std::string path);
  void Consume(const Sample* samples, std::size_t count) override;

 private:
  const model::Parameters& plant_;
  std::ostream& out_;
  std::string path_;
  std::string text_;
};

/// A run's samples kept for a figure in bounded memory: every sample while there are fewer
/// than kMaxPlotSamples, then every second one of those kept, and so on; they stay evenly
/// spaced in time, and the last sample (at the end time) is always kept.
class DecimatedTrajectory final : public SampleSink {
 public:
  static constexpr std::size_t kMaxPlotSamples = 20000;  // under 1 MB
  void Consume(const Sample* samples, std::size_t count) override;
  /// The kept samples, the last one included.
  std::vector<Sample> Samples() const;

 private:
  std::vector<Sample> kept_;
  Sample last_;
  std::size_t seen_ = 0, stride_ = 1;
};

/// A JSON object of one event (kind, time, and what the kind carries).
nlohmann::json EventJson(const Event& event);

/// The summary of a run: status, final state, events, peaks and the model's limits, energy
/// accounts, closest approach per bar, statistics.
nlohmann::json SummaryJson(const model::RobotModel& plant, const SimulationResult& result,
                           const SimulationOptions& options);

/// A figure like Fig. 6 of `samples` (a trajectory, or a DecimatedTrajectory's): joint angles
/// and θ against time above, the voltage below, the captures among `events` marked. Writes a
/// .svg or .png through gnuplot. `title` heads the figure.
void PlotTrajectory(const model::Parameters& plant, const std::vector<Sample>& samples,
                    const std::vector<Event>& events, const std::string& output_path, const std::string& title);
/// The figure of a run whose samples were kept (SimulationResult::trajectory).
inline void PlotTrajectory(const model::Parameters& plant, const SimulationResult& result,
                           const std::string& output_path, const std::string& title) {
  PlotTrajectory(plant, result.trajectory, result.events, output_path, title);
}

}  // namespace brachio::sim
