#pragma once
/// @file What the two SUNDIALS adapters (cvodes_adapter.cc, arkode_adapter.cc) set up alike: the
/// SUNContext, the serial state vectors, the scalar tolerances, the step limits, the guards'
/// root finding and the error message LastError() gives. Internal to sim/ (not installed); only
/// the adapters include it.

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "brachio/sim/integrator_options.h"

namespace brachio::sim::sundials {

/// Throws std::runtime_error("<package> setup failed in <what>") if a SUNDIALS call returned a
/// negative flag (package: "CVODES" or "ARKODE").
inline void Check(int flag, const char* package, const char* what) {
  if (flag < 0) throw std::runtime_error(std::string(package) + " setup failed in " + what);
}

/// Owns one SUNContext (one per integrator: simulations on different threads share none).
class Context {
 public:
  /// Throws std::runtime_error("<package> setup failed in SUNContext_Create").
  explicit Context(const char* package) { Check(SUNContext_Create(nullptr, &context_), package, "SUNContext_Create"); }
  ~Context() {
    if (context_) SUNContext_Free(&context_);
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  SUNContext get() const noexcept { return context_; }

 private:
  SUNContext context_ = nullptr;
};

/// Owns one serial N_Vector.
class Vector {
 public:
  Vector() = default;
  ~Vector() {
    if (vector_) N_VDestroy(vector_);
  }
  Vector(const Vector&) = delete;
  Vector& operator=(const Vector&) = delete;

  /// n zeros with fused vector operations enabled: the integrator's state. Fused operations let
  /// a stepper do its multi-vector updates in one pass instead of separate N_VLinearSum calls; on
  /// a 6-element state that overhead dominates a step. Throws std::runtime_error("<package> setup
  /// failed in N_VNew_Serial" or "... N_VEnableFusedOps_Serial").
  void MakeState(int n, const Context& context, const char* package) {
    vector_ = N_VNew_Serial(n, context.get());
    if (!vector_) throw std::runtime_error(std::string(package) + " setup failed in N_VNew_Serial");
    N_VConst(0.0, vector_);
    Check(N_VEnableFusedOps_Serial(vector_, SUNTRUE), package, "N_VEnableFusedOps_Serial");
  }
  /// A vector shaped like `like` (the dense-output buffer). Throws std::runtime_error("<package>
  /// setup failed in N_VClone").
  void MakeCloneOf(const Vector& like, const char* package) {
    vector_ = N_VClone(like.vector_);
    if (!vector_) throw std::runtime_error(std::string(package) + " setup failed in N_VClone");
  }

  N_Vector get() const noexcept { return vector_; }
  /// Copies n values in from `values`.
  void Assign(const double* values, int n) noexcept {
    double* data = N_VGetArrayPointer(vector_);
    for (int i = 0; i < n; ++i) data[i] = values[i];
  }
  /// Copies the first n values out to `values`.
  void CopyTo(double* values, int n) const noexcept {
    const double* data = N_VGetArrayPointer(vector_);
    for (int i = 0; i < n; ++i) values[i] = data[i];
  }

 private:
  N_Vector vector_ = nullptr;
};

/// A SUNDIALS function with the name its setup errors give.
template <typename Function>
struct Named {
  Function* call;
  const char* name;
};

using RootFunction = int(realtype t, N_Vector y, realtype* g, void* user);

/// The calls of one SUNDIALS stepper (CVODES, or ARKODE's ERKStep) for the settings both adapters
/// make, their signatures being the same in both packages.
struct StepperCalls {
  const char* package;  ///< "CVODES" or "ARKODE", as setup errors name it
  Named<int(void*, realtype, realtype)> scalar_tolerances;
  Named<int(void*, long int)> max_num_steps;
  Named<int(void*, realtype)> max_step;
  Named<int(void*, int, RootFunction*)> root_init;
  Named<int(void*, int*)> root_direction;
  Named<int(void*)> no_inactive_root_warn;
};

/// Sets IntegratorOptions::rtol and atol (one absolute tolerance for every component). Throws
/// std::runtime_error if the stepper refuses them (a negative tolerance).
inline void SetTolerances(const StepperCalls& calls, void* memory, const IntegratorOptions& options) {
  Check(calls.scalar_tolerances.call(memory, options.rtol, options.atol), calls.package, calls.scalar_tolerances.name);
}

/// The stepper's own step cap, which never binds (one call is one step here, CV_ONE_STEP or
/// ARK_ONE_STEP; the simulator keeps its budget, SimulationOptions::max_steps), and
/// IntegratorOptions::max_step when it is > 0. Throws std::runtime_error if the stepper refuses.
inline void SetStepLimits(const StepperCalls& calls, void* memory, const IntegratorOptions& options) {
  Check(calls.max_num_steps.call(memory, 100000), calls.package, calls.max_num_steps.name);
  if (options.max_step > 0.0) Check(calls.max_step.call(memory, options.max_step), calls.package, calls.max_step.name);
}

/// Root finding on n_guards guards, each reported only when it crosses from positive to negative
/// (`directions` becomes n_guards entries of −1, which Reset() sets again); nothing for 0 guards.
/// Throws std::runtime_error if the stepper refuses.
inline void SetGuards(const StepperCalls& calls, void* memory, int n_guards, RootFunction* guards,
                      std::vector<int>& directions) {
  directions.assign(static_cast<std::size_t>(n_guards), -1);
  if (n_guards == 0) return;
  Check(calls.root_init.call(memory, n_guards, guards), calls.package, calls.root_init.name);
  Check(calls.root_direction.call(memory, directions.data()), calls.package, calls.root_direction.name);
  Check(calls.no_inactive_root_warn.call(memory), calls.package, calls.no_inactive_root_warn.name);
}

/// Records a failed call for LastError(), "<call> returned <flag>", unless the error handler
/// already recorded SUNDIALS's own message for it. Never throws (a message that cannot be stored is
/// dropped): the integrators' Reset() is noexcept.
inline void NoteFailure(const char* call, int flag, std::string& last_error) noexcept {
  try {
    if (last_error.empty()) last_error = std::string(call) + " returned " + std::to_string(flag);
  } catch (...) {
  }
}

/// Sets the root directions again after a re-initialisation. False (the failure noted for
/// LastError()) if the stepper refused.
inline bool RestoreGuardDirections(const StepperCalls& calls, void* memory, std::vector<int>& directions,
                                   std::string& last_error) noexcept {
  if (directions.empty()) return true;
  const int flag = calls.root_direction.call(memory, directions.data());
  if (flag < 0) NoteFailure(calls.root_direction.name, flag, last_error);
  return flag >= 0;
}

/// The error handler's record: "<module>/<function>: <message>" for an error (code < 0), which
/// LastError() then gives; warnings (code > 0) are dropped.
inline void KeepError(int code, const char* module, const char* function, const char* message,
                      std::string& last_error) {
  if (code < 0) last_error = std::string(module) + "/" + function + ": " + message;
}

}  // namespace brachio::sim::sundials
