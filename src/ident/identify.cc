// Identification, stage 1 (inverse dynamics by Levenberg–Marquardt on the base-parameter regressor)
// and the shared pieces; stage 2 (output error) is in output_error.cc. See identify.h.

#include "brachio/ident/identify.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "brachio/common/error.h"
#include "brachio/model/dynamics.h"
#include "brachio/common/quantity.h"
#include "brachio/model/model_io.h"
#include "ident_internal.h"
#include "levenberg_marquardt.h"

namespace brachio::ident {

const std::vector<std::string>& AddedTerms() {
  static const std::vector<std::string> names = {"Ia", "e1", "e2", "Td", "o1", "o2"};
  return names;
}

const std::vector<std::string>& FittableParameters() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"m1", "m2", "I1", "I2", "lc1", "lc2", "d1", "d2", "c1", "c2", "K"};
    n.insert(n.end(), AddedTerms().begin(), AddedTerms().end());
    return n;
  }();
  return names;
}

const std::vector<std::string>& BaseParameterNames() {
  static const std::vector<std::string> names = {
      "m1*rc1^2+I1+m2*l1^2", "m2*rc2^2+I2", "m2*l1*lc2", "g*(m1*lc1+m2*l1)", "g*m2*lc2", "d1", "d2", "c1", "c2", "K",
      "Ia", "g*m1*e1", "g*m2*e2", "m2*l1*e2"};
  return names;
}

BaseVector BaseParameters(const model::Parameters& p) noexcept {
  // The offsets' products are exact zeros without them: the first ten stay the on-axis model's.
  BaseVector b;
  b << p.m1 * p.lc1 * p.lc1 + p.m1 * p.e1 * p.e1 + p.I1 + p.m2 * p.l1 * p.l1,
      p.m2 * p.lc2 * p.lc2 + p.m2 * p.e2 * p.e2 + p.I2, p.m2 * p.l1 * p.lc2, p.g * (p.m1 * p.lc1 + p.m2 * p.l1),
      p.g * p.m2 * p.lc2, p.d1, p.d2, p.c1, p.c2, p.K, p.Ia, p.g * p.m1 * p.e1, p.g * p.m2 * p.e2, p.m2 * p.l1 * p.e2;
  return b;
}

model::Parameters ForArm(const model::Parameters& p, int arm) noexcept { return arm == 1 ? model::Flipped(p) : p; }

std::vector<double> LaggedInput(const std::vector<double>& t, const std::vector<double>& u, double Td) {
  if (!(Td > 0.0) || u.empty()) return u;
  std::vector<double> y(u.size());
  y[0] = u[0];
  for (std::size_t i = 1; i < u.size(); ++i) {
    // Exact for u linear on [t[i-1], t[i]]: y = u − slope·Td + (y0 − u0 + slope·Td) e^(−h/Td).
    const double h = t[i] - t[i - 1];
    const double decay = std::exp(-h / Td), rise = -std::expm1(-h / Td);
    const double ramp = h > 0.0 ? (u[i] - u[i - 1]) * Td / h * rise : u[i] - u[i - 1];
    y[i] = u[i] + (y[i - 1] - u[i - 1]) * decay - ramp;
  }
  return y;
}

const model::ParameterField& FittableField(const std::string& name, const std::string& flag) {
  const auto& fittable = FittableParameters();
  const model::ParameterField* f = model::FindParameterField(name);
  if (f == nullptr || std::find(fittable.begin(), fittable.end(), name) == fittable.end())
    throw InputError(flag, name, fmt::format("no such parameter; expected one of {}", fmt::join(fittable, ",")));
  return *f;
}

std::vector<std::string> ResolveFit(const std::vector<std::string>& requested, InputUnit input) {
  std::vector<std::string> fit;
  for (const std::string& name : requested) {
    if (name == "all") {  // eq. (7)'s parameters; the optional terms only when named
      for (const std::string& n : FittableParameters())
        if (!(n == "K" && input == InputUnit::kNewtonMetre) &&
            std::find(AddedTerms().begin(), AddedTerms().end(), n) == AddedTerms().end())
          fit.push_back(n);
      continue;
    }
    if (std::find(FittableParameters().begin(), FittableParameters().end(), name) == FittableParameters().end())
      throw InputError("--fit", name,
                       fmt::format("no such parameter; expected some of {} or all", fmt::join(FittableParameters(), ",")));
    if (name == "K" && input == InputUnit::kNewtonMetre)
      throw InputError("--fit", "K", "the input is a torque (--input torque): K is 1 N*m per N*m and cannot be fitted");
    fit.push_back(name);
  }
  std::vector<std::string> ordered;
  for (const std::string& n : FittableParameters())
    if (std::find(fit.begin(), fit.end(), n) != fit.end()) ordered.push_back(n);
  if (ordered.empty()) throw InputError("--fit", "", "names no parameter");
  return ordered;
}

