#pragma once
/// @file The one place brachio talks to SUNDIALS CVODES (6.4), behind the Integrator interface
/// (integrator_internal.h); arkode_adapter.cc is the other SUNDIALS adapter (what both set up
/// alike is in sundials_internal.h) and dopri5.cc the integrator that is not SUNDIALS's. Internal
/// to the library (not installed); the simulator and the tests use it.
///
/// The integrator advances one internal step at a time (CV_ONE_STEP) with a stop time, reports
/// sign changes of guard functions (each guard is positive inside the current hybrid mode; an
/// event is a crossing to negative), and interpolates the dense output between steps.

#include <memory>
#include <string>

#include "integrator_internal.h"

namespace brachio::sim {

class CvodesIntegrator final : public Integrator {
 public:
  /// Creates the CVODES memory for n states and n_guards guards. Throws std::runtime_error if
  /// SUNDIALS cannot be set up (out of memory, bad options).
  CvodesIntegrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options);
  ~CvodesIntegrator();
  CvodesIntegrator(const CvodesIntegrator&) = delete;
  CvodesIntegrator& operator=(const CvodesIntegrator&) = delete;

  /// (Re)starts the integration at (t, y): after a reset map or a mode change. False if CVODES
  /// refused (LastError says why).
  bool Reset(double t, const double* y) noexcept override;

  /// Advances by one internal step, stopping at `t_stop` or at a guard crossing.
  /// Writes the time reached and the state there.
  StepOutcome Step(double t_stop, double* t_out, double* y_out) override;

  /// Dense output at t within the last step. Returns false if t is outside it.
  bool Interpolate(double t, double* y) const override;

  /// Enables forward sensitivities dy/dp_k, k = 0..count−1, with respect to the entries
  /// `which[k]` of OdeSystem::parameters(), all in one CVODES solve (Ns = count). Each
  /// sensitivity right-hand side J·s + ∂f/∂p is formed by centred differences with separate
  /// steps: the state along s by h·(1 + |y|∞)/|s|∞, the parameter by h·|p| (h when p = 0),
  /// h = sqrt(rtol) clamped to [1e-8, 1e-3]. Call once, after construction;
  /// `s0` holds the count start values dy/dp_k, n each. The steps are chosen by the state's
  /// error test alone (no error control on the sensitivities).
  bool SupportsSensitivities() const noexcept override { return true; }
  void EnableSensitivities(const int* which, int count, const double* s0) override;
  /// Restarts the sensitivities at the time of the last Reset() with dy/dp_k = s[k·n ..]. False
  /// if CVODES refused (LastError says why); throws std::logic_error without EnableSensitivities.
  bool ResetSensitivities(const double* s) override;
  /// Number of sensitivities carried (0 when off).
  int SensitivityCount() const noexcept override;
  /// dy/dp_k at the time the last Step() returned, for all k (count·n values). False if
  /// sensitivities are off or failed.
  bool Sensitivities(double* s) const override;

  /// After kRoot: flags[i] != 0 for each guard that crossed.
  void RootsFound(int* flags) const override;

  /// Internal steps taken since construction (over all resets).
  long Steps() const override;
  /// Error test and nonlinear-solver failures since construction.
  long Failures() const override;
  /// The last failure's message from CVODES.
  const std::string& LastError() const noexcept override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brachio::sim
