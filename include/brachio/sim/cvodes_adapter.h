#pragma once
/// @file The one place brachio talks to SUNDIALS CVODES (6.4). Nothing else includes SUNDIALS
/// headers, so an upgrade (6 → 7) touches this file and its .cc alone.
///
/// The integrator advances one internal step at a time (CV_ONE_STEP) with a stop time, reports
/// sign changes of guard functions (each guard is positive inside the current hybrid mode; an
/// event is a crossing to negative), and interpolates the dense output between steps.

#include <memory>
#include <string>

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

/// The equations and guards being integrated. Implementations must not throw or allocate.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  /// ydot = f(t, y). Return 0 on success, > 0 for a recoverable failure, < 0 to abort.
  virtual int Rhs(double t, const double* y, double* ydot) noexcept = 0;
  /// Guard values g(t, y), positive inside the current mode.
  virtual void Guards(double t, const double* y, double* g) noexcept = 0;
};

enum class StepOutcome {
  kStep,      ///< took one internal step
  kRoot,      ///< stopped at a guard crossing (RootsFound tells which)
  kStopTime,  ///< reached the stop time exactly
  kFailure,   ///< the integrator failed (LastError tells why)
};

class CvodesIntegrator {
 public:
  /// Creates the CVODES memory for n states and n_guards guards. Throws std::runtime_error if
  /// SUNDIALS cannot be set up (out of memory, bad options).
  CvodesIntegrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options);
  ~CvodesIntegrator();
  CvodesIntegrator(const CvodesIntegrator&) = delete;
  CvodesIntegrator& operator=(const CvodesIntegrator&) = delete;

  /// (Re)starts the integration at (t, y): after a reset map or a mode change.
  void Reset(double t, const double* y);

  /// Advances by one internal step, stopping at `t_stop` or at a guard crossing.
  /// Writes the time reached and the state there.
  StepOutcome Step(double t_stop, double* t_out, double* y_out);

  /// Dense output at t within the last step. Returns false if t is outside it.
  bool Interpolate(double t, double* y) const;

  /// Enables forward sensitivities dy/dp with respect to one scalar parameter `*parameter`
  /// that OdeSystem::Rhs reads on every call. The sensitivity right-hand side J·s + ∂f/∂p is
  /// formed by centred differences with separate steps: the state along s by
  /// sqrt(rtol)·(1 + |y|∞)/|s|∞, the parameter by sqrt(rtol)·max(|p|, |scale|) (clamped to
  /// [1e-8, 1e-3] relative), perturbing `*parameter` in place and restoring it. Call once,
  /// after construction; `s0` is dy/dp at the start. The steps are chosen by the state's error
  /// test alone (no error control on the sensitivity).
  void EnableSensitivity(double* parameter, double scale, const double* s0);
  /// Restarts the sensitivity at the time of the last Reset() with dy/dp = s.
  void ResetSensitivity(const double* s);
  /// dy/dp at the time the last Step() returned. False if sensitivities are off or failed.
  bool Sensitivity(double* s) const;
  /// dy/dp interpolated at t within the last step.
  bool InterpolateSensitivity(double t, double* s) const;

  /// After kRoot: flags[i] != 0 for each guard that crossed.
  void RootsFound(int* flags) const;

  /// Internal steps taken since construction (over all resets).
  long Steps() const;
  /// Error test and nonlinear-solver failures since construction.
  long Failures() const;
  /// The last failure's message from CVODES.
  const std::string& LastError() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brachio::sim
