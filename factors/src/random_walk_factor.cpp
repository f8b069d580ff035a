#include "fixlag/factors/random_walk_factor.hpp"

#include <cmath>
#include <string>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
Result<NoiseModelPtr> randomWalkNoise(const Eigen::VectorXd& rates, double dt) {
  if (!detail::positiveFinite(dt))
    return detail::invalidFactor("RandomWalkFactor", "dt " + detail::shown(dt) +
                                                         " s; give a positive, finite time step");
  if (rates.size() == 0)
    return detail::invalidFactor("RandomWalkFactor", "no variance rate; give one per component "
                                                     "of the block");
  for (Eigen::Index i = 0; i < rates.size(); ++i)
    if (!detail::positiveFinite(rates[i]))
      return detail::invalidFactor("RandomWalkFactor", "variance rate " + detail::shown(rates[i]) +
                                                           "; give positive, finite rates");
  return NoiseModel::fromVariances(rates * dt);
}
}  // namespace

RandomWalkFactor::RandomWalkFactor(Key previous, Key current, int variable_dim, int offset,
                                   const Eigen::VectorXd& variance_rates, double dt)
    : Factor({previous, current}, randomWalkNoise(variance_rates, dt)),
      variable_dim_(variable_dim),
      offset_(offset) {
  if (offset < 0 || offset + variance_rates.size() > variable_dim)
    invalidate("RandomWalkFactor: a block of " + std::to_string(variance_rates.size()) +
               " at offset " + std::to_string(offset) + " is outside a variable of " +
               std::to_string(variable_dim) + "; give a block inside the variable");
  if (previous == current)
    invalidate("RandomWalkFactor: previous and current key coincide; give two different epochs");
}

bool RandomWalkFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                                std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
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