namespace internal {

double EquationResidual(const Equations& eq, std::size_t i, const BaseVector& row, const BaseVector& beta) {
  // Both equations are divided by K, so that they are in the input's unit and scaling every
  // parameter together (the one direction a log without a joint-1 torque cannot see when K is
  // fitted) leaves them unchanged instead of shrinking them towards a trivial fit. The optional
  // terms' four are added apart: an exact 0 without them.
  const double added = row.tail<4>().dot(beta.tail<4>());
  if (eq.joint[i] == 0) return (row.head<10>().dot(beta.head<10>()) + added - eq.rhs[i]) / beta[9];
  // The elbow: (dynamics − K u)/K = dynamics/K − u.
  return (row.head<9>().dot(beta.head<9>()) + added) / beta[9] + row[9];
}

double EquationResidual(const Equations& eq, std::size_t i, const BaseVector& beta) {
  return EquationResidual(eq, i, eq.rows[i], beta);
}

double& Member(model::Parameters& p, const std::string& name) { return p.*FittableField(name, "--fit").member; }

double Get(const model::Parameters& p, const std::string& name) {
  return Member(const_cast<model::Parameters&>(p), name);
}

// The size a parameter is measured against: its base value, or a floor of the physical scale of
// a brachiator when the base value is zero or tiny.
double Scale(const model::Parameters& base, const std::string& name) {
  const double v = std::abs(Get(base, name));
  double floor = 1e-3;
  if (name == "m1" || name == "m2") floor = 0.05;
  if (name == "I1" || name == "I2") floor = 1e-4;
  if (name == "lc1" || name == "lc2") floor = 0.01;
  if (name == "d1" || name == "d2") floor = 0.005;
  if (name == "c1" || name == "c2") floor = 0.01;
  if (name == "K") floor = 0.01;
  // The armature against a tenth of the elbow's own inertia m2 rc2² + I2 (a geared drive's is
  // often that large), so that one of that size is seen as determined, not as noise about 0.
  if (name == "Ia") floor = std::max(1e-5, 0.1 * (base.m2 * (base.lc2 * base.lc2 + base.e2 * base.e2) + base.I2));
  if (name == "e1" || name == "e2") floor = 0.005;
  if (name == "Td") floor = 0.005;
  if (name == "o1" || name == "o2") floor = 0.01;
  return std::max(v, floor);
}

std::pair<double, double> Bounds(const model::Parameters& p, const std::string& name) {
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  if (name == "m1" || name == "m2" || name == "K") lo = 1e-6;
  if (name == "lc1") hi = p.l1;
  if (name == "lc2") hi = p.l2;
  if (name == "e1") lo = -(hi = p.l1);
  if (name == "e2") lo = -(hi = p.l2);
  if (name == "Td") hi = 1.0;
  if (name == "o1" || name == "o2") lo = -(hi = M_PI);
  return {lo, hi};
}

void Clamp(model::Parameters& p, const std::string& name, std::vector<std::string>* notes) {
  double& v = Member(p, name);
  const auto [lo, hi] = Bounds(p, name);
  const double clamped = std::clamp(v, lo, hi);
  if (clamped != v && notes != nullptr)
    notes->push_back(fmt::format("{} reached its physical bound {} (from {})", name, FormatNumber(clamped), FormatNumber(v)));
  v = clamped;
}

namespace {

// Joint `joint`'s row at sample k of a smoothed segment, the angles less the sensor offsets
// (o1, o2) and `input` the elbow input (lagged): see identify.h for β.
BaseVector Row(const SmoothedSegment& s, std::size_t k, int joint, double o1, double o2, double input) {
  const double q1 = s.q[k][0] - o1, q2 = s.q[k][1] - o2;
  const double v1 = s.qd[k][0], v2 = s.qd[k][1];
  const double a1 = s.qdd[k][0], a2 = s.qdd[k][1];
  const double c2 = std::cos(q2), s2 = std::sin(q2);
  const double s1 = std::sin(q1), s12 = std::sin(q1 + q2), c1 = std::cos(q1), c12 = std::cos(q1 + q2);
  const double sgn1 = v1 > 0 ? 1.0 : (v1 < 0 ? -1.0 : 0.0);
  const double sgn2 = v2 > 0 ? 1.0 : (v2 < 0 ? -1.0 : 0.0);
  BaseVector row;
  if (joint == 0) {
    const double coriolis = 2.0 * v1 * v2 + v2 * v2;
    row << a1, a1 + a2, 2.0 * c2 * a1 + c2 * a2 - s2 * coriolis, s1, s12, v1, 0.0, sgn1, 0.0, 0.0,
        0.0, c1, c12, -2.0 * s2 * a1 - s2 * a2 - c2 * coriolis;
  } else {
    row << 0.0, a1 + a2, c2 * a1 + s2 * v1 * v1, 0.0, s12, 0.0, v2, 0.0, sgn2, -input,
        a2, 0.0, c12, -s2 * a1 + c2 * v1 * v1;
  }
  return row;
}

// A parameter's value with its unit, for sentences ("0.0125 kg*m^2").
std::string WithUnit(double value, const std::string& name) {
  const model::ParameterField* f = model::FindParameterField(name);
  return f ? fmt::format("{:.4g} {}", value, UnitName(f->unit)) : fmt::format("{:.4g}", value);
}

// Why a parameter's lower bound is where it is.
const char* LowerBoundReason(const std::string& name) {
  const char c = name.empty() ? ' ' : name[0];
  if (name == "K" || c == 'm') return "it is kept positive";
  if (c == 'I') return "an inertia cannot be negative";
  if (c == 'd' || c == 'c') return "friction cannot be negative";
  if (name.rfind("lc", 0) == 0) return "the centre of mass on the joint's axis";
  return "its physical bound";
}

}  // namespace

bool SameRows(const Equations& eq, const model::Parameters& p) noexcept {
  return p.o1 == eq.built_at.o1 && p.o2 == eq.built_at.o2 && p.Td == eq.built_at.Td;
}

std::vector<BaseVector> RowsAt(const Equations& eq, const model::Parameters& p) {
  std::vector<std::vector<double>> inputs;
  for (const SmoothedSegment& s : eq.segments) inputs.push_back(LaggedInput(s.t, s.input, p.Td));
  const model::Parameters arms[2] = {p, ForArm(p, 1)};
  std::vector<BaseVector> rows(eq.rhs.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::size_t g = eq.segment[i], k = eq.sample[i];
    const model::Parameters& a = arms[eq.arm[i]];
    rows[i] = Row(eq.segments[g], k, eq.joint[i], a.o1, a.o2, inputs[g][k]);
  }
  return rows;
}

std::string PhysicalLimit(const model::Parameters& p, const model::Parameters& base, const std::string& name,
                          bool* on_bound) {
  const double v = Get(p, name);
  const double tolerance = 1e-6 * Scale(base, name);
  const auto [lo, hi] = Bounds(p, name);
  if (on_bound != nullptr) *on_bound = v <= lo + tolerance || v >= hi - tolerance;
  if (v <= lo + tolerance)
    return fmt::format("{} = {} is on its lower bound {} ({})", name, WithUnit(v, name), WithUnit(lo, name), LowerBoundReason(name));
  if (v >= hi - tolerance)
    return fmt::format("{} = {} is on its upper bound {} (the centre of mass at the link's end)", name, WithUnit(v, name),
                       WithUnit(hi, name));
  if (name == "I1" || name == "I2") {
    // Bhatia–Davis: mass on [0, l] with its mean at lc has a second moment about the mean of at most lc (l − lc).
    const bool first = name == "I1";
    const double m = first ? p.m1 : p.m2, lc = first ? p.lc1 : p.lc2, l = first ? p.l1 : p.l2;
    const double most = m * lc * (l - lc);
    // With lc on a bound its own row says so; the limit then is 0.
    const double lc_tolerance = 1e-6 * Scale(base, first ? "lc1" : "lc2");
    if (lc <= lc_tolerance || lc >= l - lc_tolerance) return {};
    const std::string formula = first ? "m1*lc1*(l1 - lc1)" : "m2*lc2*(l2 - lc2)";
    if (v > most)
      return fmt::format("{} = {} exceeds {} = {}, the most a link whose mass lies on its axis between its joint and "
                         "its end can have",
                         name, WithUnit(v, name), formula, WithUnit(most, name));
  }
  return {};
}

Equations BuildEquations(const std::vector<MotionLog>& logs, const model::Parameters& base,
                         const std::vector<std::string>& fit, const IdentifyOptions& options) {
  Equations eq;
  eq.built_at = base;
  const auto fitted = [&](const char* n) { return std::find(fit.begin(), fit.end(), n) != fit.end(); };
  // A joint's equation at a sample inside its friction cone is skipped only where Coulomb
  // friction matters: fitted or present in the base model.
  const bool coulomb1 = fitted("c1") || base.c1 != 0.0;
  const bool coulomb2 = fitted("c2") || base.c2 != 0.0;
  for (std::size_t li = 0; li < logs.size(); ++li) {
    const MotionLog& log = logs[li];
    for (const auto& [begin, end] : log.segments) {
      const std::size_t g = eq.segments.size();
      eq.segments.push_back(Smooth(log, begin, end, options.smoothing));
      eq.segment_arm.push_back(SegmentArm(log, begin));
      const SmoothedSegment& s = eq.segments.back();
      const int arm = eq.segment_arm.back();
      const auto add = [&](std::size_t k, int joint, double rhs) {
        eq.rhs.push_back(rhs);
        eq.joint.push_back(joint);
        eq.arm.push_back(arm);
        eq.t.push_back(s.t[k]);
        eq.segment.push_back(g);
        eq.sample.push_back(k);
      };
      for (std::size_t k = 0; k < s.t.size(); ++k) {
        if (!(coulomb1 && std::abs(s.qd[k][0]) < options.stick_speed)) add(k, 0, s.joint1_torque[k]);
        if (!(coulomb2 && std::abs(s.qd[k][1]) < options.stick_speed)) add(k, 1, 0.0);
      }
      // Equations of one segment, in time order, for the residual autocorrelation.
      eq.segment_end.push_back(eq.rhs.size());
    }
  }
  eq.rows = RowsAt(eq, base);
  return eq;
}

}  // namespace internal

