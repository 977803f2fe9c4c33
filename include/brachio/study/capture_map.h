#pragma once
/// @file The swing-up capture map (design::EvaluateCaptureMap) on this process's threads or
/// across the ranks of an MPI job (study/distributed.h): each cell's evaluation travels as text
/// with round-trip precision, so the map is the same, cell for cell and bit for bit, whatever
/// the number of ranks and threads. `brachio map swingup` uses it.

#include <vector>

#include "brachio/design/swingup.h"

namespace brachio::study {

/// The map of `base` over ke × energy_ratio (row-major, ke outer). On MPI ranks other than 0
/// the cells are not gathered: `gathered` (when given) is then false and the map's cells empty.
design::CaptureMap EvaluateCaptureMapDistributed(const design::SwingUpProblem& base, const std::vector<double>& ke,
                                                 const std::vector<double>& energy_ratio, int threads,
                                                 const design::MapProgress& progress, bool* gathered = nullptr);

}  // namespace brachio::study
