// WGS-84 conversions between ECEF, geodetic coordinates and local East-North-Up.
#pragma once

#include <Eigen/Core>

namespace fixlag::io {

namespace wgs84 {
inline constexpr double kSemiMajorAxis = 6378137.0;           // a, m
inline constexpr double kFlattening = 1.0 / 298.257223563;     // f
inline constexpr double kEccentricitySq = kFlattening * (2.0 - kFlattening);  // e²
}  // namespace wgs84

struct Geodetic {
  double lat_rad = 0;
  double lon_rad = 0;
  double height_m = 0;  ///< above the ellipsoid
};

/// ECEF (m) to geodetic latitude, longitude and ellipsoidal height.
/// Accurate to well below a millimetre for points near the Earth's surface.
Geodetic ecefToGeodetic(const Eigen::Vector3d& ecef);
Eigen::Vector3d geodeticToEcef(const Geodetic& geo);

/// Rotation taking ECEF vectors to East-North-Up at (lat, lon).
Eigen::Matrix3d ecefToEnuRotation(double lat_rad, double lon_rad);

/// ENU coordinates of `point` relative to `origin` (both ECEF), in the local
/// frame at `origin`.
Eigen::Vector3d ecefToEnu(const Eigen::Vector3d& point, const Eigen::Vector3d& origin);

double degrees(double rad);
double radians(double deg);

}  // namespace fixlag::io
