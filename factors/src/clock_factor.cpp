#include "fixlag/factors/clock_factor.hpp"

#include <cmath>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
Result<NoiseModelPtr> clockNoiseModel(double dt, const ClockNoise& noise) {
  if (!detail::positiveFinite(dt))
    return detail::invalidFactor("ClockFactor", "dt " + detail::shown(dt) +
                                                    " s; give a positive, finite time step");
  if (!(noise.q_bias > 0) || !(noise.q_drift > 0))
    return detail::invalidFactor("ClockFactor", "clock noise densities q_bias " +
                                                    detail::shown(noise.q_bias) + ", q_drift " +
                                                    detail::shown(noise.q_drift) + "; give both positive");
  return NoiseModel::covariance(clockCovariance(dt, noise));
}
}  // namespace

ClockFactor::ClockFactor(Key previous, Key current, const GnssStateLayout& layout, double dt,
                         const ClockNoise& noise)
    : Factor({previous, current}, clockNoiseModel(dt, noise)), layout_(layout), dt_(dt) {
  if (!layout.valid() || layout.drift < 0)
    invalidate("ClockFactor: the layout has no clock drift; give a layout with clock and drift");
  if (previous == current)
    invalidate("ClockFactor: previous and current key coincide; give two different epochs");
}

bool ClockFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                           std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  if (!detail::shapesMatch(x, residual, jacobians, 2, {layout_.dim, layout_.dim})) return false;
  const double b0 = x[0][layout_.clock], d0 = x[0][layout_.drift];
  const double b1 = x[1][layout_.clock], d1 = x[1][layout_.drift];
  if (!std::isfinite(b0) || !std::isfinite(d0) || !std::isfinite(b1) || !std::isfinite(d1))
    return false;
  residual[0] = b1 - b0 - dt_ * d0;
  residual[1] = d1 - d0;
  if (!jacobians.empty()) {
    Eigen::MatrixXd& J0 = jacobians[0];
    Eigen::MatrixXd& J1 = jacobians[1];
    J0.setZero();
    J1.setZero();
    J0(0, layout_.clock) = -1.0;
    J0(0, layout_.drift) = -dt_;
    J0(1, layout_.drift) = -1.0;
    J1(0, layout_.clock) = 1.0;
    J1(1, layout_.drift) = 1.0;
  }
  return true;
}

}  // namespace fixlag
