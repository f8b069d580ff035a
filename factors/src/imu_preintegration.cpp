#include "fixlag/factors/imu_preintegration.hpp"

#include <cmath>

#include "fixlag/core/manifold.hpp"

namespace fixlag {

ImuPreintegration::ImuPreintegration(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias)
    : bias_a_(accel_bias), bias_g_(gyro_bias) {}

bool ImuPreintegration::integrate(const Eigen::Vector3d& specific_force, const Eigen::Vector3d& angular_rate,
                                  double dt, const Eigen::Vector3d& force_variance,
                                  const Eigen::Vector3d& rate_variance) {
  if (!(dt > 0) || !std::isfinite(dt) || !specific_force.allFinite() || !angular_rate.allFinite() ||
      !force_variance.allFinite() || !rate_variance.allFinite() || (force_variance.array() < 0).any() ||
      (rate_variance.array() < 0).any())
    return false;
  if (keep_steps_) steps_.push_back({specific_force, angular_rate, dt, force_variance, rate_variance});
  else all_kept_ = false;
  using manifold::hat;
  const Eigen::Vector3d a = specific_force - bias_a_;
  const Eigen::Vector3d w = angular_rate - bias_g_;
  const Eigen::Vector3d theta = w * dt;
  const Eigen::Matrix3d dR_step = manifold::expSO3(theta);
  const Eigen::Matrix3d Jr = manifold::rightJacobianSO3(theta);
  // The body turns by θ during the sample: the specific force is rotated by
  // ΔR (I + [θ]×/2) on average over the step for the velocity and by
  // ΔR (I + [θ]×/3) for the position (first order in θ). Without it the
  // increments lag the rotation by half a step: 6 mm/s per second of a
  // car's turn, far above a tactical accelerometer's noise.
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Mv = dR_ * (I + 0.5 * hat(theta));
  const Eigen::Matrix3d Mp = dR_ * (I + hat(theta) / 3.0);
  const Eigen::Matrix3d Ra_hat = dR_ * hat(a);
  const double dt2 = dt * dt;

  // Error-state transition of [δφ, δv, δp] and the noise input matrices,
  // all with the values before this sample.
  Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Identity();
  A.block<3, 3>(0, 0) = dR_step.transpose();
  A.block<3, 3>(3, 0) = -Ra_hat * dt;
  A.block<3, 3>(6, 0) = -0.5 * Ra_hat * dt2;
  A.block<3, 3>(6, 3) = Eigen::Matrix3d::Identity() * dt;
  Eigen::Matrix<double, 9, 3> Bg = Eigen::Matrix<double, 9, 3>::Zero();
  Bg.block<3, 3>(0, 0) = Jr * dt;
  Eigen::Matrix<double, 9, 3> Ba = Eigen::Matrix<double, 9, 3>::Zero();
  Ba.block<3, 3>(3, 0) = Mv * dt;
  Ba.block<3, 3>(6, 0) = 0.5 * Mp * dt2;
  cov_ = A * cov_ * A.transpose() + Bg * rate_variance.asDiagonal() * Bg.transpose() +
         Ba * force_variance.asDiagonal() * Ba.transpose();

  // Bias Jacobians (position first: it uses the old velocity and rotation ones).
  dP_dba_ += dV_dba_ * dt - 0.5 * Mp * dt2;
  dP_dbg_ += dV_dbg_ * dt - 0.5 * Ra_hat * dR_dbg_ * dt2;
  dV_dba_ -= Mv * dt;
  dV_dbg_ -= Ra_hat * dR_dbg_ * dt;
  dR_dbg_ = dR_step.transpose() * dR_dbg_ - Jr * dt;

  dP_ += dV_ * dt + 0.5 * Mp * a * dt2;
  dV_ += Mv * a * dt;
  dR_ = dR_ * dR_step;
  dt_ += dt;
  return true;
}

ImuPreintegration ImuPreintegration::reintegrated(const Eigen::Vector3d& accel_bias,
                                                  const Eigen::Vector3d& gyro_bias) const {
  ImuPreintegration out(accel_bias, gyro_bias);
  if (!all_kept_ || steps_.empty()) return out;
  out.keepSteps(true);
  out.steps_.reserve(steps_.size());  // one allocation, not one per doubling
  for (const ImuStep& s : steps_)
    out.integrate(s.specific_force, s.angular_rate, s.dt, s.force_variance, s.rate_variance);
  return out;
}

void ImuPreintegration::reintegrateInto(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias,
                                        ImuPreintegration& out) const {
  out = ImuPreintegration(accel_bias, gyro_bias);  // moves an empty step list in: frees nothing kept
  if (!all_kept_ || steps_.empty()) return;
  for (const ImuStep& s : steps_)
    out.integrate(s.specific_force, s.angular_rate, s.dt, s.force_variance, s.rate_variance);
}

}  // namespace fixlag
