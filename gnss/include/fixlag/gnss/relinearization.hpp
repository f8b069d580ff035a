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
// and velocity errors couple into its Jacobians. The accelerometer bias
// enters it linearly (first order) until the factor integrates its samples
// again (ImuReintegration, 0.05 m/s²), so it needs relinearizing no sooner.
// A rotation's second-order error scales with the vector it rotates: about
// body x and y (the tilt) that is gravity, |g|Δt ≈ 1 m/s per 0.1 s step;
// about body z (the heading, body z near the vertical for a car) only the
// horizontal velocity change, |a|Δt ≤ 0.3 m/s, so the heading takes a wider
// threshold for the same error (½δ² rad of bias, 4.5e-4 rad at 0.03).
inline constexpr double kImuPosition = 1.0;  ///< m
inline constexpr double kImuVelocity = 0.1;  ///< m/s
inline constexpr double kAccelBias = 0.05;   ///< m/s²
inline constexpr double kGyroBias = 1e-3;    ///< rad/s
inline constexpr double kAttitude = 5e-3;    ///< rad, about body x and y
inline constexpr double kImuHeading = 0.03;  ///< rad, about body z once the heading is known
inline constexpr double kUnknownHeading = 0.5;  ///< rad, about body z before the heading is known

}  // namespace fixlag::gnss::relinearization
