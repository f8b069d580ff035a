#include "fixlag/factors/pseudorange_model.hpp"

#include <cmath>
#include <limits>

#include "fixlag/common/constants.hpp"

namespace fixlag {

double sagnacRange(const Eigen::Vector3d& satellite, const Eigen::Vector3d& receiver,
                   Eigen::Vector3d* d_dp) {
  const Eigen::Vector3d los = receiver - satellite;
  const double range = los.norm();
  if (!(range > 0)) return std::numeric_limits<double>::quiet_NaN();
  constexpr double k = kEarthRotationRate / kSpeedOfLight;
  const double sagnac = k * (satellite.x() * receiver.y() - satellite.y() * receiver.x());
  if (d_dp) *d_dp = los / range + Eigen::Vector3d(-k * satellite.y(), k * satellite.x(), 0.0);
  return range + sagnac;
}

double predictPseudorange(const Eigen::Vector3d& satellite, const Eigen::Vector3d& receiver,
                          double clock, double isb) {
  return sagnacRange(satellite, receiver) + clock + isb;
}

}  // namespace fixlag