namespace {

using internal::Equations;

// The stage-1 equations' residuals and derivatives in scaled coordinates z = p/scale.
struct Stage1 {
  const Equations& eq;
  const model::Parameters& base;
  const std::vector<std::string>& fit;
  Eigen::VectorXd scale;
  Eigen::Vector2d weight = Eigen::Vector2d::Ones();  // per joint equation: 1 / residual RMS
  std::vector<internal::PriorRow> priors = {};
  double prior_weight = 0.0;  // the priors' rows' factor (the residual standard deviation); 0: left out

  model::Parameters At(const Eigen::VectorXd& z) const {
    model::Parameters p = base;
    for (std::size_t j = 0; j < fit.size(); ++j) internal::Member(p, fit[j]) = z[static_cast<Eigen::Index>(j)] * scale[static_cast<Eigen::Index>(j)];
    return p;
  }
  // Unweighted residuals.
  // The rows are made again only when the sensor offsets or the drive lag differ from eq's.
  Eigen::VectorXd Residuals(const model::Parameters& p) const {
    const BaseVector beta[2] = {BaseParameters(p), BaseParameters(ForArm(p, 1))};
    const bool same = internal::SameRows(eq, p);
    const std::vector<BaseVector> rows = same ? std::vector<BaseVector>{} : internal::RowsAt(eq, p);
    Eigen::VectorXd r(static_cast<Eigen::Index>(eq.rows.size()));
    for (std::size_t i = 0; i < eq.rows.size(); ++i)
      r[static_cast<Eigen::Index>(i)] = same ? EquationResidual(eq, i, beta[eq.arm[i]])
                                             : EquationResidual(eq, i, rows[i], beta[eq.arm[i]]);
    return r;
  }
  // ∂β/∂z by centred differences (β is at most quadratic in each parameter: exact up to rounding).
  internal::BaseJacobianMatrix BaseJacobian(const Eigen::VectorXd& z) const {
    internal::BaseJacobianMatrix d(BaseVector::RowsAtCompileTime, static_cast<Eigen::Index>(fit.size()));
    for (Eigen::Index j = 0; j < z.size(); ++j) {
      Eigen::VectorXd zp = z, zm = z;
      const double h = 1e-4 * std::max(1.0, std::abs(z[j]));
      zp[j] += h;
      zm[j] -= h;
      d.col(j) = (BaseParameters(At(zp)) - BaseParameters(At(zm))) / (2.0 * h);
    }
    return d;
  }
  // ∂r/∂z of the weighted residuals, by centred differences, then the priors' rows (exact).
  Eigen::MatrixXd WeightedJacobian(const Eigen::VectorXd& z) const {
    const Eigen::Index m = static_cast<Eigen::Index>(eq.rows.size());
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(m + PriorCount(), z.size());
    for (Eigen::Index k = 0; k < z.size(); ++k) {
      Eigen::VectorXd zp = z, zm = z;
      const double h = 1e-5 * std::max(1.0, std::abs(z[k]));
      zp[k] += h;
      zm[k] -= h;
      j.col(k).head(m) = Weighted(Residuals(At(zp)) - Residuals(At(zm))) / (2.0 * h);
    }
    for (Eigen::Index i = 0; i < PriorCount(); ++i) {
      const internal::PriorRow& prior = priors[static_cast<std::size_t>(i)];
      j(m + i, prior.index) = prior_weight * scale[prior.index] / prior.sigma;
    }
    return j;
  }
  // The weighted equation residuals, then the priors' rows: weight (p − value)/σ.
  Eigen::VectorXd Rows(const Eigen::VectorXd& z) const {
    const Eigen::VectorXd w = Weighted(Residuals(At(z)));
    if (PriorCount() == 0) return w;
    Eigen::VectorXd out(w.size() + PriorCount());
    out.head(w.size()) = w;
    for (Eigen::Index i = 0; i < PriorCount(); ++i) {
      const internal::PriorRow& prior = priors[static_cast<std::size_t>(i)];
      out[w.size() + i] = prior_weight * (z[prior.index] * scale[prior.index] - prior.value) / prior.sigma;
    }
    return out;
  }
  // The priors' rows are there when they are weighted (the final pass, the covariance).
  Eigen::Index PriorCount() const { return prior_weight > 0.0 ? static_cast<Eigen::Index>(priors.size()) : 0; }
  Eigen::VectorXd Weighted(const Eigen::VectorXd& r) const {
    Eigen::VectorXd w = r;
    for (std::size_t i = 0; i < eq.rows.size(); ++i) w[static_cast<Eigen::Index>(i)] *= weight[eq.joint[i]];
    return w;
  }
};

}  // namespace

