// WGS-84 conversions between ECEF, geodetic coordinates and the local
// East-North-Up frame: the one implementation every module uses.
#pragma once

#include <Eigen/Core>

#include "fixlag/common/constants.hpp"

namespace fixlag {

struct Geodetic {
  double lat_rad = 0;
  double lon_rad = 0;
  double height_m = 0;  ///< above the ellipsoid
};

/// ECEF (m) to geodetic latitude, longitude and ellipsoidal height.
/// Accurate to well below a millimetre for points near the Earth's surface,
/// well behaved at the poles.
Geodetic ecefToGeodetic(const Eigen::Vector3d& ecef);
Eigen::Vector3d geodeticToEcef(const Geodetic& geo);

/// Rotation R with x_enu = R x_ecef at (lat, lon): rows are the East, North
/// and Up unit vectors in ECEF.
Eigen::Matrix3d ecefToEnuRotation(double lat_rad, double lon_rad);
/// Same, at the geodetic latitude and longitude of an ECEF point.
Eigen::Matrix3d ecefToEnuRotation(const Eigen::Vector3d& ecef_reference);

/// ENU coordinates of `point` relative to `origin` (both ECEF), in the local
/// frame at `origin`.
Eigen::Vector3d ecefToEnu(const Eigen::Vector3d& point, const Eigen::Vector3d& origin);

double degrees(double rad);
double radians(double deg);

}  // namespace fixlag
