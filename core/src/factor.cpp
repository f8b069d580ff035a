#include "fixlag/core/factor.hpp"

#include <stdexcept>

namespace fixlag {

Factor::Factor(std::vector<Key> keys, NoiseModelPtr noise, RobustKernelPtr kernel)
    : keys_(std::move(keys)), noise_(std::move(noise)), kernel_(std::move(kernel)) {
  if (!noise_) throw std::invalid_argument("Factor: a noise model is required");
  if (keys_.empty()) throw std::invalid_argument("Factor: a factor needs at least one key");
}

bool Factor::whitened(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> e,
                      std::span<Eigen::MatrixXd> jacobians) const {
  if (!evaluate(x, e, jacobians)) return false;
  noise_->whiten(e);
  for (auto& J : jacobians) noise_->whitenRows(J);
  return true;
}

}  // namespace fixlag
