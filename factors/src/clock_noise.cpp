#include "fixlag/factors/clock_noise.hpp"

namespace fixlag {

Eigen::Matrix2d clockCovariance(double dt, const ClockNoise& noise) {
  const double dt2 = dt * dt;
  const double dt3 = dt2 * dt;
  Eigen::Matrix2d cov;
  cov << noise.q_bias * dt + noise.q_drift * dt3 / 3.0, noise.q_drift * dt2 / 2.0,
      noise.q_drift * dt2 / 2.0, noise.q_drift * dt;
  return cov;
}

}  // namespace fixlag
