#include "fixlag/factors/gravitation.hpp"

#include <cmath>

#include "fixlag/common/geodesy.hpp"

namespace fixlag {

Eigen::Vector3d gravitationEcef(const Eigen::Vector3d& p) {
  const double r2 = p.squaredNorm();
  const double r = std::sqrt(r2);
  const double k = -kEarthGravitationalConstant / (r2 * r);
  const double a_r2 = kWgs84SemiMajorAxis * kWgs84SemiMajorAxis / r2;
  const double z2_r2 = p.z() * p.z() / r2;
  const double c = 1.5 * kEarthJ2 * a_r2;
  const double horizontal = 1.0 + c * (1.0 - 5.0 * z2_r2);
  const double vertical = 1.0 + c * (3.0 - 5.0 * z2_r2);
  return k * Eigen::Vector3d(p.x() * horizontal, p.y() * horizontal, p.z() * vertical);
}

}  // namespace fixlag
