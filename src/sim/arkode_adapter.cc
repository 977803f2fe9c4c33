// The explicit Runge-Kutta integrator: SUNDIALS ARKODE's ERKStep (6.4) behind the Integrator
// interface (integrator_internal.h). Between events the brachiation dynamics are smooth and not
// stiff, so a high-order explicit pair takes long steps at tight tolerances; a restart after a
// friction-mode change or a breakpoint costs one step-size estimate, not a multistep method's
// climb back from order 1. No forward sensitivities: runs that ask for them use CVODES.

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "integrator_internal.h"

namespace brachio::sim {
namespace {

ARKODE_ERKTableID TableFor(OdeMethod method) {
  switch (method) {
    case OdeMethod::kArkodeVerner65: return ARKODE_VERNER_8_5_6;
    case OdeMethod::kArkodeFehlberg78: return ARKODE_FEHLBERG_13_7_8;
    case OdeMethod::kArkodeDopri5: return ARKODE_DORMAND_PRINCE_7_4_5;
    default: break;
  }
  throw std::logic_error("ErkIntegrator: not an explicit Runge-Kutta method");
}

class ErkIntegrator final : public Integrator {
 public:
  ErkIntegrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options)
      : system_(&system), n_(n), n_guards_(n_guards), directions_(static_cast<std::size_t>(n_guards), -1) {
    Check(SUNContext_Create(nullptr, &context_), "SUNContext_Create");
    y_ = N_VNew_Serial(n, context_);
    if (!y_) throw std::runtime_error("ARKODE setup failed in N_VNew_Serial");
    N_VConst(0.0, y_);
    Check(N_VEnableFusedOps_Serial(y_, SUNTRUE), "N_VEnableFusedOps_Serial");
    dense_ = N_VClone(y_);
    if (!dense_) throw std::runtime_error("ARKODE setup failed in N_VClone");
    memory_ = ERKStepCreate(&ErkIntegrator::Rhs, 0.0, y_, context_);
    if (!memory_) throw std::runtime_error("ARKODE setup failed in ERKStepCreate");
    Check(ERKStepSetErrHandlerFn(memory_, &ErkIntegrator::ErrorHandler, this), "ERKStepSetErrHandlerFn");
    Check(ERKStepSetUserData(memory_, this), "ERKStepSetUserData");
    Check(ERKStepSetTableNum(memory_, TableFor(options.method)), "ERKStepSetTableNum");
    Check(ERKStepSStolerances(memory_, options.rtol, options.atol), "ERKStepSStolerances");
    // One ERKStepEvolve call is one step here (ARK_ONE_STEP); the simulator keeps its budget.
    Check(ERKStepSetMaxNumSteps(memory_, 100000), "ERKStepSetMaxNumSteps");
    if (options.max_step > 0.0) Check(ERKStepSetMaxStep(memory_, options.max_step), "ERKStepSetMaxStep");
    if (n_guards > 0) {
      Check(ERKStepRootInit(memory_, n_guards, &ErkIntegrator::Guards), "ERKStepRootInit");
      Check(ERKStepSetRootDirection(memory_, directions_.data()), "ERKStepSetRootDirection");
      Check(ERKStepSetNoInactiveRootWarn(memory_), "ERKStepSetNoInactiveRootWarn");
    }
  }

  ~ErkIntegrator() override {
    if (memory_) ERKStepFree(&memory_);
    if (dense_) N_VDestroy(dense_);
    if (y_) N_VDestroy(y_);
    if (context_) SUNContext_Free(&context_);
  }
  ErkIntegrator(const ErkIntegrator&) = delete;
  ErkIntegrator& operator=(const ErkIntegrator&) = delete;