namespace internal {

// The integrated autocorrelation time of a residual sequence (Geyer's initial positive sequence):
// how many neighbouring residuals are worth one independent one.
double CorrelationTime(const Eigen::VectorXd& r, const std::vector<int>& joint, const std::vector<std::size_t>& segment_end) {
  double total = 0.0, weight = 0.0;
  std::size_t begin = 0;
  for (std::size_t end : segment_end) {
    for (int j = 0; j < 2; ++j) {
      std::vector<double> x;
      for (std::size_t i = begin; i < end; ++i)
        if (joint[i] == j) x.push_back(r[static_cast<Eigen::Index>(i)]);
      const std::size_t n = x.size();
      if (n < 20) continue;
      const double mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(n);
      double c0 = 0.0;
      for (double v : x) c0 += (v - mean) * (v - mean);
      if (c0 <= 0.0) continue;
      double tau = 1.0;
      for (std::size_t lag = 1; lag < n / 2; ++lag) {
        double c = 0.0;
        for (std::size_t i = 0; i + lag < n; ++i) c += (x[i] - mean) * (x[i + lag] - mean);
        const double rho = c / c0;
        if (rho <= 0.0) break;
        tau += 2.0 * rho;
      }
      total += tau * static_cast<double>(n);
      weight += static_cast<double>(n);
    }
    begin = end;
  }
  return weight > 0.0 ? std::max(1.0, total / weight) : 1.0;
}

}  // namespace internal

