#include "cvodes_adapter_internal.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace brachio::sim {

struct CvodesIntegrator::Impl {
  OdeSystem* system = nullptr;
  int n = 0;
  int n_guards = 0;
  SUNContext context = nullptr;
  void* memory = nullptr;
  N_Vector y = nullptr;
  N_Vector dense = nullptr;  // dense-output buffer, created once
  SUNNonlinearSolver nonlinear_solver = nullptr;
  SUNNonlinearSolver sensitivity_solver = nullptr;
  N_Vector* sensitivity = nullptr;  // sensitivity_count vectors: dy/dp_k
  int sensitivity_count = 0;
  int which[kMaxSensitivities] = {0, 0, 0, 0};        // indices into system->parameters()
  double scale[kMaxSensitivities] = {1.0, 1.0, 1.0, 1.0};  // typical magnitudes
  double difference_step = 1e-5;
  bool adams = true;
  double rtol = 1e-9;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  std::vector<int> directions;
  long steps_before_reset = 0;
  long failures_before_reset = 0;
  std::string last_error;

  static int Rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    return self->system->Rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  }
  // Sensitivity right-hand side J·s + ∂f/∂p by central differences with separate steps for
  // the state direction and the parameter, each ~sqrt(rtol) relative to its own scale.
  // (CVODES's built-in quotient takes one step for both, the smaller, which at tight
  // tolerances shrinks to ~rtol·|p| and drowns the derivative in round-off.)
  static int SensitivityRhs(int, realtype t, N_Vector y, N_Vector, int is, N_Vector s, N_Vector sdot, void* user,
                            N_Vector tmp1, N_Vector tmp2) {
    auto* self = static_cast<Impl*>(user);
    const int n = self->n;
    const double* yv = N_VGetArrayPointer(y);
    const double* sv = N_VGetArrayPointer(s);
    double* out = N_VGetArrayPointer(sdot);
    double* a = N_VGetArrayPointer(tmp1);
    double* b = N_VGetArrayPointer(tmp2);
    double y_norm = 0.0, s_norm = 0.0;
    for (int i = 0; i < n; ++i) {
      y_norm = std::max(y_norm, std::abs(yv[i]));
      s_norm = std::max(s_norm, std::abs(sv[i]));
    }
    const double step = self->difference_step;
    for (int i = 0; i < n; ++i) out[i] = 0.0;
    if (s_norm > 0.0) {
      const double e = step * (1.0 + y_norm) / s_norm;
      for (int i = 0; i < n; ++i) a[i] = yv[i] + e * sv[i];
      int flag = self->system->Rhs(t, a, out);
      for (int i = 0; i < n; ++i) a[i] = yv[i] - e * sv[i];
      flag = flag ? flag : self->system->Rhs(t, a, b);
      if (flag) return flag;
      for (int i = 0; i < n; ++i) out[i] = (out[i] - b[i]) / (2.0 * e);
    }
    double& p = self->system->parameters()[self->which[is]];
    const double p0 = p;
    const double e = step * std::max(std::abs(p0), self->scale[is]);
    p = p0 + e;
    int flag = self->system->Rhs(t, yv, a);
    p = p0 - e;
    flag = flag ? flag : self->system->Rhs(t, yv, b);
    p = p0;
    if (flag) return flag;
    for (int i = 0; i < n; ++i) out[i] += (a[i] - b[i]) / (2.0 * e);
    return 0;
  }
  static int Guards(realtype t, N_Vector y, realtype* g, void* user) {
    auto* self = static_cast<Impl*>(user);
    self->system->Guards(t, N_VGetArrayPointer(y), g);
    return 0;
  }
  static void ErrorHandler(int code, const char* module, const char* function, char* message,
                           void* user) {
    auto* self = static_cast<Impl*>(user);
    if (code < 0) {
      self->last_error = std::string(module) + "/" + function + ": " + message;
    }
  }
  void Check(int flag, const char* what) const {
    if (flag < 0) throw std::runtime_error(std::string("CVODES setup failed in ") + what);
  }
  long CurrentSteps() const {
    long steps = 0;
    CVodeGetNumSteps(memory, &steps);
    return steps;
  }
  long CurrentFailures() const {
    long err = 0, nonlinear = 0;
    CVodeGetNumErrTestFails(memory, &err);
    CVodeGetNumNonlinSolvConvFails(memory, &nonlinear);
    return err + nonlinear;
  }
  ~Impl() {
    if (memory) CVodeFree(&memory);
    if (nonlinear_solver) SUNNonlinSolFree(nonlinear_solver);
    if (sensitivity_solver) SUNNonlinSolFree(sensitivity_solver);
    if (sensitivity) N_VDestroyVectorArray(sensitivity, sensitivity_count);
    if (linear_solver) SUNLinSolFree(linear_solver);
    if (matrix) SUNMatDestroy(matrix);
    if (dense) N_VDestroy(dense);
    if (y) N_VDestroy(y);
    if (context) SUNContext_Free(&context);
  }
};

