#pragma once
/// @file The integrator's settings, as a simulation takes them (SimulationOptions::integrator).
/// The integrator itself, CVODES behind one adapter, is internal to the library.

namespace brachio::sim {

/// Linear multistep method. Adams–Moulton with fixed-point iteration suits the non-stiff
/// brachiation dynamics; BDF with Newton and a dense linear solver is there for stiff variants.
enum class OdeMethod { kAdams, kBdf };

struct IntegratorOptions {
  double rtol = 1e-9;       ///< relative tolerance
  double atol = 1e-9;       ///< absolute tolerance (all components)
  OdeMethod method = OdeMethod::kAdams;
  double max_step = 0.0;    ///< largest step, s (0: no limit)
  int max_order = 0;        ///< largest method order (0: CVODES default, 12 Adams / 5 BDF)
};

}  // namespace brachio::sim
