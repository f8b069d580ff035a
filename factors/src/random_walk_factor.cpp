#include "fixlag/factors/random_walk_factor.hpp"

#include <cmath>
#include <stdexcept>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
NoiseModelPtr randomWalkNoise(const Eigen::VectorXd& rates, double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("RandomWalkFactor: dt must be positive");
  if (rates.size() == 0) throw std::invalid_argument("RandomWalkFactor: empty block");
  return NoiseModel::fromVariances(rates * dt);  // throws for rates <= 0
}
}  // namespace

RandomWalkFactor::RandomWalkFactor(Key previous, Key current, int variable_dim, int offset,
                                   const Eigen::VectorXd& variance_rates, double dt)
    : Factor({previous, current}, randomWalkNoise(variance_rates, dt)),
      variable_dim_(variable_dim),
      offset_(offset) {
  if (offset < 0 || offset + variance_rates.size() > variable_dim)
    throw std::invalid_argument("RandomWalkFactor: block outside the variable");
  if (previous == current) throw std::invalid_argument("RandomWalkFactor: keys coincide");
}

bool RandomWalkFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                                std::span<Eigen::MatrixXd> jacobians) const {
  const int n = residualDim();
  if (!detail::shapesMatch(x, residual, jacobians, n, {variable_dim_, variable_dim_})) return false;
  if (!detail::allFinite(x[0] + offset_, n) || !detail::allFinite(x[1] + offset_, n)) return false;
  for (int i = 0; i < n; ++i) residual[i] = x[1][offset_ + i] - x[0][offset_ + i];
  if (!jacobians.empty()) {
    jacobians[0].setZero();
    jacobians[1].setZero();
    for (int i = 0; i < n; ++i) {
      jacobians[0](i, offset_ + i) = -1.0;
      jacobians[1](i, offset_ + i) = 1.0;
    }
  }
  return true;
}

}  // namespace fixlag
