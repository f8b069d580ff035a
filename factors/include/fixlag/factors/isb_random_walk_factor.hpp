// Inter-system biases as a random walk between epochs k-1 and k:
//   r = i_k - i_{k-1}  (one row per ISB), variance q_isb Δ each.
#pragma once

#include "fixlag/core/factor.hpp"
#include "fixlag/factors/gnss_state.hpp"

namespace fixlag {

class IsbRandomWalkFactor final : public Factor {
 public:
  /// The ISBs are inside the epoch states (layout.isb >= 0, layout.n_isb >= 1).
  /// `q_isb` in m²/s. dt <= 0 or q_isb <= 0 make the factor
  /// invalid (status()).
  IsbRandomWalkFactor(Key previous, Key current, const GnssStateLayout& layout, double dt,
                      double q_isb = 1e-4);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

 private:
  GnssStateLayout layout_;
};

}  // namespace fixlag
