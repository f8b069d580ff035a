// Physical and ellipsoid constants of the GNSS models (IS-GPS-200, WGS-84).
// The one place they are defined.
#pragma once

namespace fixlag {

/// Speed of light in vacuum, m/s.
inline constexpr double kSpeedOfLight = 299792458.0;
/// Earth rotation rate (WGS-84 / IS-GPS-200), rad/s.
inline constexpr double kEarthRotationRate = 7.2921151467e-5;

/// WGS-84 semi-major axis a, m.
inline constexpr double kWgs84SemiMajorAxis = 6378137.0;
/// WGS-84 flattening f.
inline constexpr double kWgs84Flattening = 1.0 / 298.257223563;
/// WGS-84 first eccentricity squared e² = f (2 - f).
inline constexpr double kWgs84EccentricitySq = kWgs84Flattening * (2.0 - kWgs84Flattening);

}  // namespace fixlag
