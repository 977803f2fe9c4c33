// Whether held-out data supports each added term of a fit (identify.h, AssessAddedTerms).

#include <algorithm>
#include <cmath>

#include "brachio/ident/identify.h"

namespace brachio::ident {
namespace {

// The held-out errors pooled over the logs (RMS over all their samples); NaN when a log's is.
struct Pooled {
  double theta2 = 0.0, torque = 0.0;
};
Pooled Pool(const std::vector<FitErrors>& errors) {
  double t2 = 0.0, tq = 0.0, n = 0.0;
  for (const FitErrors& e : errors) {
    const double count = static_cast<double>(e.samples);
    t2 += e.theta2_rms * e.theta2_rms * count;
    tq += e.torque_rms * e.torque_rms * count;
    n += count;
  }
  if (!(n > 0.0)) return {std::nan(""), std::nan("")};
  return {std::sqrt(t2 / n), std::sqrt(tq / n)};
}

bool Supported(const TermSupport& s) {
  const bool finite = std::isfinite(s.theta2_with) && std::isfinite(s.torque_with) && std::isfinite(s.theta2_without) &&
                      std::isfinite(s.torque_without);
  return finite && s.theta2_with <= s.theta2_without && s.torque_with <= s.torque_without &&
         (s.theta2_with <= 0.99 * s.theta2_without || s.torque_with <= 0.99 * s.torque_without);
}

// The held-out errors of the fit of `options.fit` on `train`.
Pooled HeldOut(const std::vector<MotionLog>& train, const std::vector<MotionLog>& held_out, const model::Parameters& base,
               const IdentifyOptions& options) {
  const IdentifyResult r = Identify(train, base, options);
  if (r.status == IdentifyStatus::kNoInformation || r.status == IdentifyStatus::kNumericalFailure)
    return {std::nan(""), std::nan("")};
  return Pool(Evaluate(held_out, r.parameters, options));
}

}  // namespace

TermSupportReport AssessAddedTerms(const std::vector<MotionLog>& logs, const std::vector<MotionLog>& validation,
                                   const model::Parameters& base, const IdentifyOptions& options,
                                   const IdentifyResult& fitted) {
  TermSupportReport report;
  std::vector<std::string> terms;
  for (const std::string& name : options.fit)
    if (std::find(AddedTerms().begin(), AddedTerms().end(), name) != AddedTerms().end()) terms.push_back(name);
  if (terms.empty()) return report;
  std::vector<MotionLog> train = logs, held_out = validation;
  Pooled with;
  if (!validation.empty()) {
    report.held_out = "the --validate logs";
    with = Pool(Evaluate(validation, fitted.parameters, options));
  } else {
    if (logs.size() < 2) return report;
    report.held_out = "alternate windows (fitted on windows 1, 3, ..., held out 2, 4, ...)";
    train.clear();
    for (std::size_t i = 0; i < logs.size(); ++i) (i % 2 == 0 ? train : held_out).push_back(logs[i]);
    with = HeldOut(train, held_out, base, options);
  }
  for (const std::string& term : terms) {
    IdentifyOptions without = options;
    without.fit.erase(std::find(without.fit.begin(), without.fit.end(), term));
    // Without it and nothing else fitted: the base model itself.
    const Pooled other = without.fit.empty() ? Pool(Evaluate(held_out, base, options)) : HeldOut(train, held_out, base, without);
    TermSupport s{term, with.theta2, other.theta2, with.torque, other.torque, false};
    s.supported = Supported(s);
    report.terms.push_back(s);
  }
  return report;
}

}  // namespace brachio::ident
