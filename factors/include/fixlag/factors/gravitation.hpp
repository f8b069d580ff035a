// Earth gravitation (attraction only, no centrifugal term) in ECEF: point mass
// plus the J2 oblateness term, enough for IMU mechanization over short
// intervals (residual error of the model ~1e-5 m/s² near the surface).
#pragma once

#include <Eigen/Core>

namespace fixlag {

inline constexpr double kEarthGravitationalConstant = 3.986004418e14;  ///< GM, m³/s²
inline constexpr double kEarthJ2 = 1.08262668e-3;

/// Gravitational acceleration (m/s²) at ECEF position `p` (m).
Eigen::Vector3d gravitationEcef(const Eigen::Vector3d& p);

}  // namespace fixlag
