// IMU noise figures: white-noise densities, bias random walks and turn-on
// bias uncertainty, with presets for three sensor grades. The preset figures
// are the ones the benchmark simulator uses (shared/tools/sim/README.md,
// "IMU grades"); docs/imu.md lists them and what they mean per sample.
#pragma once

#include <Eigen/Core>
#include <string>

#include "fixlag/common/status.hpp"

namespace fixlag {

struct ImuNoise {
  double accel_noise_density = 1.47e-3;  ///< m/s²/√Hz (white noise on the specific force)
  double gyro_noise_density = 1.75e-4;   ///< rad/s/√Hz (white noise on the angular rate)
  double accel_bias_walk = 1e-4;         ///< m/s²/√s (accelerometer bias random walk)
  double gyro_bias_walk = 1e-5;          ///< rad/s/√s (gyroscope bias random walk)
  double accel_bias_sigma = 0.05;        ///< m/s², 1σ turn-on bias (the initial bias prior)
  double gyro_bias_sigma = 1.745e-3;     ///< rad/s, 1σ turn-on bias

  /// Per-sample variances of white noise sampled every `period` s
  /// (density² / period), what an `imu` line's last six columns carry.
  Eigen::Vector3d accelSampleVariance(double period) const;
  Eigen::Vector3d gyroSampleVariance(double period) const;

  /// Ok, or the first figure that is not positive and finite.
  Status validate() const;
};

/// `consumer`, `tactical` or `navigation`; not found for another name (the
/// message lists the three).
Result<ImuNoise> imuNoisePreset(const std::string& grade);

}  // namespace fixlag
