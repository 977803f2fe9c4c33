// The Dormand–Prince 5(4) pair with its fourth-order continuous extension, for the simulator's
// six-state hybrid system, behind the Integrator interface (integrator_internal.h).
//
// Why not a SUNDIALS stepper for this one: on a six-element state every SUNDIALS step goes
// through generic N_Vector operations, stop-time and root-check machinery, and that per-step
// overhead is 2–4 times the right-hand side itself (README.md, "The simulator", has the profile
// and the methods' figures, which bench/bench_methods.cc measures). Here the state is a
// fixed-size array, the stages are plain loops, and the guards are checked once per step: the
// cost of a step is its six right-hand sides.
//
// The method (Dormand & Prince 1980; Hairer, Nørsett & Wanner, Solving ODEs I, sec. II.5–6):
// seven stages, the last at the new point (first same as last), fifth-order propagation,
// fourth-order error estimate, a PI step-size controller, and a dense output of order four
// (Shampine 1986) for sampling and root location.
//
// Roots: after each accepted step the guards are evaluated at its end; for each guard that went
// from positive to negative, the crossing is located on the dense output by the Illinois
// variant of regula falsi, and the earliest is returned (with every guard that crosses within
// the time tolerance of it). The next Step continues from that root within the same step.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "integrator_internal.h"

namespace brachio::sim {
namespace {

// Butcher tableau of DOPRI5.
constexpr double c2 = 1.0 / 5.0, c3 = 3.0 / 10.0, c4 = 4.0 / 5.0, c5 = 8.0 / 9.0;
constexpr double a21 = 1.0 / 5.0;
constexpr double a31 = 3.0 / 40.0, a32 = 9.0 / 40.0;
constexpr double a41 = 44.0 / 45.0, a42 = -56.0 / 15.0, a43 = 32.0 / 9.0;
constexpr double a51 = 19372.0 / 6561.0, a52 = -25360.0 / 2187.0, a53 = 64448.0 / 6561.0, a54 = -212.0 / 729.0;
constexpr double a61 = 9017.0 / 3168.0, a62 = -355.0 / 33.0, a63 = 46732.0 / 5247.0, a64 = 49.0 / 176.0,
                 a65 = -5103.0 / 18656.0;
constexpr double a71 = 35.0 / 384.0, a73 = 500.0 / 1113.0, a74 = 125.0 / 192.0, a75 = -2187.0 / 6784.0,
                 a76 = 11.0 / 84.0;
// The error estimate: fifth-order weights minus the embedded fourth-order ones.
constexpr double e1 = 71.0 / 57600.0, e3 = -71.0 / 16695.0, e4 = 71.0 / 1920.0, e5 = -17253.0 / 339200.0,
                 e6 = 22.0 / 525.0, e7 = -1.0 / 40.0;
// The continuous extension's extra weights.
constexpr double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                 d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                 d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;

// The stepper on a state of N components of which the first kErrorSize are error-controlled
// (the rest, sensitivities, follow the state's steps). Guards see the whole state.
constexpr int kErrorSize = 6;

template <int N>
class Dopri5Engine final : public Integrator {
 public:
  using Vec = std::array<double, N>;
  static constexpr int kMaxGuards = 64;

  Dopri5Engine(int n_guards, OdeSystem& system, const IntegratorOptions& options)
      : system_(&system), n_guards_(n_guards), rtol_(options.rtol), atol_(options.atol),
        max_step_(options.max_step > 0.0 ? options.max_step : std::numeric_limits<double>::infinity()) {
    if (n_guards < 0 || n_guards > kMaxGuards) throw std::runtime_error("dopri5: at most 64 guards");
  }

  bool Reset(double t, const double* y) noexcept override {
    t_ = t_end_ = t;
    std::copy(y, y + N, y_.begin());
    y_end_ = y_;
    have_step_ = false;
    fsal_valid_ = false;
    if (n_guards_ > 0) {
      system_->Guards(t, y_.data(), g_.data());
    }
    return true;
  }

