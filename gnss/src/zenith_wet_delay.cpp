#include "fixlag/gnss/zenith_wet_delay.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace fixlag::gnss {

double wetMapping(double elevation, double min_elevation) {
  const double e = std::max(elevation, min_elevation);
  return 1.0 / (std::sin(e) + 0.00035 / (std::tan(e) + 0.017));
}

Status ZenithWetDelayOptions::validate() const {
  if (!(initial_sigma_m > 0) || !std::isfinite(initial_sigma_m))
    return Status::invalidArgument("wet delay: initial_sigma_m must be positive and finite (m); got " +
                                   std::to_string(initial_sigma_m));
  if (!(random_walk_m2_per_s > 0) || !std::isfinite(random_walk_m2_per_s))
    return Status::invalidArgument("wet delay: random_walk_m2_per_s must be positive and finite (m^2/s); got " +
                                   std::to_string(random_walk_m2_per_s));
  if (!(min_elevation_deg > 0 && min_elevation_deg < 90))
    return Status::invalidArgument("wet delay: min_elevation_deg must be in (0, 90); got " +
                                   std::to_string(min_elevation_deg));
  return Status::success();
}

namespace {

std::vector<Key> keysWith(const FactorPtr& inner, Key wet_delay) {
  std::vector<Key> keys = inner ? inner->keys() : std::vector<Key>{};
  keys.push_back(wet_delay);
  return keys;
}

Result<NoiseModelPtr> noiseOf(const FactorPtr& inner) {
  if (!inner) return Status::invalidArgument("WetDelayPseudorangeFactor: no inner factor; give the pseudorange factor");
  return inner->noisePtr();
}

}  // namespace

WetDelayPseudorangeFactor::WetDelayPseudorangeFactor(FactorPtr inner, Key wet_delay, double mapping,
                                                     RobustKernelPtr kernel)
    : Factor(keysWith(inner, wet_delay), noiseOf(inner), std::move(kernel)), inner_(std::move(inner)), mapping_(mapping) {
  if (!inner_) return;  // the noise model's failure made the factor invalid
  if (!inner_->status().ok()) invalidate("WetDelayPseudorangeFactor: inner factor invalid: " + inner_->status().message());
  else if (inner_->residualDim() != 1) invalidate("WetDelayPseudorangeFactor: the inner factor must have one residual");
  else if (inner_->kernel()) invalidate("WetDelayPseudorangeFactor: the inner factor carries a kernel; give it to the wrapper");
  else if (std::find(inner_->keys().begin(), inner_->keys().end(), wet_delay) != inner_->keys().end())
    invalidate("WetDelayPseudorangeFactor: the wet-delay key is one of the pseudorange's keys; give it its own");
  else if (!std::isfinite(mapping_) || !(mapping_ > 0))
    invalidate("WetDelayPseudorangeFactor: mapping must be positive and finite");
}

bool WetDelayPseudorangeFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                                         std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok() || x.size() != keys().size()) return false;
  const std::size_t n = x.size() - 1;
  if (!inner_->evaluate(x.first(n), residual, jacobians.empty() ? jacobians : jacobians.first(n))) return false;
  residual[0] += mapping_ * x[n][0];
  if (!jacobians.empty()) jacobians[n](0, 0) = mapping_;
  return std::isfinite(residual[0]);
}

}  // namespace fixlag::gnss