CvodesIntegrator::CvodesIntegrator(int n, int n_guards, OdeSystem& system,
                                   const IntegratorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.system = &system;
  s.n = n;
  s.n_guards = n_guards;
  s.Check(SUNContext_Create(nullptr, &s.context), "SUNContext_Create");
  s.y = N_VNew_Serial(n, s.context);
  if (!s.y) throw std::runtime_error("CVODES setup failed in N_VNew_Serial");
  N_VConst(0.0, s.y);
  // Fused vector operations let CVODES do its Nordsieck-array updates in one pass instead of
  // O(q²) separate N_VLinearSum calls; on a 6-element state that overhead dominates a step.
  s.Check(N_VEnableFusedOps_Serial(s.y, SUNTRUE), "N_VEnableFusedOps_Serial");
  s.dense = N_VClone(s.y);
  if (!s.dense) throw std::runtime_error("CVODES setup failed in N_VClone");
  s.adams = options.method == OdeMethod::kAdams;
  s.rtol = options.rtol;
  s.memory = CVodeCreate(s.adams ? CV_ADAMS : CV_BDF, s.context);
  if (!s.memory) throw std::runtime_error("CVODES setup failed in CVodeCreate");
  s.Check(CVodeSetErrHandlerFn(s.memory, &Impl::ErrorHandler, &s), "CVodeSetErrHandlerFn");
  s.Check(CVodeInit(s.memory, &Impl::Rhs, 0.0, s.y), "CVodeInit");
  s.Check(CVodeSetUserData(s.memory, &s), "CVodeSetUserData");
  s.Check(CVodeSStolerances(s.memory, options.rtol, options.atol), "CVodeSStolerances");
  if (options.method == OdeMethod::kAdams) {
    s.nonlinear_solver = SUNNonlinSol_FixedPoint(s.y, 0, s.context);
    if (!s.nonlinear_solver) throw std::runtime_error("CVODES setup failed in SUNNonlinSol_FixedPoint");
    s.Check(CVodeSetNonlinearSolver(s.memory, s.nonlinear_solver), "CVodeSetNonlinearSolver");
  } else {
    s.matrix = SUNDenseMatrix(n, n, s.context);
    s.linear_solver = SUNLinSol_Dense(s.y, s.matrix, s.context);
    if (!s.matrix || !s.linear_solver) throw std::runtime_error("CVODES setup failed in SUNLinSol_Dense");
    s.Check(CVodeSetLinearSolver(s.memory, s.linear_solver, s.matrix), "CVodeSetLinearSolver");
  }
  // One CVode call is one step here (CV_ONE_STEP), so this cap never binds; the simulator
  // keeps its own step budget (SimulationOptions::max_steps).
  s.Check(CVodeSetMaxNumSteps(s.memory, 100000), "CVodeSetMaxNumSteps");
  if (options.max_order > 0) s.Check(CVodeSetMaxOrd(s.memory, options.max_order), "CVodeSetMaxOrd");
  if (options.max_step > 0.0) s.Check(CVodeSetMaxStep(s.memory, options.max_step), "CVodeSetMaxStep");
  if (n_guards > 0) {
    s.Check(CVodeRootInit(s.memory, n_guards, &Impl::Guards), "CVodeRootInit");
    s.directions.assign(static_cast<std::size_t>(n_guards), -1);  // positive → negative only
    s.Check(CVodeSetRootDirection(s.memory, s.directions.data()), "CVodeSetRootDirection");
    s.Check(CVodeSetNoInactiveRootWarn(s.memory), "CVodeSetNoInactiveRootWarn");
  }
}

CvodesIntegrator::~CvodesIntegrator() = default;

void CvodesIntegrator::Reset(double t, const double* y) {
  Impl& s = *impl_;
  s.steps_before_reset += s.CurrentSteps();
  s.failures_before_reset += s.CurrentFailures();
  double* data = N_VGetArrayPointer(s.y);
  for (int i = 0; i < s.n; ++i) data[i] = y[i];
  s.Check(CVodeReInit(s.memory, t, s.y), "CVodeReInit");
  if (s.n_guards > 0) s.Check(CVodeSetRootDirection(s.memory, s.directions.data()), "CVodeSetRootDirection");
}

StepOutcome CvodesIntegrator::Step(double t_stop, double* t_out, double* y_out) {
  Impl& s = *impl_;
  CVodeSetStopTime(s.memory, t_stop);
  realtype t_reached = 0.0;
  const int flag = CVode(s.memory, t_stop, s.y, &t_reached, CV_ONE_STEP);
  *t_out = t_reached;
  const double* data = N_VGetArrayPointer(s.y);
  for (int i = 0; i < s.n; ++i) y_out[i] = data[i];
  switch (flag) {
    case CV_SUCCESS: return StepOutcome::kStep;
    case CV_ROOT_RETURN: return StepOutcome::kRoot;
    case CV_TSTOP_RETURN: return StepOutcome::kStopTime;
    default:
      if (s.last_error.empty()) s.last_error = std::string("CVode returned ") + CVodeGetReturnFlagName(flag);
      return StepOutcome::kFailure;
  }
}

