#include "fixlag/common/geodesy.hpp"

#include <cmath>
#include <numbers>

namespace fixlag {

Geodetic ecefToGeodetic(const Eigen::Vector3d& ecef) {
  const double x = ecef.x(), y = ecef.y(), z = ecef.z();
  const double p = std::hypot(x, y);
  Geodetic g;
  g.lon_rad = std::atan2(y, x);
  // Fixed-point iteration on latitude, phi = atan2(z + e² N sin(phi), p):
  // converges to 1e-15 rad in a few steps near the surface and, unlike the
  // h = p / cos(phi) - N form, stays well behaved at the poles.
  double lat = std::atan2(z, p * (1.0 - kWgs84EccentricitySq));
  for (int i = 0; i < 20; ++i) {
    const double s = std::sin(lat);
    const double n = kWgs84SemiMajorAxis / std::sqrt(1.0 - kWgs84EccentricitySq * s * s);
    const double next = std::atan2(z + kWgs84EccentricitySq * n * s, p);
    const bool done = std::abs(next - lat) < 1e-15;
    lat = next;
    if (done) break;
  }
  const double s = std::sin(lat);
  const double c = std::cos(lat);
  g.lat_rad = lat;
  g.height_m = p * c + z * s - kWgs84SemiMajorAxis * std::sqrt(1.0 - kWgs84EccentricitySq * s * s);
  return g;
}

Eigen::Vector3d geodeticToEcef(const Geodetic& geo) {
  const double s = std::sin(geo.lat_rad);
  const double c = std::cos(geo.lat_rad);
  const double n = kWgs84SemiMajorAxis / std::sqrt(1.0 - kWgs84EccentricitySq * s * s);
  return {(n + geo.height_m) * c * std::cos(geo.lon_rad),
          (n + geo.height_m) * c * std::sin(geo.lon_rad),
          (n * (1.0 - kWgs84EccentricitySq) + geo.height_m) * s};
}

Eigen::Matrix3d ecefToEnuRotation(double lat_rad, double lon_rad) {
  const double sl = std::sin(lat_rad), cl = std::cos(lat_rad);
  const double so = std::sin(lon_rad), co = std::cos(lon_rad);
  Eigen::Matrix3d r;
  r << -so, co, 0.0,
       -sl * co, -sl * so, cl,
       cl * co, cl * so, sl;
  return r;
}

Eigen::Matrix3d ecefToEnuRotation(const Eigen::Vector3d& ecef_reference) {
  const Geodetic g = ecefToGeodetic(ecef_reference);
  return ecefToEnuRotation(g.lat_rad, g.lon_rad);
}

Eigen::Vector3d ecefToEnu(const Eigen::Vector3d& point, const Eigen::Vector3d& origin) {
  const Geodetic g = ecefToGeodetic(origin);
  return ecefToEnuRotation(g.lat_rad, g.lon_rad) * (point - origin);
}

double degrees(double rad) { return rad * 180.0 / std::numbers::pi; }
double radians(double deg) { return deg * std::numbers::pi / 180.0; }

}  // namespace fixlag
