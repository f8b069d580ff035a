// Physical constants of the reference GNSS models (bench/PROBLEM.md).
#pragma once

namespace fixlag {

/// Speed of light in vacuum, m/s.
inline constexpr double kSpeedOfLight = 299792458.0;
/// Earth rotation rate (WGS-84 / IS-GPS-200), rad/s.
inline constexpr double kEarthRotationRate = 7.2921151467e-5;

}  // namespace fixlag
