#include "fixlag/factors/local_frame.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

namespace fixlag {
namespace {

const double kDeg = M_PI / 180.0;

TEST(LocalFrame, KnownPoints) {
  // On the equator at the prime meridian: x = a.
  const GeodeticPosition g0 = ecefToGeodetic({kWgs84SemiMajorAxis, 0, 0});
  EXPECT_NEAR(g0.latitude, 0.0, 1e-14);
  EXPECT_NEAR(g0.longitude, 0.0, 1e-14);
  EXPECT_NEAR(g0.height, 0.0, 1e-6);
  // North pole: z = b = a (1 - f).
  const GeodeticPosition gp = ecefToGeodetic({0, 0, kWgs84SemiMajorAxis * (1 - kWgs84Flattening) + 10});
  EXPECT_NEAR(gp.latitude, M_PI / 2, 1e-12);
  EXPECT_NEAR(gp.height, 10.0, 1e-6);
}

TEST(LocalFrame, RoundTripNearBerlin) {
  for (double h : {-50.0, 40.0, 2000.0}) {
    const GeodeticPosition g{52.5096 * kDeg, 13.3762 * kDeg, h};
    const Eigen::Vector3d x = geodeticToEcef(g);
    const GeodeticPosition back = ecefToGeodetic(x);
    EXPECT_NEAR(back.latitude, g.latitude, 1e-12);
    EXPECT_NEAR(back.longitude, g.longitude, 1e-12);
    EXPECT_NEAR(back.height, h, 1e-6);
  }
}

TEST(LocalFrame, EnuAxes) {
  const GeodeticPosition g{52.5 * kDeg, 13.4 * kDeg, 40.0};
  const Eigen::Matrix3d R = ecefToEnuRotation(geodeticToEcef(g));
  EXPECT_LE((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Up is the direction in which height grows; North the one in which latitude grows.
  const Eigen::Vector3d x = geodeticToEcef(g);
  const Eigen::Vector3d up = geodeticToEcef({g.latitude, g.longitude, g.height + 1.0}) - x;
  const Eigen::Vector3d north = geodeticToEcef({g.latitude + 1e-7, g.longitude, g.height}) - x;
  const Eigen::Vector3d east = geodeticToEcef({g.latitude, g.longitude + 1e-7, g.height}) - x;
  EXPECT_NEAR((R * up.normalized() - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((R * north.normalized() - Eigen::Vector3d(0, 1, 0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((R * east.normalized() - Eigen::Vector3d(1, 0, 0)).norm(), 0.0, 1e-6);
}

}  // namespace
}  // namespace fixlag