  StepOutcome Step(double t_stop, double* t_out, double* y_out) override {
    // Roots left in the rest of the last step, after one returned inside it.
    if (have_step_ && t_ < t_end_) {
      if (FindRoot(t_end_)) return Report(StepOutcome::kRoot, t_out, y_out);
      t_ = t_end_;
      y_ = y_end_;
      g_ = g_end_;
      if (t_ == t_stop_of_step_) return Report(StepOutcome::kStopTime, t_out, y_out);
      return Report(StepOutcome::kStep, t_out, y_out);
    }
    if (!(t_stop > t_)) {
      last_error_ = "dopri5: the stop time is not ahead of the current time";
      return Report(StepOutcome::kFailure, t_out, y_out);
    }
    if (!fsal_valid_) {
      if (!Rhs(t_, y_, k1_)) return Fail("the right-hand side failed at the start of a step", t_out, y_out);
      fsal_valid_ = true;
    }
    if (!(h_ > 0.0)) h_ = InitialStep(t_stop);
    for (int attempt = 0;; ++attempt) {
      if (attempt > 60) return Fail("the step size could not be reduced enough to pass the error test", t_out, y_out);
      double h = std::min(h_, max_step_);
      bool to_stop = false;
      if (t_ + 1.01 * h >= t_stop) {  // do not leave a sliver before the stop time
        h = t_stop - t_;
        to_stop = true;
      }
      if (!(h > 16.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t_)))) {
        return Fail("the step size fell below the time's resolution", t_out, y_out);
      }
      double err = 0.0;
      if (!Attempt(h, &err)) {  // non-finite right-hand side: retry smaller
        ++failures_;
        h_ = 0.25 * h;
        continue;
      }
      if (err <= 1.0) {
        ++steps_;
        // PI control (Hairer & Wanner: β = 0.04, safety 0.9, factors in [0.2, 10]).
        const double fac = err > 0.0 ? 0.9 * std::pow(err, -0.2 + 0.75 * kBeta) * std::pow(err_previous_, kBeta) : 10.0;
        double h_next = h * std::clamp(fac, 0.2, rejected_last_ ? 1.0 : 10.0);
        err_previous_ = std::max(err, 1e-4);
        rejected_last_ = false;
        h_previous_ = h;
        t_start_ = t_;
        t_end_ = to_stop ? t_stop : t_ + h;
        y_end_ = y_new_;
        t_stop_of_step_ = to_stop ? t_stop : std::numeric_limits<double>::quiet_NaN();
        PrepareDenseOutput(h);
        k1_ = k7_;  // first same as last
        have_step_ = true;
        if (!to_stop || h_next < h_) h_ = h_next;  // a step cut short by the stop time keeps its size
        if (n_guards_ > 0) {
          system_->Guards(t_end_, y_end_.data(), g_end_.data());
          if (FindRoot(t_end_)) return Report(StepOutcome::kRoot, t_out, y_out);
        }
        t_ = t_end_;
        y_ = y_end_;
        g_ = g_end_;
        return Report(to_stop ? StepOutcome::kStopTime : StepOutcome::kStep, t_out, y_out);
      }
      ++failures_;
      rejected_last_ = true;
      h_ = h * std::max(0.2, 0.9 * std::pow(err, -0.2));
    }
  }

  bool Interpolate(double t, double* y) const override {
    if (!have_step_) return false;
    const double span = t_end_ - t_start_;
    const double slack = 1e-12 * std::max(std::abs(t_end_), 1.0);
    if (t < t_start_ - slack || t > t_end_ + slack) return false;
    if (t == t_end_) {
      std::copy(y_end_.begin(), y_end_.end(), y);
      return true;
    }
    const double s = span > 0.0 ? (t - t_start_) / span : 0.0;
    const double s1 = 1.0 - s;
    for (int i = 0; i < N; ++i) y[i] = r1_[i] + s * (r2_[i] + s1 * (r3_[i] + s * (r4_[i] + s1 * r5_[i])));
    return true;
  }

  void RootsFound(int* flags) const override { std::copy(flags_.begin(), flags_.begin() + n_guards_, flags); }

  long Steps() const override { return steps_; }
  long Failures() const override { return failures_; }
  const std::string& LastError() const noexcept override { return last_error_; }

 private:
  static constexpr double kBeta = 0.04;