namespace {

// Levenberg–Marquardt (levenberg_marquardt.h) on the stage-1 equations from z0, on the directions
// whose singular value is above `relative_cutoff` times the largest and above `absolute_cutoff`,
// within the parameters' physical bounds. Leaves the solution in `z`; `notes` (may be null) gets
// the bounds reached.
internal::LmReport SolveStage1(const Stage1& s, const Eigen::VectorXd& z0, double relative_cutoff, double absolute_cutoff,
                 Eigen::VectorXd& z, std::vector<std::string>* notes) {
  const std::vector<std::string>& fit = s.fit;
  const Eigen::Index n = s.scale.size();
  internal::LeastSquares problem;
  problem.residuals = [&](const Eigen::VectorXd& at, Eigen::VectorXd& r) {
    r = s.Rows(at);
    return r.allFinite();
  };
  problem.jacobian = [&](const Eigen::VectorXd& at, Eigen::MatrixXd& j) {
    j = s.WeightedJacobian(at);
    return j.allFinite();
  };
  problem.lower.resize(n);
  problem.upper.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto [lo, hi] = internal::Bounds(s.base, fit[static_cast<std::size_t>(k)]);
    problem.lower[k] = lo / s.scale[k];
    problem.upper[k] = hi / s.scale[k];
  }
  internal::LmOptions options;
  options.relative_cutoff = relative_cutoff;
  options.absolute_cutoff = absolute_cutoff;
  options.decrease_tolerance = 2e-9;  // the residual norm by 1e-9 of it
  z = z0.cwiseMax(problem.lower).cwiseMin(problem.upper);
  const internal::LmReport report = internal::LevenbergMarquardt(problem, z, options);
  model::Parameters p = s.At(z);
  for (const std::string& name : fit) internal::Clamp(p, name, notes);
  return report;
}

