#include "fixlag/factors/yaw_rate_factor.hpp"

#include <cmath>
#include <numbers>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
Result<NoiseModelPtr> yawRateNoise(double variance) {
  if (!detail::positiveFinite(variance))
    return detail::invalidFactor("YawRateFactor", "variance " + detail::shown(variance) +
                                                      "; give a positive, finite variance (rad/s)^2");
  return NoiseModel::isotropic(1, std::sqrt(variance));
}

// Angle in (-π, π].
double wrapAngle(double a) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  a = std::remainder(a, two_pi);  // [-π, π]
  return a <= -std::numbers::pi ? a + two_pi : a;
}
}  // namespace

YawRateFactor::YawRateFactor(Key previous, Key current, const GnssStateLayout& layout, double dt,
                             double measured_yaw_rate, double variance, RobustKernelPtr kernel)
    : Factor({previous, current}, yawRateNoise(variance), std::move(kernel)),
      dim_(layout.dim),
      heading_(layout.heading),
      dt_(dt),
      measured_yaw_rate_(measured_yaw_rate) {
  if (!layout.valid() || layout.heading < 0)
    invalidate("YawRateFactor: the layout has no heading; give a layout with a heading");
  if (!detail::positiveFinite(dt))
    invalidate("YawRateFactor: dt " + detail::shown(dt) + " s; give a positive, finite time step");
  if (!std::isfinite(measured_yaw_rate))
    invalidate("YawRateFactor: the measured yaw rate is not finite; give a finite number");
  if (previous == current)
    invalidate("YawRateFactor: previous and current key coincide; give two different epochs");
}

bool YawRateFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                             std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  if (!detail::shapesMatch(x, residual, jacobians, 1, {dim_, dim_})) return false;
  const double psi0 = x[0][heading_], psi1 = x[1][heading_];
  if (!std::isfinite(psi0) || !std::isfinite(psi1)) return false;
  residual[0] = wrapAngle(psi1 - psi0) / dt_ - measured_yaw_rate_;
  if (!jacobians.empty()) {
    jacobians[0].setZero();
    jacobians[1].setZero();
    jacobians[0](0, heading_) = -1.0 / dt_;
    jacobians[1](0, heading_) = 1.0 / dt_;
  }
  return true;
}

}  // namespace fixlag