  bool Rhs(double t, const Vec& y, Vec& f) {
    if (system_->Rhs(t, y.data(), f.data()) != 0) return false;
    for (double v : f) {
      if (!std::isfinite(v)) return false;
    }
    return true;
  }

  // One trial step of size h from (t_, y_) with k1_ = f(t_, y_): y_new_, k7_ and the error norm.
  bool Attempt(double h, double* err) {
    Vec z;
    for (int i = 0; i < N; ++i) z[i] = y_[i] + h * a21 * k1_[i];
    if (!Rhs(t_ + c2 * h, z, k2_)) return false;
    for (int i = 0; i < N; ++i) z[i] = y_[i] + h * (a31 * k1_[i] + a32 * k2_[i]);
    if (!Rhs(t_ + c3 * h, z, k3_)) return false;
    for (int i = 0; i < N; ++i) z[i] = y_[i] + h * (a41 * k1_[i] + a42 * k2_[i] + a43 * k3_[i]);
    if (!Rhs(t_ + c4 * h, z, k4_)) return false;
    for (int i = 0; i < N; ++i) z[i] = y_[i] + h * (a51 * k1_[i] + a52 * k2_[i] + a53 * k3_[i] + a54 * k4_[i]);
    if (!Rhs(t_ + c5 * h, z, k5_)) return false;
    for (int i = 0; i < N; ++i) {
      z[i] = y_[i] + h * (a61 * k1_[i] + a62 * k2_[i] + a63 * k3_[i] + a64 * k4_[i] + a65 * k5_[i]);
    }
    if (!Rhs(t_ + h, z, k6_)) return false;
    for (int i = 0; i < N; ++i) {
      y_new_[i] = y_[i] + h * (a71 * k1_[i] + a73 * k3_[i] + a74 * k4_[i] + a75 * k5_[i] + a76 * k6_[i]);
    }
    if (!Rhs(t_ + h, y_new_, k7_)) return false;
    double sum = 0.0;
    for (int i = 0; i < kErrorSize; ++i) {
      const double e = h * (e1 * k1_[i] + e3 * k3_[i] + e4 * k4_[i] + e5 * k5_[i] + e6 * k6_[i] + e7 * k7_[i]);
      const double scale = atol_ + rtol_ * std::max(std::abs(y_[i]), std::abs(y_new_[i]));
      sum += (e / scale) * (e / scale);
    }
    *err = std::sqrt(sum / kErrorSize);
    return std::isfinite(*err);
  }

  void PrepareDenseOutput(double h) {
    for (int i = 0; i < N; ++i) {
      const double dy = y_new_[i] - y_[i];
      const double bspl = h * k1_[i] - dy;
      r1_[i] = y_[i];
      r2_[i] = dy;
      r3_[i] = bspl;
      r4_[i] = dy - h * k7_[i] - bspl;
      r5_[i] = h * (d1 * k1_[i] + d3 * k3_[i] + d4 * k4_[i] + d5 * k5_[i] + d6 * k6_[i] + d7 * k7_[i]);
    }
  }

  // Hairer's starting step: from the sizes of y, f and an estimate of the second derivative.
  double InitialStep(double t_stop) {
    double d0 = 0.0, d1s = 0.0;
    for (int i = 0; i < kErrorSize; ++i) {
      const double sc = atol_ + rtol_ * std::abs(y_[i]);
      d0 += (y_[i] / sc) * (y_[i] / sc);
      d1s += (k1_[i] / sc) * (k1_[i] / sc);
    }
    d0 = std::sqrt(d0 / kErrorSize);
    d1s = std::sqrt(d1s / kErrorSize);
    double h0 = (d0 < 1e-5 || d1s < 1e-5) ? 1e-6 : 0.01 * d0 / d1s;
    h0 = std::min({h0, t_stop - t_, max_step_});
    Vec z, f;
    for (int i = 0; i < N; ++i) z[i] = y_[i] + h0 * k1_[i];
    if (!Rhs(t_ + h0, z, f)) return h0;
    double d2 = 0.0;
    for (int i = 0; i < kErrorSize; ++i) {
      const double sc = atol_ + rtol_ * std::abs(y_[i]);
      d2 += ((f[i] - k1_[i]) / sc) * ((f[i] - k1_[i]) / sc);
    }
    d2 = std::sqrt(d2 / kErrorSize) / h0;
    const double dmax = std::max(d1s, d2);
    const double h1 = dmax <= 1e-15 ? std::max(1e-6, 1e-3 * h0) : std::pow(0.01 / dmax, 0.2);
    return std::min({100.0 * h0, h1, max_step_});
  }

