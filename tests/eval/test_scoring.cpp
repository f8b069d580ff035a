// truthError() against closed forms: at a truth point on the equator and the
// prime meridian the ENU axes are the ECEF y, z and x axes; elsewhere they
// are the unit vectors of the geodetic latitude and longitude written out
// here from their definition (east = d/dlon, north = d/dlat, up = normal).
#include <gtest/gtest.h>

#include <cmath>

#include "fixlag/eval/scoring.hpp"

namespace fixlag::eval {
namespace {

constexpr double kA = 6378137.0;  // WGS-84 semi-major axis, m
constexpr double kPi = 3.14159265358979323846;

TEST(Scoring, OnTheEquatorAtThePrimeMeridianTheAxesAreYZX) {
  const Eigen::Vector3d truth(kA, 0, 0);
  // ECEF x is up, y east, z north there: (3, 4, 12) in ECEF is east 4, north 12, up 3.
  const TruthError e = truthError(truth + Eigen::Vector3d(3, 4, 12), truth);
  EXPECT_NEAR(e.enu.x(), 4.0, 1e-9);
  EXPECT_NEAR(e.enu.y(), 12.0, 1e-9);
  EXPECT_NEAR(e.enu.z(), 3.0, 1e-9);
  EXPECT_NEAR(e.horizontal_m, std::sqrt(160.0), 1e-9);
  EXPECT_NEAR(e.spatial_m, 13.0, 1e-9);
}

TEST(Scoring, AnOffsetAlongTheLocalAxesIsRecovered) {
  // A point near Berlin on the ellipsoid (h = 0): N(lat) (cos lat cos lon, cos lat sin lon, (1 - e2) sin lat).
  const double lat = 52.5 * kPi / 180, lon = 13.4 * kPi / 180;
  const double e2 = 6.69437999014e-3;
  const double n = kA / std::sqrt(1 - e2 * std::sin(lat) * std::sin(lat));
  const Eigen::Vector3d truth(n * std::cos(lat) * std::cos(lon), n * std::cos(lat) * std::sin(lon),
                              n * (1 - e2) * std::sin(lat));
  const Eigen::Vector3d east(-std::sin(lon), std::cos(lon), 0);
  const Eigen::Vector3d north(-std::sin(lat) * std::cos(lon), -std::sin(lat) * std::sin(lon), std::cos(lat));
  const Eigen::Vector3d up(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat));
  const double de = -7.5, dn = 2.25, du = 40.0;
  const TruthError e = truthError(truth + de * east + dn * north + du * up, truth);
  EXPECT_NEAR(e.enu.x(), de, 1e-6);
  EXPECT_NEAR(e.enu.y(), dn, 1e-6);
  EXPECT_NEAR(e.enu.z(), du, 1e-6);
  EXPECT_NEAR(e.horizontal_m, std::hypot(de, dn), 1e-6);
  EXPECT_NEAR(e.spatial_m, std::sqrt(de * de + dn * dn + du * du), 1e-6);
  // The 3D error is the length of the offset, whichever frame it is measured in.
  EXPECT_NEAR(e.spatial_m, (de * east + dn * north + du * up).norm(), 1e-6);
}

TEST(Scoring, TheFrameIsTheTruthsNotTheEstimates) {
  // Up at the truth: all vertical, no horizontal error, however far off.
  const Eigen::Vector3d truth(kA, 0, 0);
  const TruthError e = truthError(Eigen::Vector3d(kA + 5000.0, 0, 0), truth);
  EXPECT_NEAR(e.horizontal_m, 0.0, 1e-9);
  EXPECT_NEAR(e.spatial_m, 5000.0, 1e-9);
  const TruthError zero = truthError(truth, truth);
  EXPECT_EQ(zero.spatial_m, 0.0);
  EXPECT_EQ(zero.horizontal_m, 0.0);
}

}  // namespace
}  // namespace fixlag::eval
