// Measured turn rate about the vertical between epochs k-1 and k (gnss-odo):
//   r = wrap(ψ_k - ψ_{k-1}) / Δ - ω_z,meas
// The heading difference is wrapped to (-π, π] so that a state that keeps ψ
// in a bounded range does not see a 2π jump; the Jacobian is unaffected.
#pragma once

#include "fixlag/core/factor.hpp"
#include "fixlag/factors/gnss_state.hpp"

namespace fixlag {

class YawRateFactor final : public Factor {
 public:
  /// Keys are the epoch states k-1 and k (layout needs heading). dt <= 0,
  /// no heading or variance <= 0 make the factor invalid (status()).
  YawRateFactor(Key previous, Key current, const GnssStateLayout& layout, double dt,
                double measured_yaw_rate, double variance, RobustKernelPtr kernel = nullptr);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

 private:
  int dim_;
  int heading_;
  double dt_;
  double measured_yaw_rate_;
};

}  // namespace fixlag
