// Preintegrated IMU measurements between two epochs (on-manifold
// preintegration, Forster et al., TRO 2017), in the body frame of the first
// epoch and independent of its state:
//   ΔR = Π Exp((ω̃ - b̄_g) δt),   Δv = Σ ΔR (f̃ - b̄_a) δt,   Δp = Σ Δv δt + ½ ΔR (f̃ - b̄_a) δt²
// with first-order Jacobians with respect to the biases (so a bias change
// needs no re-integration) and the covariance of the preintegration error
// [δφ, δv, δp], propagated from per-sample noise variances.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace fixlag {

/// One sample as integrate() took it (kept with keepSteps(), for re-integration).
struct ImuStep {
  Eigen::Vector3d specific_force, angular_rate;
  double dt;
  Eigen::Vector3d force_variance, rate_variance;
};

class ImuPreintegration {
 public:
  /// Biases (accelerometer m/s², gyroscope rad/s) at which the samples are integrated.
  explicit ImuPreintegration(const Eigen::Vector3d& accel_bias = Eigen::Vector3d::Zero(),
                             const Eigen::Vector3d& gyro_bias = Eigen::Vector3d::Zero());

  /// Adds one sample held for `dt` seconds: specific force (m/s²) and angular
  /// rate (rad/s) in the body frame, with the variances of this sample's
  /// specific force ((m/s²)²) and rate ((rad/s)²) — discrete per-sample noise,
  /// as the data format gives it. Returns false (and ignores the sample) for
  /// non-finite input or dt <= 0.
  bool integrate(const Eigen::Vector3d& specific_force, const Eigen::Vector3d& angular_rate, double dt,
                 const Eigen::Vector3d& force_variance, const Eigen::Vector3d& rate_variance);

  double dt() const { return dt_; }
  const Eigen::Matrix3d& deltaR() const { return dR_; }
  const Eigen::Vector3d& deltaV() const { return dV_; }
  const Eigen::Vector3d& deltaP() const { return dP_; }
  const Eigen::Vector3d& accelBias() const { return bias_a_; }
  const Eigen::Vector3d& gyroBias() const { return bias_g_; }
  /// Keep every sample integrate() takes from now on, so that reintegrated()
  /// can integrate them again at other biases (about 100 bytes a sample).
  void keepSteps(bool keep = true) { keep_steps_ = keep; }
  const std::vector<ImuStep>& steps() const { return steps_; }
  /// The same samples integrated at other biases; empty (dt() == 0) unless
  /// every sample was kept.
  ImuPreintegration reintegrated(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias) const;
  /// As reintegrated(), into `out`, which keeps no steps of its own (it
  /// cannot be re-integrated itself): no allocation, for a factor that
  /// re-integrates in its evaluation.
  void reintegrateInto(const Eigen::Vector3d& accel_bias, const Eigen::Vector3d& gyro_bias,
                       ImuPreintegration& out) const;

  /// Covariance of [δφ, δv, δp] (9 x 9).
  const Eigen::Matrix<double, 9, 9>& covariance() const { return cov_; }

  // d(ΔR, Δv, Δp)/d(bias); ΔR's is on the right tangent: ΔR(b̄+δ) ≈ ΔR Exp(J δ).
  const Eigen::Matrix3d& dR_dbg() const { return dR_dbg_; }
  const Eigen::Matrix3d& dV_dba() const { return dV_dba_; }
  const Eigen::Matrix3d& dV_dbg() const { return dV_dbg_; }
  const Eigen::Matrix3d& dP_dba() const { return dP_dba_; }
  const Eigen::Matrix3d& dP_dbg() const { return dP_dbg_; }

 private:
  Eigen::Vector3d bias_a_, bias_g_;
  double dt_ = 0;
  Eigen::Matrix3d dR_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dV_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dP_ = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 9, 9> cov_ = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix3d dR_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dV_dba_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dV_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dP_dba_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dP_dbg_ = Eigen::Matrix3d::Zero();
  bool keep_steps_ = false;
  bool all_kept_ = true;  ///< every integrated sample is in steps_
  std::vector<ImuStep> steps_;
};

}  // namespace fixlag
