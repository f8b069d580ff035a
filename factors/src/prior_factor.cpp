#include "fixlag/factors/prior_factor.hpp"

#include <numeric>
#include <string>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
std::vector<int> allComponents(const Eigen::VectorXd& value) {
  std::vector<int> c(static_cast<std::size_t>(value.size()));
  std::iota(c.begin(), c.end(), 0);
  return c;
}
}  // namespace

PriorFactor::PriorFactor(Key key, const Eigen::VectorXd& value, Result<NoiseModelPtr> noise,
                         RobustKernelPtr kernel)
    : PriorFactor(key, static_cast<int>(value.size()), allComponents(value), value, std::move(noise),
                  std::move(kernel)) {}

PriorFactor::PriorFactor(Key key, int variable_dim, std::vector<int> components,
                         const Eigen::VectorXd& value, Result<NoiseModelPtr> noise,
                         RobustKernelPtr kernel)
    : Factor({key}, std::move(noise), std::move(kernel)),
      variable_dim_(variable_dim),
      components_(std::move(components)),
      value_(value) {
  if (variable_dim <= 0) {
    invalidate("PriorFactor: variable dimension " + std::to_string(variable_dim) +
               "; give the dimension (>= 1) of the variable");
    return;
  }
  if (components_.empty() || static_cast<Eigen::Index>(components_.size()) != value_.size() ||
      value_.size() != residualDim())
    invalidate("PriorFactor: " + std::to_string(components_.size()) + " components, a value of " +
               std::to_string(value_.size()) + " and a noise model of " +
               std::to_string(residualDim()) + "; give the same size (>= 1) to all three");
  if (!value_.allFinite()) invalidate("PriorFactor: the prior value is not finite; give finite numbers");
  std::vector<bool> seen(static_cast<std::size_t>(variable_dim), false);
  for (int c : components_) {
    if (c < 0 || c >= variable_dim || seen[static_cast<std::size_t>(c)]) {
      invalidate("PriorFactor: component " + std::to_string(c) + " is out of range or repeated; "
                 "give distinct indices in [0, " + std::to_string(variable_dim) + ")");
      return;
    }
    seen[static_cast<std::size_t>(c)] = true;
  }
}

bool PriorFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                           std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  const int m = static_cast<int>(components_.size());
  if (!detail::shapesMatch(x, residual, jacobians, m, {variable_dim_})) return false;
  for (int i = 0; i < m; ++i) {
    const double xi = x[0][components_[static_cast<std::size_t>(i)]];
    if (!std::isfinite(xi)) return false;
    residual[i] = xi - value_[i];
  }
  if (!jacobians.empty()) {
    jacobians[0].setZero();
    for (int i = 0; i < m; ++i) jacobians[0](i, components_[static_cast<std::size_t>(i)]) = 1.0;
  }
  return true;
}

}  // namespace fixlag
