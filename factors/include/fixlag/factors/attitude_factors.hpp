// Factors on the SO(3) attitude variables of gnss-imu (body to ECEF, tangent
// on the right: R ⊕ δ = R Exp(δ), so δ is in the body frame).
//
// AttitudePriorFactor:  r = Log(R̄ᵀ R), diagonal σ per body axis. For a
//   vehicle near level, body z is about the local vertical, so (σ_x, σ_y)
//   bound roll and pitch and σ_z the heading: the start of gnss-imu uses it
//   for tilt from the accelerometers with a loose heading, and later for the
//   heading from the GNSS velocity.
// ZeroRotationFactor:   r = Log(R_iᵀ R_j), isotropic σ: the body does not turn
//   with respect to the earth between two epochs (a vehicle standing still).
#pragma once

#include <Eigen/Core>

#include "fixlag/core/factor.hpp"

namespace fixlag {

class AttitudePriorFactor final : public Factor {
 public:
  /// `rotation` must be a rotation matrix, `sigma` positive and finite (rad),
  /// else the factor is invalid (status()).
  AttitudePriorFactor(Key attitude, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& sigma);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

 private:
  Eigen::Matrix3d prior_;
};

class ZeroRotationFactor final : public Factor {
 public:
  /// `sigma` (rad) positive and finite, distinct keys, else invalid (status()).
  ZeroRotationFactor(Key attitude_i, Key attitude_j, double sigma);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;
};

}  // namespace fixlag
