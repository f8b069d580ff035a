#include "fixlag/common/geodesy.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

namespace fixlag {
namespace {

const double kDeg = M_PI / 180.0;

TEST(LocalFrame, KnownPoints) {
  // On the equator at the prime meridian: x = a.
  const Geodetic g0 = ecefToGeodetic({kWgs84SemiMajorAxis, 0, 0});
  EXPECT_NEAR(g0.lat_rad, 0.0, 1e-14);
  EXPECT_NEAR(g0.lon_rad, 0.0, 1e-14);
  EXPECT_NEAR(g0.height_m, 0.0, 1e-6);
  // North pole: z = b = a (1 - f).
  const Geodetic gp = ecefToGeodetic({0, 0, kWgs84SemiMajorAxis * (1 - kWgs84Flattening) + 10});
  EXPECT_NEAR(gp.lat_rad, M_PI / 2, 1e-12);
  EXPECT_NEAR(gp.height_m, 10.0, 1e-6);
}

TEST(LocalFrame, RoundTripNearBerlin) {
  for (double h : {-50.0, 40.0, 2000.0}) {
    const Geodetic g{52.5096 * kDeg, 13.3762 * kDeg, h};
    const Eigen::Vector3d x = geodeticToEcef(g);
    const Geodetic back = ecefToGeodetic(x);
    EXPECT_NEAR(back.lat_rad, g.lat_rad, 1e-12);
    EXPECT_NEAR(back.lon_rad, g.lon_rad, 1e-12);
    EXPECT_NEAR(back.height_m, h, 1e-6);
  }
}

TEST(LocalFrame, EnuAxes) {
  const Geodetic g{52.5 * kDeg, 13.4 * kDeg, 40.0};
  const Eigen::Matrix3d R = ecefToEnuRotation(geodeticToEcef(g));
  EXPECT_LE((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Up is the direction in which height grows; North the one in which latitude grows.
  const Eigen::Vector3d x = geodeticToEcef(g);
  const Eigen::Vector3d up = geodeticToEcef({g.lat_rad, g.lon_rad, g.height_m + 1.0}) - x;
  const Eigen::Vector3d north = geodeticToEcef({g.lat_rad + 1e-7, g.lon_rad, g.height_m}) - x;
  const Eigen::Vector3d east = geodeticToEcef({g.lat_rad, g.lon_rad + 1e-7, g.height_m}) - x;
  EXPECT_NEAR((R * up.normalized() - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((R * north.normalized() - Eigen::Vector3d(0, 1, 0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((R * east.normalized() - Eigen::Vector3d(1, 0, 0)).norm(), 0.0, 1e-6);
}

}  // namespace
}  // namespace fixlag
