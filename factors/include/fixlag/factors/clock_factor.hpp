// Receiver clock bias/drift between epochs k-1 and k (the clock part of the
// motion model; gnss-odo uses it alone):
//   r = [b_k - b_{k-1} - Δ d_{k-1};  d_k - d_{k-1}],  covariance clockCovariance(Δ).
#pragma once

#include "fixlag/core/factor.hpp"
#include "fixlag/factors/clock_noise.hpp"
#include "fixlag/factors/gnss_state.hpp"

namespace fixlag {

class ClockFactor final : public Factor {
 public:
  /// Keys are the epoch states k-1 and k (same layout, which needs clock and
  /// drift). dt <= 0 or a layout without drift make the factor invalid (status()).
  ClockFactor(Key previous, Key current, const GnssStateLayout& layout, double dt,
              const ClockNoise& noise = {});

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  double dt() const { return dt_; }

 private:
  GnssStateLayout layout_;
  double dt_;
};

}  // namespace fixlag
