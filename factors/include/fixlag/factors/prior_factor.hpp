// Gaussian (or robust) prior on a vector variable, on all of it or on a chosen
// subset of its components:  r = x[components] - value.
// Used for the epoch-0 priors and the static ISB prior.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fixlag/core/factor.hpp"

namespace fixlag {

class PriorFactor final : public Factor {
 public:
  /// Prior on the whole variable (dimension value.size() == noise->dim()).
  PriorFactor(Key key, const Eigen::VectorXd& value, Result<NoiseModelPtr> noise,
              RobustKernelPtr kernel = nullptr);

  /// Prior on `components` (distinct indices into a variable of dimension
  /// `variable_dim`); value[i] is the prior of component components[i].
  /// Size mismatches, bad indices or a non-finite value make the factor
  /// invalid (status()).
  PriorFactor(Key key, int variable_dim, std::vector<int> components, const Eigen::VectorXd& value,
              Result<NoiseModelPtr> noise, RobustKernelPtr kernel = nullptr);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  int variableDim() const { return variable_dim_; }
  const std::vector<int>& components() const { return components_; }
  const Eigen::VectorXd& value() const { return value_; }

 private:
  int variable_dim_;
  std::vector<int> components_;
  Eigen::VectorXd value_;
};

}  // namespace fixlag
