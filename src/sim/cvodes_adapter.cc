#include "cvodes_adapter_internal.h"

#include <cvodes/cvodes.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "sundials_internal.h"

namespace brachio::sim {
namespace {

constexpr const char* kPackage = "CVODES";
constexpr sundials::StepperCalls kCalls = {kPackage,
                                           {&CVodeSStolerances, "CVodeSStolerances"},
                                           {&CVodeSetMaxNumSteps, "CVodeSetMaxNumSteps"},
                                           {&CVodeSetMaxStep, "CVodeSetMaxStep"},
                                           {&CVodeRootInit, "CVodeRootInit"},
                                           {&CVodeSetRootDirection, "CVodeSetRootDirection"},
                                           {&CVodeSetNoInactiveRootWarn, "CVodeSetNoInactiveRootWarn"}};

}  // namespace

struct CvodesIntegrator::Impl {
  OdeSystem* system = nullptr;
  int n = 0;
  sundials::Context context{kPackage};  // declared before the vectors: destroyed after them
  sundials::Vector y;
  sundials::Vector dense;  // dense-output buffer, created once
  void* memory = nullptr;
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
    sundials::KeepError(code, module, function, message, static_cast<Impl*>(user)->last_error);
  }
  void Check(int flag, const char* what) const { sundials::Check(flag, kPackage, what); }
  bool Refused(const char* call, int flag) noexcept {
    sundials::NoteFailure(call, flag, last_error);
    return false;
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
  }
};

CvodesIntegrator::CvodesIntegrator(int n, int n_guards, OdeSystem& system,
                                   const IntegratorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.system = &system;
  s.n = n;
  s.y.MakeState(n, s.context, kPackage);
  s.dense.MakeCloneOf(s.y, kPackage);
  s.adams = options.method == OdeMethod::kAdams;
  s.rtol = options.rtol;
  s.memory = CVodeCreate(s.adams ? CV_ADAMS : CV_BDF, s.context.get());
  if (!s.memory) throw std::runtime_error("CVODES setup failed in CVodeCreate");
  s.Check(CVodeSetErrHandlerFn(s.memory, &Impl::ErrorHandler, &s), "CVodeSetErrHandlerFn");
  s.Check(CVodeInit(s.memory, &Impl::Rhs, 0.0, s.y.get()), "CVodeInit");
  s.Check(CVodeSetUserData(s.memory, &s), "CVodeSetUserData");
  sundials::SetTolerances(kCalls, s.memory, options);
  if (options.method == OdeMethod::kAdams) {
    s.nonlinear_solver = SUNNonlinSol_FixedPoint(s.y.get(), 0, s.context.get());
    if (!s.nonlinear_solver) throw std::runtime_error("CVODES setup failed in SUNNonlinSol_FixedPoint");
    s.Check(CVodeSetNonlinearSolver(s.memory, s.nonlinear_solver), "CVodeSetNonlinearSolver");
  } else {
    s.matrix = SUNDenseMatrix(n, n, s.context.get());
    s.linear_solver = SUNLinSol_Dense(s.y.get(), s.matrix, s.context.get());
    if (!s.matrix || !s.linear_solver) throw std::runtime_error("CVODES setup failed in SUNLinSol_Dense");
    s.Check(CVodeSetLinearSolver(s.memory, s.linear_solver, s.matrix), "CVodeSetLinearSolver");
  }
  if (options.max_order > 0) s.Check(CVodeSetMaxOrd(s.memory, options.max_order), "CVodeSetMaxOrd");
  sundials::SetStepLimits(kCalls, s.memory, options);
  sundials::SetGuards(kCalls, s.memory, n_guards, &Impl::Guards, s.directions);
}

CvodesIntegrator::~CvodesIntegrator() = default;

bool CvodesIntegrator::Reset(double t, const double* y) noexcept {
  Impl& s = *impl_;
  s.steps_before_reset += s.CurrentSteps();
  s.failures_before_reset += s.CurrentFailures();
  s.y.Assign(y, s.n);
  const int flag = CVodeReInit(s.memory, t, s.y.get());
  if (flag < 0) return s.Refused("CVodeReInit", flag);
  return sundials::RestoreGuardDirections(kCalls, s.memory, s.directions, s.last_error);
}

StepOutcome CvodesIntegrator::Step(double t_stop, double* t_out, double* y_out) {
  Impl& s = *impl_;
  CVodeSetStopTime(s.memory, t_stop);
  realtype t_reached = 0.0;
  const int flag = CVode(s.memory, t_stop, s.y.get(), &t_reached, CV_ONE_STEP);
  *t_out = t_reached;
  s.y.CopyTo(y_out, s.n);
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
  if (CVodeGetDky(s.memory, t, 0, s.dense.get()) != CV_SUCCESS) return false;
  s.dense.CopyTo(y, s.n);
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
  s.sensitivity = N_VCloneVectorArray(count, s.y.get());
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
    s.sensitivity_solver = SUNNonlinSol_FixedPointSens(count, s.y.get(), 0, s.context.get());
    if (!s.sensitivity_solver) throw std::runtime_error("CVODES setup failed in SUNNonlinSol_FixedPointSens");
    s.Check(CVodeSetNonlinearSolverSensStg(s.memory, s.sensitivity_solver), "CVodeSetNonlinearSolverSensStg");
  }
}

bool CvodesIntegrator::ResetSensitivities(const double* values) {
  Impl& s = *impl_;
  if (!s.sensitivity) throw std::logic_error("CvodesIntegrator::ResetSensitivities without EnableSensitivities");
  for (int k = 0; k < s.sensitivity_count; ++k) {
    double* data = N_VGetArrayPointer(s.sensitivity[k]);
    for (int i = 0; i < s.n; ++i) data[i] = values[k * s.n + i];
  }
  const int flag = CVodeSensReInit(s.memory, CV_STAGGERED, s.sensitivity);
  return flag >= 0 || s.Refused("CVodeSensReInit", flag);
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
