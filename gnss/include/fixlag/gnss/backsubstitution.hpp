// Per-component partial back-substitution thresholds
// (NewVariable::wildfire_threshold): how far an old state's solution may lag
// before the smoother updates the states below it. The newest state is
// always exact; these only bound how stale older ones (and the weights and
// relinearization checks read from them) may be. Pseudoranges have σ of
// 5-14 m, so old positions and clocks to 0.5 m (a twentieth of σ: weights
// and the smoothed output move by less than that) are plenty, whereas the
// heading enters the odometry factor multiplied by the speed (10 m/s × 1e-3
// rad = 0.3 σ of the lateral velocity). The smoother's generic 1e-2 for
// every component kept positions and clocks to centimetres along the whole
// window: each epoch's pseudoranges move the whole smoothed trajectory by
// more than that, so every update walked it all.
#pragma once

namespace fixlag::gnss::backsubstitution {

inline constexpr double kPosition = 0.5;  ///< m
inline constexpr double kVelocity = 0.2;  ///< m/s
inline constexpr double kClock = 0.5;     ///< m (clock, ISB)
inline constexpr double kDrift = 0.1;     ///< m/s
inline constexpr double kHeading = 1e-3;   ///< rad
inline constexpr double kSwitch = 0.05;

}  // namespace fixlag::gnss::backsubstitution
