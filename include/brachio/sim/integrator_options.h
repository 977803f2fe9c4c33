#pragma once
/// @file The integrator's settings, as a simulation takes them (SimulationOptions::integrator).
/// The integrators themselves (dopri5, and SUNDIALS CVODES and ARKODE behind one adapter each)
/// are internal to the library.

#include "brachio/common/enum_names.h"

namespace brachio::sim {

/// The integration method. Between events the brachiation dynamics are smooth and not stiff.
///  - kAdams: CVODES Adams–Moulton (orders 1–12) with fixed-point iteration;
///  - kBdf: CVODES BDF with Newton and a dense linear solver, for stiff variants;
///  - kDopri5: the Dormand–Prince 5(4) pair with its order-4 dense output, on a fixed-size
///    state (src/sim/dopri5.cc): it restarts at full order after an event, where a multistep
///    method climbs back from order 1, and a step costs little beyond its six right-hand sides;
///  - kArkodeVerner65, kArkodeFehlberg78, kArkodeDopri5: ARKODE's explicit Runge-Kutta pairs
///    (ERKStep) of orders 6(5), 7(8) and 5(4), kept for comparison (bench/).
/// Forward sensitivities (SimulationOptions::sensitivity_parameters) come from kDopri5, which
/// integrates them with the state (their right-hand sides by centred differences, the steps
/// chosen by the state's error alone), or from CVODES (kAdams, kBdf). ARKODE's pairs carry none:
/// a run that asks for them with one of those integrates with kAdams.
enum class OdeMethod { kAdams, kBdf, kDopri5, kArkodeVerner65, kArkodeFehlberg78, kArkodeDopri5 };
inline constexpr ChoiceName<OdeMethod> kOdeMethodNames[] = {{"adams", OdeMethod::kAdams},
                                                            {"bdf", OdeMethod::kBdf},
                                                            {"dopri5", OdeMethod::kDopri5},
                                                            {"arkode-verner65", OdeMethod::kArkodeVerner65},
                                                            {"arkode-fehlberg78", OdeMethod::kArkodeFehlberg78},
                                                            {"arkode-dopri5", OdeMethod::kArkodeDopri5}};
constexpr NameList<OdeMethod> Names(OdeMethod) noexcept { return kOdeMethodNames; }

/// The method's name as the command line spells it ("adams", "bdf", "arkode-verner65", ...).
inline const char* OdeMethodName(OdeMethod method) noexcept { return NameOf(method); }
/// The method for a name OdeMethodName gives; false if there is none.
inline bool ParseOdeMethod(const char* name, OdeMethod* method) noexcept { return ParseName(name, *method); }

struct IntegratorOptions {
  double rtol = 1e-9;       ///< relative tolerance
  double atol = 1e-9;       ///< absolute tolerance (all components)
  OdeMethod method = OdeMethod::kDopri5;
  double max_step = 0.0;    ///< largest step, s (0: no limit)
  int max_order = 0;        ///< largest order of kAdams, kBdf (0: CVODES default, 12 Adams / 5 BDF); others ignore it
};

}  // namespace brachio::sim