// Each joint's equations weighted by 1 / their residual RMS at z.
void WeightByResidualRms(Stage1& s, const Eigen::VectorXd& z) {
  const Eigen::VectorXd r = s.Residuals(s.At(z));
  Eigen::Vector2d sum = Eigen::Vector2d::Zero(), count = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < s.eq.rows.size(); ++i) {
    sum[s.eq.joint[i]] += r[static_cast<Eigen::Index>(i)] * r[static_cast<Eigen::Index>(i)];
    count[s.eq.joint[i]] += 1.0;
  }
  for (int j = 0; j < 2; ++j) {
    const double rms = count[j] > 0 ? std::sqrt(sum[j] / count[j]) : 1.0;
    s.weight[j] = rms > 1e-12 ? 1.0 / rms : 1e12;
  }
}

// The direction in z (unit length) that scales every base parameter by one common factor, when
// the fitted parameters can do that (K among them); empty otherwise.
Eigen::VectorXd ScalingDirection(const Stage1& s, const Eigen::VectorXd& z) {
  const internal::BaseJacobianMatrix jacobian = s.BaseJacobian(z);
  const BaseVector beta = BaseParameters(s.At(z));
  const Eigen::VectorXd dz = jacobian.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(beta);
  if (!dz.allFinite() || dz.norm() == 0.0 || (jacobian * dz - beta).norm() > 1e-6 * beta.norm()) return {};
  return dz.normalized();
}

// The result at the solution z: the covariance σ² V Σ⁻² Vᵀ over the directions the data
// determine (singular value above the noise), the others as undetermined directions, and the
// base parameters' Jacobian.
internal::Stage1Result Stage1At(const Stage1& s, const Eigen::VectorXd& z, double sigma2, double tau) {
  const Eigen::Index n = s.scale.size();
  internal::Stage1Result out;
  const Eigen::MatrixXd j = s.WeightedJacobian(z);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  Eigen::MatrixXd cov_z = Eigen::MatrixXd::Zero(n, n);
  const Eigen::VectorXd scaling = ScalingDirection(s, z);
  for (Eigen::Index k = 0; k < sv.size(); ++k) {
    const Eigen::VectorXd v = svd.matrixV().col(k);
    if (sv[k] > 1e-9 * sv[0] && sv[k] > std::sqrt(sigma2)) {
      cov_z += sigma2 / (sv[k] * sv[k]) * v * v.transpose();
    } else {
      const bool structural = sv[k] <= 1e-9 * sv[0];
      out.null_directions.push_back(v);
      out.null_is_structural.push_back(structural);
      out.null_is_scale.push_back(structural && scaling.size() == n && std::abs(v.dot(scaling)) > 0.99);
    }
  }
  out.parameters = s.At(z);
  out.scale = s.scale;
  out.covariance = s.scale.asDiagonal() * cov_z * s.scale.asDiagonal();
  out.equations = s.eq.rows.size();
  out.effective = static_cast<double>(s.eq.rows.size()) / tau;
  out.base_jacobian = s.BaseJacobian(z) * s.scale.cwiseInverse().asDiagonal();
  return out;
}

}  // namespace