  void Reset(double t, const double* y) override {
    const long steps = CurrentSteps(), failures = CurrentFailures();
    double* data = N_VGetArrayPointer(y_);
    for (int i = 0; i < n_; ++i) data[i] = y[i];
    // The step the last segment ended with is a good first step for the next one: the dynamics
    // on both sides of a friction event or a breakpoint are equally smooth. The error test still
    // decides, and the first segment estimates its own.
    if (last_step_ > 0.0) Check(ERKStepSetInitStep(memory_, last_step_), "ERKStepSetInitStep");
    Check(ERKStepReset(memory_, t, y_), "ERKStepReset");
    // Whether a reset zeroes ARKODE's counters differs between versions: keep what it dropped.
    steps_before_reset_ += steps - CurrentSteps();
    failures_before_reset_ += failures - CurrentFailures();
    if (n_guards_ > 0) Check(ERKStepSetRootDirection(memory_, directions_.data()), "ERKStepSetRootDirection");
  }

  StepOutcome Step(double t_stop, double* t_out, double* y_out) override {
    ERKStepSetStopTime(memory_, t_stop);
    realtype t_reached = 0.0;
    const int flag = ERKStepEvolve(memory_, t_stop, y_, &t_reached, ARK_ONE_STEP);
    *t_out = t_reached;
    const double* data = N_VGetArrayPointer(y_);
    for (int i = 0; i < n_; ++i) y_out[i] = data[i];
    realtype h = 0.0;
    if (ERKStepGetLastStep(memory_, &h) == ARK_SUCCESS && h > 0.0) last_step_ = h;
    switch (flag) {
      case ARK_SUCCESS: return StepOutcome::kStep;
      case ARK_ROOT_RETURN: return StepOutcome::kRoot;
      case ARK_TSTOP_RETURN: return StepOutcome::kStopTime;
      default:
        if (last_error_.empty()) last_error_ = std::string("ERKStepEvolve returned ") + ERKStepGetReturnFlagName(flag);
        return StepOutcome::kFailure;
    }
  }

  bool Interpolate(double t, double* y) const override {
    if (ERKStepGetDky(memory_, t, 0, dense_) != ARK_SUCCESS) return false;
    const double* data = N_VGetArrayPointer(dense_);
    for (int i = 0; i < n_; ++i) y[i] = data[i];
    return true;
  }

  void RootsFound(int* flags) const override { ERKStepGetRootInfo(memory_, flags); }

  long Steps() const override { return steps_before_reset_ + CurrentSteps(); }
  long Failures() const override { return failures_before_reset_ + CurrentFailures(); }
  const std::string& LastError() const noexcept override { return last_error_; }

 private:
  static int Rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<ErkIntegrator*>(user);
    return self->system_->Rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  }
  static int Guards(realtype t, N_Vector y, realtype* g, void* user) {
    static_cast<ErkIntegrator*>(user)->system_->Guards(t, N_VGetArrayPointer(y), g);
    return 0;
  }
  static void ErrorHandler(int code, const char* module, const char* function, char* message, void* user) {
    if (code < 0) static_cast<ErkIntegrator*>(user)->last_error_ = std::string(module) + "/" + function + ": " + message;
  }
  static void Check(int flag, const char* what) {
    if (flag < 0) throw std::runtime_error(std::string("ARKODE setup failed in ") + what);
  }
  long CurrentSteps() const {
    long steps = 0;
    ERKStepGetNumSteps(memory_, &steps);
    return steps;
  }
  long CurrentFailures() const {
    long failures = 0;
    ERKStepGetNumErrTestFails(memory_, &failures);
    return failures;
  }

  OdeSystem* system_;
  int n_;
  int n_guards_;
  SUNContext context_ = nullptr;
  void* memory_ = nullptr;
  N_Vector y_ = nullptr;
  N_Vector dense_ = nullptr;
  std::vector<int> directions_;
  double last_step_ = 0.0;
  long steps_before_reset_ = 0;
  long failures_before_reset_ = 0;
  std::string last_error_;
};

}  // namespace

std::unique_ptr<Integrator> MakeErkIntegrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options) {
  return std::make_unique<ErkIntegrator>(n, n_guards, system, options);
}

}  // namespace brachio::sim
