#include "fixlag/factors/odometry_factor.hpp"

#include <cmath>
#include <string>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
Result<NoiseModelPtr> odometryNoise(const Eigen::Vector3d& variances) {
  for (int i = 0; i < 3; ++i)
    if (!detail::positiveFinite(variances[i]))
      return detail::invalidFactor("OdometryFactor", "variance " + detail::shown(variances[i]) +
                                                         " of axis " + std::to_string(i) +
                                                         "; give three positive, finite variances");
  return NoiseModel::fromVariances(variances);
}
}  // namespace

Eigen::Matrix3d OdometryFactor::enuToBody(double heading) {
  const double c = std::cos(heading), s = std::sin(heading);
  Eigen::Matrix3d Rz;  // R_z(-ψ)
  Rz << c, s, 0, -s, c, 0, 0, 0, 1;
  return Rz;
}

OdometryFactor::OdometryFactor(Key previous, Key current, const GnssStateLayout& layout,
                               const Eigen::Matrix3d& ecef_to_enu, double dt,
                               const Eigen::Vector3d& measured_velocity,
                               const Eigen::Vector3d& variances, RobustKernelPtr kernel)
    : Factor({previous, current}, odometryNoise(variances), std::move(kernel)),
      layout_(layout),
      ecef_to_enu_(ecef_to_enu),
      dt_(dt),
      measured_velocity_(measured_velocity) {
  if (!layout.valid() || layout.heading < 0)
    invalidate("OdometryFactor: the layout has no heading; give a layout with position and heading");
  if (!detail::positiveFinite(dt))
    invalidate("OdometryFactor: dt " + detail::shown(dt) + " s; give a positive, finite time step");
  if (!ecef_to_enu.allFinite() || !measured_velocity.allFinite())
    invalidate("OdometryFactor: the rotation or the measured velocity is not finite; give finite "
               "numbers");
  if (previous == current)
    invalidate("OdometryFactor: previous and current key coincide; give two different epochs");
}

bool OdometryFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                              std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  const GnssStateLayout& L = layout_;
  if (!detail::shapesMatch(x, residual, jacobians, 3, {L.dim, L.dim})) return false;
  const Eigen::Map<const Eigen::Vector3d> p0(x[0] + L.position), p1(x[1] + L.position);
  const double psi = x[0][L.heading];
  if (!p0.allFinite() || !p1.allFinite() || !std::isfinite(psi)) return false;

  const Eigen::Vector3d enu_velocity = ecef_to_enu_ * (p1 - p0) / dt_;
  const Eigen::Matrix3d Rz = enuToBody(psi);
  residual = Rz * enu_velocity - measured_velocity_;

  if (!jacobians.empty()) {
    const Eigen::Matrix3d A = Rz * ecef_to_enu_ / dt_;  // du/dp_k
    const double c = std::cos(psi), s = std::sin(psi);
    Eigen::Matrix3d dRz;  // d R_z(-ψ) / dψ
    dRz << -s, c, 0, -c, -s, 0, 0, 0, 0;
    Eigen::MatrixXd& J0 = jacobians[0];
    Eigen::MatrixXd& J1 = jacobians[1];
    J0.setZero();
    J1.setZero();
    J0.block<3, 3>(0, L.position) = -A;
    J0.col(L.heading) = dRz * enu_velocity;
    J1.block<3, 3>(0, L.position) = A;
  }
  return true;
}

}  // namespace fixlag