  // Looks for the earliest guard crossing (positive to negative) in (t_, t_hi] on the dense
  // output. On success sets t_, y_, g_ to the root and flags_ to the guards that crossed there.
  bool FindRoot(double t_hi) {
    std::array<double, kMaxGuards> g_hi;
    if (t_hi == t_end_) {
      g_hi = g_end_;
    } else {
      Vec y_hi;
      Interpolate(t_hi, y_hi.data());
      system_->Guards(t_hi, y_hi.data(), g_hi.data());
    }
    const auto crosses = [this](const std::array<double, kMaxGuards>& lo, const std::array<double, kMaxGuards>& hi) {
      for (int k = 0; k < n_guards_; ++k) {
        if (lo[k] > 0.0 && hi[k] <= 0.0) return true;
      }
      return false;
    };
    if (!crosses(g_, g_hi)) return false;
    const double tol = 100.0 * std::numeric_limits<double>::epsilon() * (std::abs(t_hi) + std::abs(h_previous_));
    double t_lo = t_;
    std::array<double, kMaxGuards> g_lo = g_, g_mid;
    Vec y_mid;
    // Illinois: the secant of the crossing guard with the largest |g_hi|/(g_lo − g_hi); when the
    // same end is kept twice, the kept end's value counts half (alpha weighs g_lo).
    double alpha = 1.0;
    int side_previous = 0;
    for (int iteration = 0; iteration < 200 && t_hi - t_lo > tol; ++iteration) {
      int pick = -1;
      double best = -1.0;
      for (int k = 0; k < n_guards_; ++k) {
        if (!(g_lo[k] > 0.0 && g_hi[k] <= 0.0)) continue;
        const double measure = -g_hi[k] / (g_lo[k] - g_hi[k]);
        if (measure > best) best = measure, pick = k;
      }
      double t_mid = t_hi - (t_hi - t_lo) * g_hi[pick] / (g_hi[pick] - alpha * g_lo[pick]);
      t_mid = std::clamp(t_mid, t_lo + 0.5 * tol, t_hi - 0.5 * tol);
      Interpolate(t_mid, y_mid.data());
      system_->Guards(t_mid, y_mid.data(), g_mid.data());
      const int side = crosses(g_lo, g_mid) ? 1 : 2;  // 1: the root is below t_mid
      if (side == 1) {
        t_hi = t_mid;
        g_hi = g_mid;
      } else {
        t_lo = t_mid;
        g_lo = g_mid;
      }
      alpha = side != side_previous ? 1.0 : (side == 1 ? 0.5 * alpha : 2.0 * alpha);
      side_previous = side;
    }
    // The root is the upper end, where every crossing guard is at or past zero. Those guards
    // are then non-positive in g_, so the rest of the step does not find them again.
    for (int k = 0; k < n_guards_; ++k) flags_[k] = (g_lo[k] > 0.0 && g_hi[k] <= 0.0) ? -1 : 0;  // downward
    if (t_hi == t_end_) {
      y_ = y_end_;
    } else {
      Interpolate(t_hi, y_.data());
    }
    t_ = t_hi;
    g_ = g_hi;
    return true;
  }

  StepOutcome Report(StepOutcome outcome, double* t_out, double* y_out) const {
    *t_out = t_;
    std::copy(y_.begin(), y_.end(), y_out);
    return outcome;
  }
  StepOutcome Fail(const char* why, double* t_out, double* y_out) {
    last_error_ = std::string("dopri5 at t = ") + std::to_string(t_) + " s: " + why;
    return Report(StepOutcome::kFailure, t_out, y_out);
  }

