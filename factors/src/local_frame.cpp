#include "fixlag/factors/local_frame.hpp"

#include <cmath>

namespace fixlag {

namespace {
constexpr double kE2 = kWgs84Flattening * (2.0 - kWgs84Flattening);  // first eccentricity²
}

GeodeticPosition ecefToGeodetic(const Eigen::Vector3d& ecef) {
  const double x = ecef.x(), y = ecef.y(), z = ecef.z();
  const double rho = std::hypot(x, y);
  GeodeticPosition g;
  g.longitude = std::atan2(y, x);
  // Fixed-point iteration on latitude in the form lat = atan2(z + e² N sin lat, ρ),
  // well behaved at the poles; converges to ~1e-15 rad in a handful of steps.
  double lat = std::atan2(z, rho * (1.0 - kE2));
  for (int i = 0; i < 10; ++i) {
    const double s = std::sin(lat);
    const double N = kWgs84SemiMajorAxis / std::sqrt(1.0 - kE2 * s * s);
    const double next = std::atan2(z + kE2 * N * s, rho);
    const bool done = std::abs(next - lat) < 1e-15;
    lat = next;
    if (done) break;
  }
  const double s = std::sin(lat), c = std::cos(lat);
  g.latitude = lat;
  g.height = rho * c + z * s - kWgs84SemiMajorAxis * std::sqrt(1.0 - kE2 * s * s);
  return g;
}

Eigen::Vector3d geodeticToEcef(const GeodeticPosition& g) {
  const double s = std::sin(g.latitude), c = std::cos(g.latitude);
  const double N = kWgs84SemiMajorAxis / std::sqrt(1.0 - kE2 * s * s);
  return {(N + g.height) * c * std::cos(g.longitude), (N + g.height) * c * std::sin(g.longitude),
          (N * (1.0 - kE2) + g.height) * s};
}

Eigen::Matrix3d ecefToEnuRotation(double latitude, double longitude) {
  const double sl = std::sin(latitude), cl = std::cos(latitude);
  const double so = std::sin(longitude), co = std::cos(longitude);
  Eigen::Matrix3d R;
  R << -so, co, 0.0,             // East
      -sl * co, -sl * so, cl,    // North
      cl * co, cl * so, sl;      // Up
  return R;
}

Eigen::Matrix3d ecefToEnuRotation(const Eigen::Vector3d& ecef_reference) {
  const GeodeticPosition g = ecefToGeodetic(ecef_reference);
  return ecefToEnuRotation(g.latitude, g.longitude);
}

}  // namespace fixlag
