// Per-component partial back-substitution thresholds
// (NewVariable::wildfire_threshold): how far an old state's solution may lag
// before the smoother updates the states below it. The newest state is
// always exact; these only bound how stale older ones (and the weights and
// relinearization checks read from them) may be: positions and clocks to a
// small fraction of a pseudorange σ, the heading to what the odometry factor
// turns into a fraction of the velocity's σ at driving speed. Figures:
// docs/robustness.md.
#pragma once

namespace fixlag::gnss::backsubstitution {

inline constexpr double kPosition = 0.5;  ///< m
inline constexpr double kVelocity = 0.2;  ///< m/s
inline constexpr double kClock = 0.5;     ///< m (clock, ISB)
inline constexpr double kDrift = 0.1;     ///< m/s
inline constexpr double kHeading = 1e-3;   ///< rad
inline constexpr double kSwitch = 0.05;
inline constexpr double kWetDelay = 0.01;  ///< m, the residual zenith wet delay
// gnss-imu
inline constexpr double kImuVelocity = 0.05;  ///< m/s
inline constexpr double kAccelBias = 1e-3;    ///< m/s²
inline constexpr double kGyroBias = 1e-4;     ///< rad/s
inline constexpr double kAttitude = 1e-3;     ///< rad
inline constexpr double kUnknownHeading = 0.5;  ///< rad, about body z before the heading is known

}  // namespace fixlag::gnss::backsubstitution