  OdeSystem* system_;
  int n_guards_;
  double rtol_, atol_, max_step_;
  double t_ = 0.0;                 // the time the integration has reached (a root or a step end)
  Vec y_{};
  std::array<double, kMaxGuards> g_{};  // guards at (t_, y_)
  double t_start_ = 0.0, t_end_ = 0.0;  // the last accepted step
  double t_stop_of_step_ = std::numeric_limits<double>::quiet_NaN();
  Vec y_end_{}, y_new_{};
  std::array<double, kMaxGuards> g_end_{};
  Vec k1_{}, k2_{}, k3_{}, k4_{}, k5_{}, k6_{}, k7_{};
  Vec r1_{}, r2_{}, r3_{}, r4_{}, r5_{};  // dense output
  std::array<int, kMaxGuards> flags_{};
  double h_ = 0.0, h_previous_ = 0.0;
  double err_previous_ = 1e-4;
  bool rejected_last_ = false;
  bool have_step_ = false;
  bool fsal_valid_ = false;
  long steps_ = 0, failures_ = 0;
  std::string last_error_;
};

// The simulator's state with forward sensitivities appended: s_k' = J s_k + ∂f/∂p_k for the
// parameters `which[k]` of the system. J s_k + ∂f/∂p_k is the derivative of f along the
// direction (s_k, 1) in (state, parameter) space, formed by one centred difference along it:
// (f(y + e s_k, p_k + e) − f(y − e s_k, p_k − e)) / 2e, two right-hand sides per sensitivity
// (the state and parameter terms taken apart, as the CVODES adapter does, would take four).
// The step e is the smaller of the two that suit each term: step·(1 + |y|∞)/|s_k|∞ for the
// state, step·max(|p_k|, scale) for the parameter, step = sqrt(rtol) clamped to [1e-8, 1e-3].
// Guards see the state part.
class SensitivitySystem final : public OdeSystem {
 public:
  SensitivitySystem(OdeSystem& base, const int* which, int count, double rtol) : base_(base), count_(count) {
    step_ = std::clamp(std::sqrt(rtol), 1e-8, 1e-3);
    double* p = base.parameters();
    for (int k = 0; k < count; ++k) {
      which_[k] = which[k];
      scale_[k] = p[which[k]] != 0.0 ? std::abs(p[which[k]]) : 1.0;
    }
  }
  // GCC speculatively inlines base_.Rhs as this very function (base_ is an OdeSystem&, never a
  // SensitivitySystem) and then warns that the inlined copy reads sensitivities past `z`.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
  int Rhs(double t, const double* y, double* ydot) noexcept override {
    constexpr int n = kErrorSize;
    int flag = base_.Rhs(t, y, ydot);
    if (flag) return flag;
    double y_norm = 0.0;
    for (int i = 0; i < n; ++i) y_norm = std::max(y_norm, std::abs(y[i]));
    double a[n], b[n], z[n];
    for (int k = 0; k < count_; ++k) {
      const double* s = y + n * (k + 1);
      double* out = ydot + n * (k + 1);
      double s_norm = 0.0;
      for (int i = 0; i < n; ++i) s_norm = std::max(s_norm, std::abs(s[i]));
      double& p = base_.parameters()[which_[k]];
      const double p0 = p;
      double e = step_ * std::max(std::abs(p0), scale_[k]);
      if (s_norm > 0.0) e = std::min(e, step_ * (1.0 + y_norm) / s_norm);
      for (int i = 0; i < n; ++i) z[i] = y[i] + e * s[i];
      p = p0 + e;
      flag = base_.Rhs(t, z, a);
      for (int i = 0; i < n; ++i) z[i] = y[i] - e * s[i];
      p = p0 - e;
      flag = flag ? flag : base_.Rhs(t, z, b);
      p = p0;
      if (flag) return flag;
      for (int i = 0; i < n; ++i) out[i] = (a[i] - b[i]) / (2.0 * e);
    }
    return 0;
  }
#pragma GCC diagnostic pop
  void Guards(double t, const double* y, double* g) noexcept override { base_.Guards(t, y, g); }

 private:
  OdeSystem& base_;
  int count_;
  double step_ = 1e-5;
  int which_[Integrator::kMaxSensitivities] = {};
  double scale_[Integrator::kMaxSensitivities] = {};
};

