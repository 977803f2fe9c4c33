#pragma once
/// @file Identification: the robot's parameters fitted to what it did (`brachio identify`).
///
/// The model is eq. (7) with a known input on each joint: M(q) q̈ + B + k + D q̇ + C sgn q̇ =
/// (τ1, K u), τ1 a measured joint-1 torque (0 for the passive pivot of a brachiator) and u the
/// elbow input (V, or N·m with K = 1 for a torque-controlled drive). It is linear in the base
/// parameters (l1 is measured and fixed)
///
///     β = (m1 rc1² + I1 + m2 l1²,  m2 rc2² + I2,  m2 l1 lc2,  g(m1 lc1 + m2 l1),  g m2 lc2,
///          d1, d2, c1, c2, K,  Ia,  g m1 e1,  g m2 e2,  m2 l1 e2)
///
/// (rc_i² = lc_i² + e_i²; the last four are the optional terms' — armature and centre-of-mass
/// offsets across the links — and 0 without them, when the first ten are the on-axis model's).
/// The drive's lag Td and the sensor offsets o1, o2 do not enter β: the elbow's equation takes
/// the logged input through the lag (LaggedInput), and the angles are the logged ones less the
/// offsets, so the equations' rows depend on them and are rebuilt when they are fitted (in both
/// stages; stage 1's Gauss–Newton sees them through its finite differences). A log window held
/// by arm B (MotionLog::arm) is modelled with ForArm(p, 1) = model::Flipped(p): one physical
/// robot, so arm B's swings constrain the same parameters (and separate m1 from lc1, which one
/// arm's swings cannot).
///
/// and m1, lc1, I1 (and m2, lc2, I2) appear only through them: from motion alone, m1 and lc1
/// are known only as m1·lc1 and m1·lc1² + I1, and with K fitted and no joint-1 torque the whole
/// model is known only up to scale. Fitting works on the physical parameters named by `fit`,
/// the others held at the base model's values, and reports every direction in that space the
/// data does not determine (a singular value of the scaled Jacobian below 1e-9 of the largest,
/// or a standard deviation larger than the parameter's size: its base value, or a physical floor
/// where that is zero) instead of returning a number for it.
///
/// Two stages:
///  1. Inverse dynamics. Each log segment is smoothed by a local cubic least-squares fit in a
///     symmetric window (tricube weights, half-width `smoothing` s; zero-phase, any sampling),
///     which gives q, q̇, q̈ at every sample (from the logged rates, differentiated once, where
///     the log records them; else from the angles); the input is smoothed by the same kernel so
///     both sides of the equation see the same filter. The elbow's equation is written in the
///     input's unit, u = (M q̈ + B + k + D q̇ + C sgn q̇)₂ / K, so that no parameter set fits it
///     trivially by vanishing. Joint i's equation is skipped at samples
///     where |q̇_i| < `stick_speed` (inside the friction cone its Coulomb torque is unknown).
///     Gauss–Newton on the weighted equation residuals (each joint weighted by its own residual
///     RMS), steps limited to the determined subspace, so undetermined directions stay at the
///     base model's values.
///  2. Output error (optional). The hybrid simulator (stick–slip friction as everywhere else)
///     driven by the logged input reproduces each window (`window` s) of the log from its own
///     initial state; Levenberg–Marquardt fits the parameters and every window's initial state
///     to the logged angles within physical bounds (positive masses and K, inertias and friction
///     ≥ 0, lc ≤ l). The windows are not joined by continuity constraints: over a whole swing
///     the double pendulum's sensitivity to its state makes a joined fit ill-conditioned.
///     Derivatives with respect to the parameters and initial states are centred differences of
///     whole window simulations (rtol 1e-9), first with a secant step (1e-3 in scaled units, across
///     the stick–slip kinks) and then a fine one (1e-5). The directions stage 1 left undetermined
///     are held by a stiff penalty.
///  Both stages use one Levenberg–Marquardt (one damping schedule); a parameter on a bound the
///  gradient pushes it through is held there for the step, the others are stepped and clipped.
///
/// Priors and fixed parameters: a prior (value ± σ) on a fitted parameter enters both stages as
/// one more residual row, (p − value)/σ, weighted as a measurement beside the data's own rows
/// (scaled by the stage's residual standard deviation, so that the covariance below is that of
/// the data and the prior together); the reported σ then reflects it, and a direction the data
/// alone leave undetermined (m1 with lc1 and I1) is determined by the prior. A fixed parameter
/// is held at its value (the base model's by default), not fitted, listed in the table as fixed
/// with σ 0, and never reported at a bound.
///
/// A fitted parameter that ends on its physical bound (within 1e-6 of its size) or outside the
/// physically possible (an inertia above m·lc·(l − lc)) is flagged in its row and the status is
/// "at bound", not "converged".
///
/// Standard deviations are the Gauss–Newton covariance σ² (JᵀJ)⁻¹ of the stage that produced
/// the estimate, with σ² the residual variance; neighbouring residuals of a smoothed log are
/// correlated, so σ² is multiplied by their integrated autocorrelation time (an effective
/// sample count; tests/identify_cli_test.cc checks the coverage over seeds).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "brachio/ident/motion_log.h"
#include "brachio/model/parameters.h"

