// A block of a vector variable as a random walk between epochs k-1 and k:
//   r = x_k[offset .. offset+n) - x_{k-1}[offset .. offset+n),
// variance rate_i Δ per component (e.g. the IMU bias random walks).
#pragma once

#include <Eigen/Core>

#include "fixlag/core/factor.hpp"

namespace fixlag {

class RandomWalkFactor final : public Factor {
 public:
  /// `variance_rates` (one per component, units²/s) sets the block length.
  /// dt <= 0, rates <= 0 or a block outside the variable make the factor
  /// invalid (status()).
  RandomWalkFactor(Key previous, Key current, int variable_dim, int offset,
                   const Eigen::VectorXd& variance_rates, double dt);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

 private:
  int variable_dim_;
  int offset_;
};

}  // namespace fixlag
