#pragma once
/// @file What a simulation shows its user: the trajectory table, a JSON summary, a figure.

#include <nlohmann/json.hpp>
#include <string>

#include "brachio/io/csv.h"
#include "brachio/model/parameters.h"
#include "brachio/sim/simulator.h"

namespace brachio::sim {

/// The sampled trajectory with columns
/// t, theta1, theta2, theta1_dot, theta2_dot, voltage, r, theta, theta_dot, gripper_x,
/// gripper_y, energy (SI units: s, rad, rad/s, V, m, J).
io::Table TrajectoryTable(const model::Parameters& plant, const SimulationResult& result);

/// A JSON object of one event (kind, time, and what the kind carries).
nlohmann::json EventJson(const Event& event);

/// The summary of a run: status, final state, events, peaks and the model's limits, energy
/// accounts, closest approach per bar, statistics.
nlohmann::json SummaryJson(const model::RobotModel& plant, const SimulationResult& result,
                           const SimulationOptions& options);

/// A figure like Fig. 6: joint angles and θ against time above, the voltage below. Writes a
/// .svg or .png through gnuplot. `title` heads the figure.
void PlotTrajectory(const model::Parameters& plant, const SimulationResult& result,
                    const std::string& output_path, const std::string& title);

}  // namespace brachio::sim
