// Wheel odometry velocity between epochs k-1 and k (gnss-odo):
//   u   = R_z(-ψ_{k-1}) R (p_k - p_{k-1}) / Δ      (forward, left, up)
//   r   = u - v_meas                               σ² per axis from the record
// R is the fixed ECEF→ENU rotation (local_frame.hpp); R_z(a) rotates about Up
// by a, and ψ is the angle of the body x axis from East towards North, so
// R_z(-ψ) takes ENU components to body (forward, left, up) components.
#pragma once

#include <Eigen/Core>

#include "fixlag/core/factor.hpp"
#include "fixlag/factors/gnss_state.hpp"

namespace fixlag {

class OdometryFactor final : public Factor {
 public:
  /// Keys are the epoch states k-1 and k (layout needs position and heading).
  /// dt <= 0, a layout without heading, non-finite numbers or non-positive
  /// variances make the factor invalid (status()).
  OdometryFactor(Key previous, Key current, const GnssStateLayout& layout,
                 const Eigen::Matrix3d& ecef_to_enu, double dt,
                 const Eigen::Vector3d& measured_velocity, const Eigen::Vector3d& variances,
                 RobustKernelPtr kernel = nullptr);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  /// R_z(-ψ): ENU components to body (forward, left, up).
  static Eigen::Matrix3d enuToBody(double heading);

 private:
  GnssStateLayout layout_;
  Eigen::Matrix3d ecef_to_enu_;
  double dt_;
  Eigen::Vector3d measured_velocity_;
};

}  // namespace fixlag