bool CvodesIntegrator::Interpolate(double t, double* y) const {
  Impl& s = *impl_;
  if (CVodeGetDky(s.memory, t, 0, s.dense) != CV_SUCCESS) return false;
  const double* data = N_VGetArrayPointer(s.dense);
  for (int i = 0; i < s.n; ++i) y[i] = data[i];
  return true;
}

void CvodesIntegrator::EnableSensitivities(const int* which, int count, const double* s0) {
  Impl& s = *impl_;
  if (s.sensitivity) throw std::logic_error("CvodesIntegrator::EnableSensitivities called twice");
  if (count < 1 || count > kMaxSensitivities) throw std::logic_error("CvodesIntegrator: 1 to 4 sensitivities");
  double* p = s.system->parameters();
  if (!p) throw std::logic_error("CvodesIntegrator: the system has no parameters");
  for (int k = 0; k < count; ++k) {
    if (which[k] < 0 || which[k] >= s.system->parameter_count()) throw std::logic_error("CvodesIntegrator: no such parameter");
    s.which[k] = which[k];
    s.scale[k] = p[which[k]] != 0.0 ? std::abs(p[which[k]]) : 1.0;
  }
  s.sensitivity = N_VCloneVectorArray(count, s.y);
  if (!s.sensitivity) throw std::runtime_error("CVODES setup failed in N_VCloneVectorArray");
  s.sensitivity_count = count;
  for (int k = 0; k < count; ++k) {
    double* data = N_VGetArrayPointer(s.sensitivity[k]);
    for (int i = 0; i < s.n; ++i) data[i] = s0[k * s.n + i];
  }
  s.difference_step = std::clamp(std::sqrt(s.rtol), 1e-8, 1e-3);
  s.Check(CVodeSensInit1(s.memory, count, CV_STAGGERED, &Impl::SensitivityRhs, s.sensitivity), "CVodeSensInit1");
  s.Check(CVodeSetSensParams(s.memory, p, s.scale, s.which), "CVodeSetSensParams");
  s.Check(CVodeSensEEtolerances(s.memory), "CVodeSensEEtolerances");
  // Difference-quotient sensitivities carry O(sqrt(rtol)²) noise; under error control that noise
  // forces tiny steps at tight tolerances, so the steps follow the state alone.
  s.Check(CVodeSetSensErrCon(s.memory, SUNFALSE), "CVodeSetSensErrCon");
  if (s.adams) {
    // Without this CVODES would attach a Newton solver, which needs a linear solver.
    s.sensitivity_solver = SUNNonlinSol_FixedPointSens(count, s.y, 0, s.context);
    if (!s.sensitivity_solver) throw std::runtime_error("CVODES setup failed in SUNNonlinSol_FixedPointSens");
    s.Check(CVodeSetNonlinearSolverSensStg(s.memory, s.sensitivity_solver), "CVodeSetNonlinearSolverSensStg");
  }
}

void CvodesIntegrator::ResetSensitivities(const double* values) {
  Impl& s = *impl_;
  if (!s.sensitivity) throw std::logic_error("CvodesIntegrator::ResetSensitivities without EnableSensitivities");
  for (int k = 0; k < s.sensitivity_count; ++k) {
    double* data = N_VGetArrayPointer(s.sensitivity[k]);
    for (int i = 0; i < s.n; ++i) data[i] = values[k * s.n + i];
  }
  s.Check(CVodeSensReInit(s.memory, CV_STAGGERED, s.sensitivity), "CVodeSensReInit");
}

int CvodesIntegrator::SensitivityCount() const noexcept { return impl_->sensitivity_count; }

bool CvodesIntegrator::Sensitivities(double* values) const {
  Impl& s = *impl_;
  if (!s.sensitivity) return false;
  realtype t = 0.0;
  if (CVodeGetSens(s.memory, &t, s.sensitivity) != CV_SUCCESS) return false;
  for (int k = 0; k < s.sensitivity_count; ++k) {
    const double* data = N_VGetArrayPointer(s.sensitivity[k]);
    for (int i = 0; i < s.n; ++i) values[k * s.n + i] = data[i];
  }
  return true;
}

void CvodesIntegrator::RootsFound(int* flags) const { CVodeGetRootInfo(impl_->memory, flags); }

long CvodesIntegrator::Steps() const { return impl_->steps_before_reset + impl_->CurrentSteps(); }

long CvodesIntegrator::Failures() const {
  return impl_->failures_before_reset + impl_->CurrentFailures();
}

const std::string& CvodesIntegrator::LastError() const noexcept { return impl_->last_error; }

}  // namespace brachio::sim
