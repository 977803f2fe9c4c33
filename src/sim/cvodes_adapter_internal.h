#pragma once
/// @file The one place brachio talks to SUNDIALS CVODES (6.4). Nothing else includes SUNDIALS
/// headers, so an upgrade (6 → 7) touches this file and its .cc alone. Internal to the library
/// (not installed); the simulator and the tests use it.
///
/// The integrator advances one internal step at a time (CV_ONE_STEP) with a stop time, reports
/// sign changes of guard functions (each guard is positive inside the current hybrid mode; an
/// event is a crossing to negative), and interpolates the dense output between steps.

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

  /// The largest number of sensitivities one integration carries.
  static constexpr int kMaxSensitivities = 4;

  /// Enables forward sensitivities dy/dp_k, k = 0..count−1, with respect to the entries
  /// `which[k]` of OdeSystem::parameters(), all in one CVODES solve (Ns = count). Each
  /// sensitivity right-hand side J·s + ∂f/∂p is formed by centred differences with separate
  /// steps: the state along s by sqrt(rtol)·(1 + |y|∞)/|s|∞, the parameter by
  /// sqrt(rtol)·max(|p|, 1) (clamped to [1e-8, 1e-3] relative). Call once, after construction;
  /// `s0` holds the count start values dy/dp_k, n each. The steps are chosen by the state's
  /// error test alone (no error control on the sensitivities).
  void EnableSensitivities(const int* which, int count, const double* s0);
  /// Restarts the sensitivities at the time of the last Reset() with dy/dp_k = s[k·n ..].
  void ResetSensitivities(const double* s);
  /// Number of sensitivities carried (0 when off).
  int SensitivityCount() const noexcept;
  /// dy/dp_k at the time the last Step() returned, for all k (count·n values). False if
  /// sensitivities are off or failed.
  bool Sensitivities(double* s) const;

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
