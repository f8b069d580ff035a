// WGS-84 geodetic coordinates and the local East-North-Up frame, just what the
// factors need (the odometry factor's fixed ECEF→ENU rotation). Kept inside
// factors so that factors depends on core only.
#pragma once

#include <Eigen/Core>

namespace fixlag {

inline constexpr double kWgs84SemiMajorAxis = 6378137.0;             ///< a, m
inline constexpr double kWgs84Flattening = 1.0 / 298.257223563;      ///< f

/// Geodetic latitude and longitude (rad) and ellipsoidal height (m), WGS-84.
struct GeodeticPosition {
  double latitude = 0;
  double longitude = 0;
  double height = 0;
};

/// ECEF (m) to geodetic (iterative; sub-millimetre anywhere near the earth).
GeodeticPosition ecefToGeodetic(const Eigen::Vector3d& ecef);
/// Geodetic to ECEF (m).
Eigen::Vector3d geodeticToEcef(const GeodeticPosition& geodetic);

/// Rotation R with x_enu = R x_ecef at geodetic latitude/longitude (rad):
/// rows are the East, North and Up unit vectors in ECEF.
Eigen::Matrix3d ecefToEnuRotation(double latitude, double longitude);
/// Same, at the geodetic latitude/longitude of an ECEF reference point.
Eigen::Matrix3d ecefToEnuRotation(const Eigen::Vector3d& ecef_reference);

}  // namespace fixlag
