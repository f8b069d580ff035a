// WGS-84 conversions against published station coordinates (the
// lat/lon/h given with the RINEX truth files: GEONET 0759, GPSTk ARL1,
// IGS ZIMM) and against values that follow from the ellipsoid's definition.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include "fixlag/common/geodesy.hpp"

namespace fixlag::io {
namespace {

struct Station {
  const char* name;
  Eigen::Vector3d ecef;
  double lat_deg, lon_deg, h_m;
};

const Station kStations[] = {
    {"GEONET 0759", {-3976219.1454, 3382371.6073, 3652511.1964}, 35.160866522, 139.613842697, 68.3892},
    {"ARL1", {-740289.9180, -5457071.7340, 3207245.5420}, 30.383663822, -97.725413460, 217.6452},
    {"ZIMM", {4331296.8452, 567556.1629, 4633134.1215}, 46.877099851, 7.465280865, 956.3454},
};

TEST(Geodesy, PublishedStationsToGeodetic) {
  for (const Station& s : kStations) {
    SCOPED_TRACE(s.name);
    const Geodetic g = ecefToGeodetic(s.ecef);
    // The published values have 9 decimals (1e-9 deg is about 0.1 mm) and h to 0.1 mm.
    EXPECT_NEAR(degrees(g.lat_rad), s.lat_deg, 2e-9);
    EXPECT_NEAR(degrees(g.lon_rad), s.lon_deg, 2e-9);
    EXPECT_NEAR(g.height_m, s.h_m, 1e-3);
  }
}

TEST(Geodesy, PublishedStationsToEcef) {
  for (const Station& s : kStations) {
    SCOPED_TRACE(s.name);
    const Eigen::Vector3d p = geodeticToEcef({radians(s.lat_deg), radians(s.lon_deg), s.h_m});
    EXPECT_LT((p - s.ecef).norm(), 1e-3);
  }
}

TEST(Geodesy, EllipsoidAxes) {
  // Equator at lon 0: (a, 0, 0). Pole: (0, 0, b), b = a (1 - f) = 6356752.314245 m.
  const Geodetic eq = ecefToGeodetic({6378137.0, 0, 0});
  EXPECT_NEAR(eq.lat_rad, 0.0, 1e-15);
  EXPECT_NEAR(eq.lon_rad, 0.0, 1e-15);
  EXPECT_NEAR(eq.height_m, 0.0, 1e-9);
  const Geodetic pole = ecefToGeodetic({0, 0, 6356752.314245 + 100.0});
  EXPECT_NEAR(degrees(pole.lat_rad), 90.0, 1e-12);
  EXPECT_NEAR(pole.height_m, 100.0, 1e-6);
  const Geodetic south = ecefToGeodetic({0, 0, -6356752.314245});
  EXPECT_NEAR(degrees(south.lat_rad), -90.0, 1e-12);
  EXPECT_NEAR(south.height_m, 0.0, 1e-6);
  const Eigen::Vector3d p = geodeticToEcef({radians(90.0), 0.0, 0.0});
  EXPECT_NEAR(p.z(), 6356752.314245, 1e-6);
  // Lon 90 on the equator, 1 km up.
  const Eigen::Vector3d q = geodeticToEcef({0.0, radians(90.0), 1000.0});
  EXPECT_NEAR(q.x(), 0.0, 1e-6);
  EXPECT_NEAR(q.y(), 6379137.0, 1e-6);
}

TEST(Geodesy, RoundTripOverTheGlobe) {
  for (double lat = -89.5; lat <= 89.5; lat += 11.9)
    for (double lon = -179.0; lon <= 180.0; lon += 37.3)
      for (double h : {-100.0, 0.0, 3000.0, 20200e3}) {
        const Geodetic g{radians(lat), radians(lon), h};
        const Geodetic back = ecefToGeodetic(geodeticToEcef(g));
        EXPECT_NEAR(back.lat_rad, g.lat_rad, 1e-12);
        EXPECT_NEAR(back.lon_rad, g.lon_rad, 1e-12);
        EXPECT_NEAR(back.height_m, h, 1e-5);
      }
}

TEST(Geodesy, EnuAxesAtKnownPoints) {
  // At (lat 0, lon 0): East = +Y, North = +Z, Up = +X.
  const Eigen::Vector3d o(6378137.0, 0, 0);
  EXPECT_TRUE(ecefToEnu(o + Eigen::Vector3d(0, 1, 0), o).isApprox(Eigen::Vector3d(1, 0, 0), 1e-9));
  EXPECT_TRUE(ecefToEnu(o + Eigen::Vector3d(0, 0, 1), o).isApprox(Eigen::Vector3d(0, 1, 0), 1e-9));
  EXPECT_TRUE(ecefToEnu(o + Eigen::Vector3d(1, 0, 0), o).isApprox(Eigen::Vector3d(0, 0, 1), 1e-9));
  // At (lat 0, lon 90): East = -X.
  const Eigen::Matrix3d r90 = ecefToEnuRotation(0.0, radians(90.0));
  EXPECT_TRUE((r90 * Eigen::Vector3d(-1, 0, 0)).isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
  // At the north pole, lon 0: East = +Y, North = -X, Up = +Z.
  const Eigen::Matrix3d rp = ecefToEnuRotation(radians(90.0), 0.0);
  EXPECT_TRUE((rp * Eigen::Vector3d(0, 1, 0)).isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
  EXPECT_TRUE((rp * Eigen::Vector3d(-1, 0, 0)).isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));
  EXPECT_TRUE((rp * Eigen::Vector3d(0, 0, 1)).isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  // A rotation: orthonormal.
  const Eigen::Matrix3d r = ecefToEnuRotation(radians(52.5), radians(13.4));
  EXPECT_TRUE((r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-14));
  EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
}

TEST(Geodesy, EnuOfAPointOneKilometreUpIsStraightUp) {
  const Geodetic base{radians(52.5096), radians(13.3761), 40.0};  // Potsdamer Platz
  Geodetic up = base;
  up.height_m += 1000.0;
  const Eigen::Vector3d enu = ecefToEnu(geodeticToEcef(up), geodeticToEcef(base));
  EXPECT_NEAR(enu.x(), 0.0, 1e-6);
  EXPECT_NEAR(enu.y(), 0.0, 1e-6);
  EXPECT_NEAR(enu.z(), 1000.0, 1e-6);
}

}  // namespace
}  // namespace fixlag::io