namespace brachio::ident {

/// The parameters `--fit` may name, in the order reports list them: eq. (7)'s, then the
/// optional terms of a real robot (AddedTerms()).
const std::vector<std::string>& FittableParameters();
/// The optional terms (model/parameters.h) `--fit` may name: Ia, e1, e2, Td, o1, o2. Each is
/// fitted only when named (`all` means eq. (7)'s parameters without them).
const std::vector<std::string>& AddedTerms();
/// The field (unit, bounds, meaning) of fittable parameter `name`. Throws InputError(flag, name)
/// naming the fittable parameters for another name.
const model::ParameterField& FittableField(const std::string& name, const std::string& flag);
/// The base-parameter names, in the order of β above, then the optional terms' four.
const std::vector<std::string>& BaseParameterNames();
using BaseVector = Eigen::Matrix<double, 14, 1>;
/// β(p), in the order of BaseParameterNames(). With Ia = e1 = e2 = 0 the first ten are the
/// on-axis model's, bit for bit, and the last four are 0.
BaseVector BaseParameters(const model::Parameters& p) noexcept;
/// The two-link parameters of the same robot held by `arm` (0: arm A, the parameters as they
/// are; 1: arm B, model::Flipped). A log window marked as held by arm B is modelled with them.
model::Parameters ForArm(const model::Parameters& p, int arm) noexcept;
/// The first-order lag τ̇ = (u − τ)/Td of a piecewise-linear input (values u at times t),
/// solved exactly on each interval, from rest at u[0]: τ at each time. Td = 0: u itself.
std::vector<double> LaggedInput(const std::vector<double>& t, const std::vector<double>& u, double Td);

/// A `--fit` list resolved (`all` expanded), in FittableParameters() order. Throws
/// InputError("--fit", name) for a name that is not fittable, or K with a torque input.
std::vector<std::string> ResolveFit(const std::vector<std::string>& requested, InputUnit input);

/// What is known of a fitted parameter before the fit (a weighed mass, a datasheet inertia): the
/// estimate is pulled towards `value` with the weight of a measurement of standard deviation
/// `sigma` (both SI).
struct Prior {
  std::string name;  ///< one of the fitted parameters
  double value = 0.0;
  double sigma = 0.0;  ///< > 0
};

/// A parameter held at a value and not fitted.
struct FixedParameter {
  std::string name;             ///< one of FittableParameters()
  std::optional<double> value;  ///< SI; empty: the base model's value
};

/// A priors file (`brachio identify --priors FILE`): priors and fixed parameters with units, e.g.
/// `priors: {m1: {value: 1.0419 kg, sigma: 5 g}}` and `fixed: {d1: 0 N*m*s/rad}`.
struct PriorsFile {
  std::vector<Prior> priors;
  std::vector<FixedParameter> fixed;
};
/// Reads one. Throws InputError(path, field) naming the field.
PriorsFile ReadPriorsFile(const std::string& path);
/// The format as a Markdown table, from its description (docs/formats.md).
std::string PriorsFormatReference();

struct IdentifyOptions {
  std::vector<std::string> fit;  ///< names from FittableParameters()
  std::vector<Prior> priors;     ///< on fitted parameters (not on fixed ones)
  std::vector<FixedParameter> fixed;  ///< removed from `fit` and held; reported as fixed
  InputUnit input = InputUnit::kVolt;  ///< kNewtonMetre: K is 1 N·m per unit and cannot be fitted
  double smoothing = 0.05;       ///< half-width of the smoothing window, s
  double stick_speed = 0.05;     ///< joint equations skipped below this |q̇_i|, rad/s
  bool refine = true;            ///< run stage 2 (output error)
  double window = 0.5;           ///< stage 2: window length, s
  int max_windows = 40;          ///< stage 2: windows are lengthened to about this many (at least one per segment)
  int max_iterations = 200;      ///< stage 2: Levenberg–Marquardt iterations
};

/// How well a model reproduces one log.
struct FitErrors {
  std::string log;               ///< path (with its window, if any)
  std::size_t samples = 0;
  double theta1_rms = 0.0;       ///< simulated (window by window from logged states) vs logged, rad
  double theta2_rms = 0.0;       ///< rad
  double torque_rms = 0.0;       ///< inverse-dynamics elbow residual, in the input's unit × K (N·m)
  double torque_rms_measured = 0.0;  ///< RMS of K·u itself, the scale of torque_rms, N·m
  double joint1_rms = 0.0;       ///< joint-1 equation residual, N·m
};

/// One row of the parameter table.
struct FittedParameter {
  std::string name;
  double base = 0.0;       ///< the base model's value, SI
  double value = 0.0;      ///< identified, SI; an undetermined one moves only along the determined directions
  double sigma = 0.0;      ///< standard deviation, SI (NaN when not determined)
  /// false: more than 1 % of it (in scaled units) lies in directions the data could not
  /// determine (`undetermined`), which are held at the base model's values.
  bool determined = true;
  /// Empty when the value is inside the physically possible; else one sentence naming the bound
  /// it ends on (a mass at its floor, friction or an inertia at 0, lc at 0 or at l) or the limit it
  /// exceeds (an inertia about the centre of mass above m·lc·(l − lc), the most a link whose mass
  /// lies on its axis between its joint and its end can have).
  std::string bound;
  /// Which: on its bound (true) or outside the physically possible inside its bounds (false).
  bool on_bound = false;
  bool fixed = false;      ///< held at `value` (IdentifyOptions::fixed), not fitted: sigma 0
  bool has_prior = false;  ///< a prior entered its fit (IdentifyOptions::priors)
};

enum class IdentifyStatus {
  kConverged,
  kNotConverged,       ///< stage 2 stopped without converging (the stage-1 result is kept)
  kNoInformation,      ///< nothing fitted could be determined from the data
  kNumericalFailure,
  /// The fit converged, but a fitted parameter ends on a physical bound or outside the physically
  /// possible (FittedParameter::bound): the data pull it past what a robot can be, so the model
  /// structure or the logs, not the number, is what to question.
  kAtBound,
};
inline constexpr ChoiceName<IdentifyStatus> kIdentifyStatusNames[] = {
    {"converged", IdentifyStatus::kConverged},
    {"not converged", IdentifyStatus::kNotConverged},
    {"no information", IdentifyStatus::kNoInformation},
    {"numerical failure", IdentifyStatus::kNumericalFailure},
    {"at bound", IdentifyStatus::kAtBound}};
constexpr NameList<IdentifyStatus> Names(IdentifyStatus) noexcept { return kIdentifyStatusNames; }
inline const char* IdentifyStatusName(IdentifyStatus status) noexcept { return NameOf(status, "?"); }

struct IdentifyResult {
  IdentifyStatus status = IdentifyStatus::kConverged;
  std::string message;
  model::Parameters parameters;             ///< identified (the base model's values where not fitted)
  std::vector<FittedParameter> table;       ///< one per fitted parameter
  Eigen::MatrixXd correlation;              ///< between the fitted parameters (NaN rows: undetermined)
  /// The base parameters β with standard deviations, for the ones the fit changes.
  std::vector<FittedParameter> base_table;
  /// The combinations the data did not determine, one sentence each
  /// ("m1 and lc1 move together (0.71 m1 − 0.70 lc1): only their combinations are determined").
  std::vector<std::string> undetermined;
  std::vector<FitErrors> fit_errors;        ///< per log, of the returned parameters
  std::vector<FitErrors> base_errors;       ///< per log, of the base model (for comparison)
  std::size_t equations = 0;                ///< stage-1 equations used
  double effective_samples = 0.0;           ///< stage-1 equations / the residuals' autocorrelation time
  int stage2_iterations = 0;
  bool refined = false;                     ///< stage 2 ran and its result was taken
  std::vector<std::string> notes;           ///< what the fit assumed or skipped
};

/// Fits `base`'s parameters named by options.fit to the logs. Throws InputError for a bad fit
/// name or an impossible request (K with --input torque); numerical trouble is a status.
IdentifyResult Identify(const std::vector<MotionLog>& logs, const model::Parameters& base,
                        const IdentifyOptions& options);

/// Fit errors of `p` on logs not used in the fit (the same figures as IdentifyResult::fit_errors).
std::vector<FitErrors> Evaluate(const std::vector<MotionLog>& logs, const model::Parameters& p,
                                const IdentifyOptions& options);

/// Whether data the fit did not use supports one added term (AddedTerms()) named in the fit: the
/// held-out errors of the fit with it and of the same fit without it (the term held at the base
/// model's value). Supported: with the term neither the held-out θ2 RMS nor the held-out
/// elbow-torque residual is higher, and one of them is lower by 1 % or more.
struct TermSupport {
  std::string term;
  double theta2_with = 0.0, theta2_without = 0.0;  ///< held-out θ2 RMS, pooled over the held-out logs, rad
  double torque_with = 0.0, torque_without = 0.0;  ///< held-out elbow-torque residual RMS, pooled, N·m
  bool supported = false;
};
struct TermSupportReport {
  /// What was held out: "the --validate logs", or "alternate windows (fitted on windows 1, 3, ...,
  /// held out 2, 4, ...)" when there are none; empty when nothing could be held out.
  std::string held_out;
  std::vector<TermSupport> terms;  ///< one per added term in options.fit
};
/// The report for the added terms in options.fit: held out `validation` when it is not empty
/// (`fitted` is then the fit on `logs` with every term), else every second window of `logs`
/// (each fit on the others, with and without the term).
TermSupportReport AssessAddedTerms(const std::vector<MotionLog>& logs, const std::vector<MotionLog>& validation,
                                   const model::Parameters& base, const IdentifyOptions& options,
                                   const IdentifyResult& fitted);

/// The log beside the model: at each sample the logged angles and the model's, simulated window
/// by window (IdentifyOptions::window) from the smoothed log's state at each window's start. The
/// first and last `smoothing` s of each segment are left out (no symmetric smoothing window there).
struct ComparisonSample {
  double t = 0.0, theta1_log = 0.0, theta2_log = 0.0, theta1_model = 0.0, theta2_model = 0.0, input = 0.0;
};
std::vector<ComparisonSample> Compare(const MotionLog& log, const model::Parameters& p, const IdentifyOptions& options);

/// The inverse dynamics beside the log: at each smoothed sample where the elbow's equation is
/// used (stage 1), the elbow torque the log applied (K·u) and the one the model needs for the
/// smoothed motion, and joint 1's residual (what the model needs minus the measured joint-1
/// torque, 0 for a passive pivot), N·m.
struct TorqueSample {
  double t = 0.0, elbow_log = 0.0, elbow_model = 0.0, joint1_residual = 0.0;
};
std::vector<TorqueSample> TorqueComparison(const MotionLog& log, const model::Parameters& p, const IdentifyOptions& options);

/// A log with a known answer: `plant` driven from hanging at rest by 3, 2 and 1 V sines at 0.7,
/// 1.9 and 3.3 Hz for `duration` s, sampled every 3–5 ms (seeded), with Gaussian noise of
/// `noise` rad on the angles and 20·noise rad/s on the rates. Empty if the simulation fails.
MotionLog SyntheticSwingLog(const model::Parameters& plant, double duration, double noise, unsigned seed);

/// True when the log's rate columns are recorded (finite) at 90 % or more of [begin, end): then
/// stage 1 takes q̇ from them and q̈ as their first derivative instead of the angles' second.
bool HasRates(const MotionLog& log, std::size_t begin, std::size_t end);

/// A smoothed segment: q, q̇, q̈ and the input at each sample (local cubic fit, see above).
struct SmoothedSegment {
  std::vector<double> t;
  std::vector<Eigen::Vector2d> q, qd, qdd;
  std::vector<double> input, joint1_torque;
};
SmoothedSegment Smooth(const MotionLog& log, std::size_t begin, std::size_t end, double half_width);

}  // namespace brachio::ident
