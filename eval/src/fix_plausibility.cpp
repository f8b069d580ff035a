#include "fixlag/eval/fix_plausibility.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "fixlag/gnss/single_epoch_fix.hpp"

namespace fixlag::eval {

Status FixPlausibilityOptions::validate() const {
  if (!(interval_s >= 0) || !std::isfinite(interval_s))
    return Status::invalidArgument("FixPlausibilityOptions::interval_s must be >= 0 and finite");
  if (!(false_alarm_probability > 0 && false_alarm_probability < 1))
    return Status::invalidArgument("FixPlausibilityOptions::false_alarm_probability must lie in (0, 1)");
  if (!(min_distance_m >= 0) || !std::isfinite(min_distance_m))
    return Status::invalidArgument("FixPlausibilityOptions::min_distance_m must be >= 0 and finite");
  if (!(screen_spread_m >= 0) || !std::isfinite(screen_spread_m))
    return Status::invalidArgument("FixPlausibilityOptions::screen_spread_m must be >= 0 and finite (0: no screen)");
  if (failures_to_restart < 1)
    return Status::invalidArgument("FixPlausibilityOptions::failures_to_restart must be at least 1");
  return Status::success();
}

double chiSquare3Quantile(double p) {
  const auto cdf = [](double x) {
    return std::erf(std::sqrt(x / 2)) - std::sqrt(2 * x / std::numbers::pi) * std::exp(-x / 2);
  };
  double lo = 0, hi = 1;
  while (cdf(hi) < p && hi < 1e6) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

FixPlausibilityCheck::FixPlausibilityCheck(const FixPlausibilityOptions& options)
    : options_(options), threshold_(chiSquare3Quantile(1 - options.false_alarm_probability)) {}

double FixPlausibilityCheck::spreadAbout(const std::vector<PseudorangeRecord>& pseudoranges,
                                         const Eigen::Vector3d& position) {
  screen_.clear();
  for (const PseudorangeRecord& p : pseudoranges) {
    const Eigen::Vector3d sat(p.satellite[0], p.satellite[1], p.satellite[2]);
    screen_.push_back(p.pseudorange - (sat - position).norm());
  }
  auto median = [](std::vector<double>& v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  const double m = median(screen_);
  for (double& r : screen_) r = std::abs(r - m);
  return 1.4826 * median(screen_);
}

FixPlausibilityCheck::Outcome FixPlausibilityCheck::check(double time, const std::vector<PseudorangeRecord>& pseudoranges,
                                                          const Eigen::Vector3d& position,
                                                          const std::optional<Eigen::Matrix3d>& covariance) {
  Outcome out;
  if (!options_.enabled || pseudoranges.size() < 5) return out;
  if (last_check_ && time - *last_check_ < options_.interval_s && time >= *last_check_) return out;
  // Due or not, at most one attempt per interval: where the fix fails (too
  // few clean lines in a canyon) it would otherwise be tried every epoch.
  last_check_ = time;
  if (options_.screen_spread_m > 0 && spreadAbout(pseudoranges, position) < options_.screen_spread_m) {
    failures_in_a_row_ = 0;
    out.verdict = Verdict::kPlausible;
    return out;
  }
  gnss::SingleEpochFixOptions o = gnss::robustSingleEpochFixOptions();
  o.initial_position = position;
  // Tens of metres are enough here, and IRLS converges linearly.
  o.step_tolerance = 0.05;
  o.max_reweighting_iterations = 50;
  gnss::SingleEpochFix fix = gnss::solveSingleEpochFix(pseudoranges, o);
  if (!fix.ok() || fix.covariance.rows() < 3) {
    // Started from a far-off estimate the iteration may not get there: from the earth's centre once more.
    o.initial_position.reset();
    o.max_reweighting_iterations = 1000;
    fix = gnss::solveSingleEpochFix(pseudoranges, o);
    if (!fix.ok() || fix.covariance.rows() < 3) return out;
  }
  // The fix's covariance from the nominal variances, scaled by its own
  // residuals' variance factor when they scatter more than they claim.
  double chi2 = 0;
  int used = 0;
  for (std::size_t i = 0; i < pseudoranges.size(); ++i) {
    if (!fix.used[i]) continue;
    const double r = fix.residuals[static_cast<Eigen::Index>(i)];
    chi2 += r * r / pseudoranges[i].variance;
    ++used;
  }
  const int unknowns = 4 + static_cast<int>(fix.isb.size());
  const double factor = used > unknowns ? std::max(1.0, chi2 / (used - unknowns)) : 1.0;
  Eigen::Matrix3d C = factor * fix.covariance.topLeftCorner<3, 3>();
  if (covariance && covariance->allFinite()) C += *covariance;
  const Eigen::Vector3d d = position - fix.position;
  out.distance_m = d.norm();
  out.chi_square = d.dot(C.ldlt().solve(d));
  const bool far = out.distance_m > options_.min_distance_m && !(out.chi_square <= threshold_);
  out.verdict = far ? Verdict::kImplausible : Verdict::kPlausible;
  failures_in_a_row_ = far ? failures_in_a_row_ + 1 : 0;
  return out;
}

}  // namespace fixlag::eval
