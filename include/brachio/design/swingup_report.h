#pragma once
/// @file What a swing-up design shows its user: JSON, the capture-map table and heat maps.

#include <nlohmann/json.hpp>
#include <string>

#include "brachio/design/swingup.h"
#include "brachio/io/csv.h"

namespace brachio::design {

/// The evaluation as JSON (SI units): captured, capture_time, side, swings, min_miss, ...
nlohmann::json SwingUpEvaluationJson(const SwingUpEvaluation& e);

/// The map as a table with columns ke,energy_ratio,captured,capture_time,min_miss,capture_speed,
/// swings (then capture_consistent, joint_limit, peak_voltage, peak_elbow_speed). capture_time
/// and capture_speed are NaN where the design does not capture.
io::Table CaptureMapTable(const CaptureMap& map);

/// Two heat maps over (K_e, R): capture time (capture-consistent designs only) and the closest
/// approach (log scale). Writes .svg or .png through gnuplot.
void PlotCaptureMap(const CaptureMap& map, const std::string& output_path, const std::string& title);

}  // namespace brachio::design