namespace internal {

Stage1Result RunStage1(const Equations& eq, const model::Parameters& base, const std::vector<std::string>& fit,
                       const std::vector<PriorRow>& priors) {
  Stage1 s{eq, base, fit, Eigen::VectorXd(static_cast<Eigen::Index>(fit.size()))};
  s.priors = priors;
  for (std::size_t j = 0; j < fit.size(); ++j) s.scale[static_cast<Eigen::Index>(j)] = Scale(base, fit[j]);
  const Eigen::Index n = s.scale.size();
  Eigen::VectorXd z0(n);
  for (Eigen::Index j = 0; j < n; ++j) z0[j] = Get(base, fit[static_cast<std::size_t>(j)]) / s.scale[j];

  // Pass 1: equal weights, structural directions only; then each joint's equations weighted by
  // their residual RMS and solved again.
  Eigen::VectorXd z;
  SolveStage1(s, z0, 1e-9, 0.0, z, nullptr);
  for (int pass = 0; pass < 2; ++pass) {
    WeightByResidualRms(s, z);
    SolveStage1(s, z0, 1e-9, 0.0, z, nullptr);
  }

  // The noise level and the correlation time of the weighted residuals, then the final pass:
  // a direction whose standard deviation in scaled units exceeds 1 (larger than the parameter
  // itself) is not determined by the data and stays at the base model.
  Eigen::VectorXd r = s.Weighted(s.Residuals(s.At(z)));
  const double dof = std::max(1.0, static_cast<double>(r.size()) - static_cast<double>(n));
  const double tau = CorrelationTime(r, eq.joint, eq.segment_end);
  double sigma2 = r.squaredNorm() / dof * tau;
  std::vector<std::string> notes;
  // The priors weigh as measurements beside equations of variance σ² (the covariance is σ² (JᵀJ)⁻¹).
  s.prior_weight = std::sqrt(sigma2);
  const internal::LmReport report = SolveStage1(s, z0, 1e-9, std::sqrt(sigma2), z, &notes);
  if (!report.converged)
    notes.push_back(fmt::format("stage 1 (inverse dynamics) stopped after {} iterations without converging", report.iterations));
  r = s.Weighted(s.Residuals(s.At(z)));
  sigma2 = r.squaredNorm() / dof * tau;
  s.prior_weight = std::sqrt(sigma2);
  Stage1Result out = Stage1At(s, z, sigma2, tau);
  out.prior_weight = s.prior_weight;
  out.notes = std::move(notes);
  out.iterations = report.iterations;
  out.converged = report.converged;
  return out;
}

// One sentence for a direction the data did not determine, its largest component positive.
std::string DescribeDirection(const Eigen::VectorXd& direction, const std::vector<std::string>& fit, bool structural,
                              bool scale) {
  Eigen::Index largest = 0;
  direction.cwiseAbs().maxCoeff(&largest);
  const Eigen::VectorXd v = direction[largest] < 0 ? Eigen::VectorXd(-direction) : direction;
  std::string terms;
  int count = 0;
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    if (std::abs(v[j]) < 0.1) continue;
    const std::string& name = fit[static_cast<std::size_t>(j)];
    terms += terms.empty() ? fmt::format("{}{:.2f} {}", v[j] < 0 ? "-" : "", std::abs(v[j]), name)
                           : fmt::format(" {} {:.2f} {}", v[j] < 0 ? "-" : "+", std::abs(v[j]), name);
    ++count;
  }
  if (count == 1) {
    const std::string& name = fit[static_cast<std::size_t>(largest)];
    return structural ? fmt::format("{}: does not enter the equations of these logs; kept at the base model's value", name)
                      : fmt::format("{}: not determined by these logs (its standard deviation would exceed its size); "
                                    "kept at the base model's value", name);
  }
  if (scale) {
    return fmt::format("{} (relative changes, the smaller ones left out): the model's overall scale (every parameter "
                       "and K by one common factor), a combination the model's equations cannot separate without a "
                       "measured joint-1 torque when K is fitted; kept at the base model's scale (fit without K, or "
                       "with a joint-1 torque in the logs, to determine these parameters)",
                       terms);
  }
  return fmt::format("{} (relative changes): {}; kept at the base model's values along it", terms,
                     structural ? "a combination the model's equations cannot separate"
                                : "a combination these logs do not determine (its standard deviation would exceed "
                                  "the parameters' size)");
}

}  // namespace internal

}  // namespace brachio::ident
