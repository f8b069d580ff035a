#include "fixlag/factors/yaw_rate_factor.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
NoiseModelPtr yawRateNoise(double variance) {
  if (!(variance > 0) || !std::isfinite(variance))
    throw std::invalid_argument("YawRateFactor: variance must be positive and finite");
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
    throw std::invalid_argument("YawRateFactor: the layout needs a heading");
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("YawRateFactor: dt must be positive");
  if (!std::isfinite(measured_yaw_rate))
    throw std::invalid_argument("YawRateFactor: non-finite measurement");
  if (previous == current) throw std::invalid_argument("YawRateFactor: keys coincide");
}

bool YawRateFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                             std::span<Eigen::MatrixXd> jacobians) const {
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
