// Zero-phase smoothing and differentiation of irregularly sampled logs: a local cubic
// least-squares fit around every sample (identify.h, stage 1).

#include <Eigen/Dense>
#include <cmath>

#include "brachio/ident/identify.h"

namespace brachio::ident {

namespace {

// The cubic y ≈ a0 + a1 s + a2 s² + a3 s³ (s = (t − t_i)/h) fitted with tricube weights over the
// samples within h of t_i, for several signals at once. Returns false when fewer than 5 samples
// carry weight or the fit is singular.
bool LocalCubic(const std::vector<double>& t, std::size_t begin, std::size_t end, std::size_t i, double h,
                const std::vector<const std::vector<double>*>& signals, Eigen::Matrix<double, 4, Eigen::Dynamic>& coeffs) {
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, Eigen::Dynamic> rhs = Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, signals.size());
  int used = 0;
  std::size_t lo = i;
  while (lo > begin && t[i] - t[lo - 1] < h) --lo;
  for (std::size_t j = lo; j < end && t[j] - t[i] < h; ++j) {
    bool finite = true;
    for (const auto* s : signals) finite = finite && std::isfinite((*s)[j]);
    if (!finite) continue;
    const double s = (t[j] - t[i]) / h;
    const double a = 1.0 - std::abs(s) * s * s;
    const double w = a * a * a;
    if (w <= 0.0) continue;
    const Eigen::Vector4d basis(1.0, s, s * s, s * s * s);
    normal.noalias() += w * basis * basis.transpose();
    for (std::size_t k = 0; k < signals.size(); ++k) rhs.col(static_cast<Eigen::Index>(k)) += w * (*signals[k])[j] * basis;
    ++used;
  }
  if (used < 5) return false;
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(normal);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) return false;
  coeffs = ldlt.solve(rhs);
  return true;
}

}  // namespace

bool HasRates(const MotionLog& log, std::size_t begin, std::size_t end) {
  if (log.theta1_dot.size() != log.size() || log.theta2_dot.size() != log.size() || end <= begin) return false;
  std::size_t finite = 0;
  for (std::size_t i = begin; i < end; ++i) finite += std::isfinite(log.theta1_dot[i]) && std::isfinite(log.theta2_dot[i]);
  return finite * 10 >= (end - begin) * 9;
}

SmoothedSegment Smooth(const MotionLog& log, std::size_t begin, std::size_t end, double half_width) {
  SmoothedSegment out;
  const bool has_joint1 = !log.joint1_torque.empty();
  const bool rates = HasRates(log, begin, end);
  // A held input (a command applied from its sample to the next) is centred on the samples:
  // over [t_j − Δ/2, t_j + Δ/2] it is half the previous command and half this one.
  std::vector<double> centred;
  if (log.input_held) {
    centred = log.input;
    for (std::size_t i = begin + 1; i < end; ++i) centred[i] = 0.5 * (log.input[i - 1] + log.input[i]);
  }
  std::vector<const std::vector<double>*> signals = {&log.theta1, &log.theta2, log.input_held ? &centred : &log.input};
  if (has_joint1) signals.push_back(&log.joint1_torque);
  if (rates) {
    signals.push_back(&log.theta1_dot);
    signals.push_back(&log.theta2_dot);
  }
  const Eigen::Index rate_column = has_joint1 ? 4 : 3;
  Eigen::Matrix<double, 4, Eigen::Dynamic> c(4, signals.size());
  const double h = half_width;
  for (std::size_t i = begin; i < end; ++i) {
    // Only samples whose window lies inside the segment: at an edge the fit is one-sided and its
    // derivatives are biased.
    if (log.t[i] - log.t[begin] < h || log.t[end - 1] - log.t[i] < h) continue;
    if (!std::isfinite(log.theta1[i]) || !std::isfinite(log.theta2[i])) continue;
    if (!LocalCubic(log.t, begin, end, i, h, signals, c)) continue;
    out.t.push_back(log.t[i]);
    out.q.emplace_back(c(0, 0), c(0, 1));
    if (rates) {
      // Measured rates: differentiated once, not the angles twice.
      out.qd.emplace_back(c(0, rate_column), c(0, rate_column + 1));
      out.qdd.emplace_back(c(1, rate_column) / h, c(1, rate_column + 1) / h);
    } else {
      out.qd.emplace_back(c(1, 0) / h, c(1, 1) / h);
      out.qdd.emplace_back(2.0 * c(2, 0) / (h * h), 2.0 * c(2, 1) / (h * h));
    }
    out.input.push_back(c(0, 2));
    out.joint1_torque.push_back(has_joint1 ? c(0, 3) : 0.0);
  }
  return out;
}

}  // namespace brachio::ident
