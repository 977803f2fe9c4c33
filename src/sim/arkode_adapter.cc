// The explicit Runge-Kutta integrator: SUNDIALS ARKODE's ERKStep (6.4) behind the Integrator
// interface (integrator_internal.h). Between events the brachiation dynamics are smooth and not
// stiff, so a high-order explicit pair takes long steps at tight tolerances; a restart after a
// friction-mode change or a breakpoint costs one step-size estimate, not a multistep method's
// climb back from order 1. No forward sensitivities: runs that ask for them use CVODES.

#include <arkode/arkode_erkstep.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "integrator_internal.h"
#include "sundials_internal.h"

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

constexpr const char* kPackage = "ARKODE";
constexpr sundials::StepperCalls kCalls = {kPackage,
                                           {&ERKStepSStolerances, "ERKStepSStolerances"},
                                           {&ERKStepSetMaxNumSteps, "ERKStepSetMaxNumSteps"},
                                           {&ERKStepSetMaxStep, "ERKStepSetMaxStep"},
                                           {&ERKStepRootInit, "ERKStepRootInit"},
                                           {&ERKStepSetRootDirection, "ERKStepSetRootDirection"},
                                           {&ERKStepSetNoInactiveRootWarn, "ERKStepSetNoInactiveRootWarn"}};

class ErkIntegrator final : public Integrator {
 public:
  ErkIntegrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options)
      : system_(&system), n_(n), context_(kPackage) {
    y_.MakeState(n, context_, kPackage);
    dense_.MakeCloneOf(y_, kPackage);
    memory_ = ERKStepCreate(&ErkIntegrator::Rhs, 0.0, y_.get(), context_.get());
    if (!memory_) throw std::runtime_error("ARKODE setup failed in ERKStepCreate");
    Check(ERKStepSetErrHandlerFn(memory_, &ErkIntegrator::ErrorHandler, this), "ERKStepSetErrHandlerFn");
    Check(ERKStepSetUserData(memory_, this), "ERKStepSetUserData");
    Check(ERKStepSetTableNum(memory_, TableFor(options.method)), "ERKStepSetTableNum");
    sundials::SetTolerances(kCalls, memory_, options);
    sundials::SetStepLimits(kCalls, memory_, options);
    sundials::SetGuards(kCalls, memory_, n_guards, &ErkIntegrator::Guards, directions_);
  }

  ~ErkIntegrator() override {
    if (memory_) ERKStepFree(&memory_);
  }
  ErkIntegrator(const ErkIntegrator&) = delete;
  ErkIntegrator& operator=(const ErkIntegrator&) = delete;

  bool Reset(double t, const double* y) noexcept override {
    const long steps = CurrentSteps(), failures = CurrentFailures();
    y_.Assign(y, n_);
    // The step the last segment ended with is a good first step for the next one: the dynamics
    // on both sides of a friction event or a breakpoint are equally smooth. The error test still
    // decides, and the first segment estimates its own.
    if (last_step_ > 0.0) {
      const int flag = ERKStepSetInitStep(memory_, last_step_);
      if (flag < 0) return Refused("ERKStepSetInitStep", flag);
    }
    const int flag = ERKStepReset(memory_, t, y_.get());
    if (flag < 0) return Refused("ERKStepReset", flag);
    // Whether a reset zeroes ARKODE's counters differs between versions: keep what it dropped.
    steps_before_reset_ += steps - CurrentSteps();
    failures_before_reset_ += failures - CurrentFailures();
    return sundials::RestoreGuardDirections(kCalls, memory_, directions_, last_error_);
  }

  StepOutcome Step(double t_stop, double* t_out, double* y_out) override {
    ERKStepSetStopTime(memory_, t_stop);
    realtype t_reached = 0.0;
    const int flag = ERKStepEvolve(memory_, t_stop, y_.get(), &t_reached, ARK_ONE_STEP);
    *t_out = t_reached;
    y_.CopyTo(y_out, n_);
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
    if (ERKStepGetDky(memory_, t, 0, dense_.get()) != ARK_SUCCESS) return false;
    dense_.CopyTo(y, n_);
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
    sundials::KeepError(code, module, function, message, static_cast<ErkIntegrator*>(user)->last_error_);
  }
  static void Check(int flag, const char* what) { sundials::Check(flag, kPackage, what); }
  bool Refused(const char* call, int flag) noexcept {
    sundials::NoteFailure(call, flag, last_error_);
    return false;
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
  sundials::Context context_;  // declared before the vectors: destroyed after them
  sundials::Vector y_;
  sundials::Vector dense_;
  void* memory_ = nullptr;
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
