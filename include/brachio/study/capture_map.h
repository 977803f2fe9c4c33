#pragma once
/// @file The swing-up capture map (design::EvaluateCaptureMap) on this process's threads or
/// across the ranks of an MPI job (study/distributed.h): each cell's evaluation travels as text
/// with round-trip precision, so the map is the same, cell for cell and bit for bit, whatever
/// the number of ranks and threads. `brachio map swingup` uses it.

#include <string>
#include <vector>

#include "brachio/design/swingup.h"
#include "brachio/study/distributed.h"

namespace brachio::study {

/// The map of `base` over ke × energy_ratio (row-major, ke outer). `results_path` (when not
/// empty): an append-only results file (study/results_file.h) whose header hashes the problem
/// and the grids; the cells it holds are not run again. `hooks`: a stop flag and the estimate
/// of the time left (study/distributed.h). `end` (when given) receives how the work ended: on
/// MPI ranks other than 0 (`here` false) the cells are not gathered and the map's cells are
/// empty, as they are when the work was stopped before its end; `resumed` counts the cells
/// taken from the results file.
design::CaptureMap EvaluateCaptureMapDistributed(const design::SwingUpProblem& base, const std::vector<double>& ke,
                                                 const std::vector<double>& energy_ratio, int threads,
                                                 const design::MapProgress& progress, const std::string& results_path = "",
                                                 const WorkHooks& hooks = {}, WorkEnd* end = nullptr);

/// One cell's evaluation as one line of text with round-trip precision, and back (what travels
/// between ranks and into results files).
std::string CellText(const design::SwingUpEvaluation& evaluation);
design::SwingUpEvaluation CellFromText(const std::string& text);

}  // namespace brachio::study