// The Dopri5 integrator the simulator holds: the six-state engine, or, once sensitivities are
// enabled, an engine on the state with its sensitivities appended (the same steps: only the
// state's error is controlled).
class Dopri5 final : public Integrator {
 public:
  Dopri5(int n_guards, OdeSystem& system, const IntegratorOptions& options)
      : system_(system), options_(options), n_guards_(n_guards),
        engine_(std::make_unique<Dopri5Engine<kErrorSize>>(n_guards, system, options)) {}

  bool Reset(double t, const double* y) noexcept override {
    t_reset_ = t;
    std::copy(y, y + kErrorSize, full_);
    return engine_->Reset(t, full_);
  }
  StepOutcome Step(double t_stop, double* t_out, double* y_out) override {
    const StepOutcome outcome = engine_->Step(t_stop, t_out, full_);
    std::copy(full_, full_ + kErrorSize, y_out);
    return outcome;
  }
  bool Interpolate(double t, double* y) const override {
    double full[kErrorSize * (1 + kMaxSensitivities)];
    if (!engine_->Interpolate(t, full)) return false;
    std::copy(full, full + kErrorSize, y);
    return true;
  }
  void RootsFound(int* flags) const override { engine_->RootsFound(flags); }

  bool SupportsSensitivities() const noexcept override { return true; }
  void EnableSensitivities(const int* which, int count, const double* s0) override {
    if (count_ > 0) throw std::logic_error("dopri5: EnableSensitivities called twice");
    if (count < 1 || count > kMaxSensitivities) throw std::logic_error("dopri5: 1 to 4 sensitivities");
    if (!system_.parameters()) throw std::logic_error("dopri5: the system has no parameters");
    for (int k = 0; k < count; ++k) {
      if (which[k] < 0 || which[k] >= system_.parameter_count()) throw std::logic_error("dopri5: no such parameter");
    }
    sensitivity_system_ = std::make_unique<SensitivitySystem>(system_, which, count, options_.rtol);
    steps_before_ = engine_->Steps();
    failures_before_ = engine_->Failures();
    switch (count) {
      case 1: engine_ = std::make_unique<Dopri5Engine<2 * kErrorSize>>(n_guards_, *sensitivity_system_, options_); break;
      case 2: engine_ = std::make_unique<Dopri5Engine<3 * kErrorSize>>(n_guards_, *sensitivity_system_, options_); break;
      case 3: engine_ = std::make_unique<Dopri5Engine<4 * kErrorSize>>(n_guards_, *sensitivity_system_, options_); break;
      default: engine_ = std::make_unique<Dopri5Engine<5 * kErrorSize>>(n_guards_, *sensitivity_system_, options_); break;
    }
    count_ = count;
    ResetSensitivities(s0);
  }
  bool ResetSensitivities(const double* s) override {
    if (count_ == 0) throw std::logic_error("dopri5: ResetSensitivities without EnableSensitivities");
    std::copy(s, s + kErrorSize * count_, full_ + kErrorSize);
    return engine_->Reset(t_reset_, full_);
  }
  int SensitivityCount() const noexcept override { return count_; }
  bool Sensitivities(double* s) const override {
    if (count_ == 0) return false;
    std::copy(full_ + kErrorSize, full_ + kErrorSize * (1 + count_), s);
    return true;
  }

  long Steps() const override { return steps_before_ + engine_->Steps(); }
  long Failures() const override { return failures_before_ + engine_->Failures(); }
  const std::string& LastError() const noexcept override { return engine_->LastError(); }

 private:
  OdeSystem& system_;
  IntegratorOptions options_;
  int n_guards_;
  std::unique_ptr<SensitivitySystem> sensitivity_system_;
  std::unique_ptr<Integrator> engine_;
  int count_ = 0;
  double t_reset_ = 0.0;
  double full_[kErrorSize * (1 + kMaxSensitivities)] = {};  // the state, then the sensitivities
  long steps_before_ = 0, failures_before_ = 0;
};

}  // namespace

std::unique_ptr<Integrator> MakeDopri5Integrator(int n, int n_guards, OdeSystem& system, const IntegratorOptions& options) {
  if (n != 6) throw std::runtime_error("dopri5: built for the simulator's 6-element state");
  return std::make_unique<Dopri5>(n_guards, system, options);
}

}  // namespace brachio::sim
