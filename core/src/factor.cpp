#include "fixlag/core/factor.hpp"

namespace fixlag {

namespace {
// What an invalid factor whitens with: never used for a solve (the factor is
// refused), only so that noise() and residualDim() have something to show.
const NoiseModelPtr& standInNoise() {
  static const NoiseModelPtr unit = NoiseModel::isotropic(1, 1.0).value();
  return unit;
}
}  // namespace

Factor::Factor(std::vector<Key> keys, Result<NoiseModelPtr> noise, RobustKernelPtr kernel)
    : keys_(std::move(keys)), kernel_(std::move(kernel)) {
  if (!noise.ok())
    status_ = noise.status();
  else if (!noise.value())
    invalidate("Factor: the noise model is null; give a NoiseModel");
  else
    noise_ = std::move(noise).value();
  if (!noise_) noise_ = standInNoise();
  if (keys_.empty()) invalidate("Factor: no key; give the keys of the variables the factor ties");
}

void Factor::invalidate(std::string why) {
  if (status_.ok()) status_ = Status::invalidArgument(std::move(why));
}

bool Factor::whitened(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> e,
                      std::span<Eigen::MatrixXd> jacobians) const {
  if (!status_.ok() || !evaluate(x, e, jacobians)) return false;
  noise_->whiten(e);
  for (auto& J : jacobians) noise_->whitenRows(J);
  return true;
}

}  // namespace fixlag
