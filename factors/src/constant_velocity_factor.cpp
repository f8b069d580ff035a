#include "fixlag/factors/constant_velocity_factor.hpp"

#include <cmath>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
constexpr const char* kName = "ConstantVelocityFactor";

// Checked before the covariance is sized from the layout.
Result<NoiseModelPtr> motionNoise(const GnssStateLayout& layout, double dt,
                                  const ConstantVelocityNoise& noise) {
  if (!layout.valid() || layout.velocity < 0 || layout.drift < 0)
    return detail::invalidFactor(kName, "the layout lacks velocity or clock drift; give a layout "
                                        "with position, velocity, clock and drift");
  if (layout.n_isb > 0 && !layout.isbInState())
    return detail::invalidFactor(kName, "the ISBs are a separate variable; give a layout with the "
                                        "ISBs inside the epoch state");
  if (!detail::positiveFinite(dt))
    return detail::invalidFactor(kName, "dt " + detail::shown(dt) +
                                            " s; give a positive, finite time step");
  if (!(noise.q_acceleration > 0) || !(noise.clock.q_bias > 0) || !(noise.clock.q_drift > 0) ||
      !(noise.q_isb > 0))
    return detail::invalidFactor(kName, "a noise density (q_acceleration, clock q_bias, q_drift, "
                                        "q_isb) is not positive; give all four positive");
  return NoiseModel::covariance(ConstantVelocityFactor::covariance(dt, layout.n_isb, noise));
}
}  // namespace

Eigen::MatrixXd ConstantVelocityFactor::covariance(double dt, int n_isb,
                                                   const ConstantVelocityNoise& noise) {
  const int n = 8 + n_isb;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(n, n);
  const double qa = noise.q_acceleration;
  const double dt2 = dt * dt, dt3 = dt2 * dt;
  for (int a = 0; a < 3; ++a) {
    cov(a, a) = qa * dt3 / 3.0;
    cov(a, 3 + a) = cov(3 + a, a) = qa * dt2 / 2.0;
    cov(3 + a, 3 + a) = qa * dt;
  }
  cov.block<2, 2>(6, 6) = clockCovariance(dt, noise.clock);
  for (int i = 0; i < n_isb; ++i) cov(8 + i, 8 + i) = noise.q_isb * dt;
  return cov;
}

ConstantVelocityFactor::ConstantVelocityFactor(Key previous, Key current,
                                               const GnssStateLayout& layout, double dt,
                                               const ConstantVelocityNoise& noise)
    : Factor({previous, current}, motionNoise(layout, dt, noise)), layout_(layout), dt_(dt) {
  if (previous == current)
    invalidate("ConstantVelocityFactor: previous and current key coincide; give two different "
               "epochs");
}

bool ConstantVelocityFactor::evaluate(std::span<const double* const> x,
                                      Eigen::Ref<Eigen::VectorXd> residual,
                                      std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  const GnssStateLayout& L = layout_;
  const int n_isb = L.n_isb;
  if (!detail::shapesMatch(x, residual, jacobians, 8 + n_isb, {L.dim, L.dim})) return false;
  if (!detail::allFinite(x[0], L.dim) || !detail::allFinite(x[1], L.dim)) return false;
  using Vec3 = Eigen::Map<const Eigen::Vector3d>;
  const Vec3 p0(x[0] + L.position), v0(x[0] + L.velocity);
  const Vec3 p1(x[1] + L.position), v1(x[1] + L.velocity);
  residual.segment<3>(0) = p1 - p0 - dt_ * v0;
  residual.segment<3>(3) = v1 - v0;
  residual[6] = x[1][L.clock] - x[0][L.clock] - dt_ * x[0][L.drift];
  residual[7] = x[1][L.drift] - x[0][L.drift];
  for (int i = 0; i < n_isb; ++i) residual[8 + i] = x[1][L.isb + i] - x[0][L.isb + i];

  if (!jacobians.empty()) {
    Eigen::MatrixXd& J0 = jacobians[0];
    Eigen::MatrixXd& J1 = jacobians[1];
    J0.setZero();
    J1.setZero();
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    J0.block<3, 3>(0, L.position) = -I;
    J0.block<3, 3>(0, L.velocity) = -dt_ * I;
    J0.block<3, 3>(3, L.velocity) = -I;
    J1.block<3, 3>(0, L.position) = I;
    J1.block<3, 3>(3, L.velocity) = I;
    J0(6, L.clock) = -1.0;
    J0(6, L.drift) = -dt_;
    J0(7, L.drift) = -1.0;
    J1(6, L.clock) = 1.0;
    J1(7, L.drift) = 1.0;
    for (int i = 0; i < n_isb; ++i) {
      J0(8 + i, L.isb + i) = -1.0;
      J1(8 + i, L.isb + i) = 1.0;
    }
  }
  return true;
}

}  // namespace fixlag
