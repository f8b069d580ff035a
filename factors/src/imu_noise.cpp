#include "fixlag/factors/imu_noise.hpp"

#include <cmath>

#include "factor_checks.hpp"

namespace fixlag {

Eigen::Vector3d ImuNoise::accelSampleVariance(double period) const {
  return Eigen::Vector3d::Constant(accel_noise_density * accel_noise_density / period);
}

Eigen::Vector3d ImuNoise::gyroSampleVariance(double period) const {
  return Eigen::Vector3d::Constant(gyro_noise_density * gyro_noise_density / period);
}

Status ImuNoise::validate() const {
  const std::pair<const char*, double> figures[] = {
      {"accel_noise_density", accel_noise_density}, {"gyro_noise_density", gyro_noise_density},
      {"accel_bias_walk", accel_bias_walk},         {"gyro_bias_walk", gyro_bias_walk},
      {"accel_bias_sigma", accel_bias_sigma},       {"gyro_bias_sigma", gyro_bias_sigma}};
  for (const auto& [name, v] : figures)
    if (!detail::positiveFinite(v))
      return Status::invalidArgument(std::string("ImuNoise::") + name + " is " + detail::shown(v) +
                                     "; give a positive, finite figure");
  return Status::success();
}

Result<ImuNoise> imuNoisePreset(const std::string& grade) {
  constexpr double kG = 9.80665;            // m/s² per g
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  ImuNoise n;
  if (grade == "consumer") {
    n.accel_noise_density = 150e-6 * kG;    // 150 µg/√Hz
    n.gyro_noise_density = 0.01 * kDeg;     // 0.01 °/s/√Hz
    n.accel_bias_walk = 1e-4;
    n.gyro_bias_walk = 1e-5;
    n.accel_bias_sigma = 0.05;
    n.gyro_bias_sigma = 0.1 * kDeg;         // 0.1 °/s
  } else if (grade == "tactical") {
    n.accel_noise_density = 50e-6 * kG;     // 50 µg/√Hz
    n.gyro_noise_density = 3.64e-5;         // 0.125 °/√h
    n.accel_bias_walk = 1e-5;
    n.gyro_bias_walk = 1e-7;
    n.accel_bias_sigma = 1e-3 * kG;         // 1 mg
    n.gyro_bias_sigma = 1.0 * kDeg / 3600;  // 1 °/h
  } else if (grade == "navigation") {
    n.accel_noise_density = 10e-6 * kG;     // 10 µg/√Hz
    n.gyro_noise_density = 5.82e-7;         // 0.002 °/√h
    n.accel_bias_walk = 1e-6;
    n.gyro_bias_walk = 1e-9;
    n.accel_bias_sigma = 25e-6 * kG;        // 25 µg
    n.gyro_bias_sigma = 0.003 * kDeg / 3600;  // 0.003 °/h
  } else {
    return Status::notFound("unknown IMU grade '" + grade + "'; use consumer, tactical or navigation");
  }
  return n;
}

}  // namespace fixlag
