#pragma once
/// @file What a ladder design shows its user: JSON, the ω(d) table, the ω(d) figure.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "brachio/design/ladder.h"
#include "brachio/io/csv.h"

namespace brachio::design {

/// The design as JSON, with at least omega, locomotion_time, spacing, model, condition,
/// converged, residual, capture_error, arrival_speed, peak_voltage, peak_elbow_speed and
/// solve_seconds (SI units).
nlohmann::json LadderDesignJson(const LadderDesign& design, const LadderProblem& problem,
                                const std::string& model_name);

/// Columns of the ω(d) table, one row per design.
const std::vector<std::string>& FamilyColumns();
/// One row of that table (NaN where a design has no answer).
std::vector<double> FamilyRow(const LadderDesign& design, double spacing);

/// A figure of ω against d (and π/ω on the right axis) for one or more series, each a named
/// CSV table with the FamilyColumns. Writes .svg or .png through gnuplot.
struct FamilySeries {
  std::string name;
  io::Table table;
};
void PlotFamily(const std::vector<FamilySeries>& series, const std::string& output_path, const std::string& title);

}  // namespace brachio::design
