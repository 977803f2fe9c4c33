#pragma once
/// @file The integrator interface the simulator steps through, and the factory that picks an
/// implementation by IntegratorOptions::method: the Dormand–Prince 5(4) pair (dopri5.cc, the
/// default), CVODES (Adams, BDF; cvodes_adapter.cc) or ARKODE's explicit Runge-Kutta stepper
/// (ERKStep; arkode_adapter.cc). Nothing but the two SUNDIALS adapters and sundials_internal.h
/// includes SUNDIALS headers. Internal to the library (not installed).
///
/// Each integrator advances one internal step at a time with a stop time, reports sign changes
/// of guard functions (each guard is positive inside the current hybrid mode; an event is a
/// crossing to negative), and interpolates the dense output within the last step.

#include <memory>
#include <string>

#include "brachio/sim/integrator_options.h"

namespace brachio::sim {

/// The equations and guards being integrated. Implementations must not throw or allocate.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  /// ydot = f(t, y). Return 0 on success, > 0 for a recoverable failure, < 0 to abort.
  virtual int Rhs(double t, const double* y, double* ydot) noexcept = 0;
  /// Guard values g(t, y), positive inside the current mode.
  virtual void Guards(double t, const double* y, double* g) noexcept = 0;
  /// The parameter vector the right-hand side reads, owned by the system (nullptr: none).
  /// Forward sensitivities are taken with respect to entries of it: the integrator perturbs an
  /// entry, evaluates Rhs and restores it, exactly as CVODES does with CVodeSetSensParams.
  virtual double* parameters() noexcept { return nullptr; }
  virtual int parameter_count() const noexcept { return 0; }
};

enum class StepOutcome {
  kStep,      ///< took one internal step
  kRoot,      ///< stopped at a guard crossing (RootsFound tells which)
  kStopTime,  ///< reached the stop time exactly
  kFailure,   ///< the integrator failed (LastError tells why)
};

/// One integrator: a start state, steps, roots, dense output and (dopri5 and CVODES; not ARKODE)
/// forward sensitivities. Reset, Step, Interpolate and RootsFound allocate nothing. Numerical
/// trouble is never an exception: Reset and ResetSensitivities return false, Step kFailure, and
/// LastError says why.
class Integrator {
 public:
  virtual ~Integrator() = default;

  /// The largest number of sensitivities one integration carries.
  static constexpr int kMaxSensitivities = 4;

  /// (Re)starts the integration at (t, y): after a reset map or a mode change. False if the
  /// integrator refused (LastError says why).
  virtual bool Reset(double t, const double* y) noexcept = 0;
  /// Advances by one internal step, stopping at `t_stop` or at a guard crossing.
  /// Writes the time reached and the state there.
  virtual StepOutcome Step(double t_stop, double* t_out, double* y_out) = 0;
  /// Dense output at t within the last step. Returns false if t is outside it.
  virtual bool Interpolate(double t, double* y) const = 0;
  /// After kRoot: flags[i] != 0 for each guard that crossed (−1: downward, as SUNDIALS says).
  virtual void RootsFound(int* flags) const = 0;

  /// Whether EnableSensitivities is available.
  virtual bool SupportsSensitivities() const noexcept { return false; }
  /// See CvodesIntegrator::EnableSensitivities. Throws std::logic_error where not supported,
  /// std::runtime_error if the integrator cannot set them up.
  virtual void EnableSensitivities(const int* which, int count, const double* s0);
  /// Restarts the sensitivities at the last Reset's time with dy/dp_k = s[k·n ..]. False if the
  /// integrator refused (LastError says why); throws std::logic_error without EnableSensitivities.
  virtual bool ResetSensitivities(const double* s);
  virtual int SensitivityCount() const noexcept { return 0; }
  virtual bool Sensitivities(double* s) const;

  /// Internal steps taken since construction (over all resets).
  virtual long Steps() const = 0;
  /// Error-test (and nonlinear-solver) failures since construction.
  virtual long Failures() const = 0;
  /// The last failure's message.
  virtual const std::string& LastError() const noexcept = 0;
};

/// The integrator for `options.method`, for n states and n_guards guards. Throws
/// std::runtime_error if SUNDIALS cannot be set up.
std::unique_ptr<Integrator> MakeIntegrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options);

}  // namespace brachio::sim
