// The receiver clock model of bench/PROBLEM.md: bias b and drift d driven by
// white noise (q_b on the bias, q_d on the drift), discretized over Δ.
#pragma once

#include <Eigen/Core>

namespace fixlag {

struct ClockNoise {
  double q_bias = 0.1;    ///< m²/s, white noise on the bias
  double q_drift = 0.01;  ///< m²/s³, white noise on the drift
};

/// Covariance of [b_k - b_{k-1} - Δ d_{k-1}; d_k - d_{k-1}]:
/// [[q_b Δ + q_d Δ³/3, q_d Δ²/2], [q_d Δ²/2, q_d Δ]].
Eigen::Matrix2d clockCovariance(double dt, const ClockNoise& noise = {});

}  // namespace fixlag
