// Per-component relinearization thresholds (NewVariable::relinearize_threshold)
// from how non-linear each quantity's factors are. A pseudorange is linear in
// position to δ²/(2·2e7 m), so a 50 m move changes its linearization by 6e-5 m,
// far below a pseudorange σ of metres; velocity, clock, drift and ISBs enter
// only linear factors; the heading enters the odometry factor through sin/cos;
// a switch through ψ(s)·e. Why not smaller: docs/robustness.md.
#pragma once

namespace fixlag::gnss::relinearization {

inline constexpr double kPosition = 50.0;  ///< m
inline constexpr double kLinear = 1e3;     ///< velocity, clock, drift, ISB
inline constexpr double kHeading = 0.01;   ///< rad
inline constexpr double kSwitch = 0.05;
// gnss-imu: the IMU factor rotates its residuals by the attitude, so position
// and velocity errors couple into its Jacobians; the biases enter to first order.
inline constexpr double kImuPosition = 1.0;  ///< m
inline constexpr double kImuVelocity = 0.1;  ///< m/s
inline constexpr double kAccelBias = 0.01;   ///< m/s²
inline constexpr double kGyroBias = 1e-3;    ///< rad/s
inline constexpr double kAttitude = 5e-3;    ///< rad
inline constexpr double kUnknownHeading = 0.5;  ///< rad, about body z before the heading is known

}  // namespace fixlag::gnss::relinearization
