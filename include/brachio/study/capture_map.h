#pragma once
/// @file The swing-up capture map (design::EvaluateCaptureMap) on this process's threads or
/// across the ranks of an MPI job (study/distributed.h): each cell's evaluation travels as text
/// with round-trip precision, so the map is the same, cell for cell and bit for bit, whatever
/// the number of ranks and threads. `brachio map swingup` uses it.

#include <string>
#include <vector>

#include "brachio/design/swingup.h"

namespace brachio::study {

/// The map of `base` over ke × energy_ratio (row-major, ke outer). On MPI ranks other than 0
/// the cells are not gathered: `gathered` (when given) is then false and the map's cells empty.
/// `results_path` (when not empty): an append-only results file (study/results_file.h) whose
/// header hashes the problem and the grids; the cells it holds are not run again, and
/// `resumed` (when given) receives how many.
design::CaptureMap EvaluateCaptureMapDistributed(const design::SwingUpProblem& base, const std::vector<double>& ke,
                                                 const std::vector<double>& energy_ratio, int threads,
                                                 const design::MapProgress& progress, bool* gathered = nullptr,
                                                 const std::string& results_path = "", long* resumed = nullptr);

/// One cell's evaluation as one line of text with round-trip precision, and back (what travels
/// between ranks and into results files).
std::string CellText(const design::SwingUpEvaluation& evaluation);
design::SwingUpEvaluation CellFromText(const std::string& text);

}  // namespace brachio::study
