// BeiDou's broadcast ionosphere (BDS-SIS-ICD-B1I 3.0, 5.2.4.7) against
// closed forms: the zenith day peak, the night floor times the ICD's slant
// factor, the pierce point's latitude from an independent ray-sphere
// intersection, the period's bounds and BDT's 14 s.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include <Eigen/Geometry>

#include "fixlag/common/constants.hpp"
#include "fixlag/gnss/atmosphere.hpp"
#include "fixlag/gnss/rinex_pseudoranges.hpp"
#include "fixlag/gnss/satellite_ephemerides.hpp"
#include "fixlag/io/rinex_nav.hpp"
#include "fixlag/io/rinex_obs.hpp"

namespace fixlag::gnss {
namespace {

constexpr double kR = 6378e3, kH = 375e3;
constexpr double kWeek = 2000 * 604800.0;  // a GPST week start

// GPST at which BDT's second of day is `bdt_of_day` (BDT = GPST - 14 s).
double gpstForBdtOfDay(double bdt_of_day) { return kWeek + 2 * 86400.0 + bdt_of_day + 14.0; }

// The ICD's slant factor, written from the geometry: the layer's zenith
// angle z' at the pierce point has sin z' = R / (R + h) · cos el.
double slant(double el) {
  const double sin_z = kR / (kR + kH) * std::cos(el);
  return 1.0 / std::cos(std::asin(sin_z));
}

TEST(BeidouIonosphere, ZenithAtFourteenHoursLocalIsNightFloorPlusAlpha0) {
  const std::array<double, 4> alpha{2.5e-8, 3e-8, -1e-7, 4e-7}, beta{80000, 0, 0, 0};
  const Geodetic equator{0.0, 0.0, 0.0};  // local time = BDT at longitude 0
  const LookAngles zenith{M_PI / 2, 0.0};
  EXPECT_NEAR(beidouKlobucharDelay(alpha, beta, equator, zenith, gpstForBdtOfDay(50400)),
              kSpeedOfLight * (5e-9 + alpha[0]), 1e-6);
  // At longitude 90° E the same BDT is 6 h later locally: 20:00 is outside the
  // day window (|t - 50400| = 21600 >= 80000 / 4), the floor is left.
  const Geodetic east{0.0, M_PI / 2, 0.0};
  EXPECT_NEAR(beidouKlobucharDelay(alpha, beta, east, zenith, gpstForBdtOfDay(50400)), kSpeedOfLight * 5e-9, 1e-6);
}

TEST(BeidouIonosphere, NightFloorTimesTheSlantFactor) {
  const std::array<double, 4> alpha{2.5e-8, 0, 0, 0}, beta{90000, 0, 0, 0};
  const Geodetic site{0.7, 0.2, 300.0};
  for (double el_deg : {5.0, 15.0, 30.0, 60.0}) {
    const LookAngles look{el_deg * M_PI / 180, 1.0};
    // 02:00 BDT at longitude ~11°: far from the day window for every pierce point.
    EXPECT_NEAR(beidouKlobucharDelay(alpha, beta, site, look, gpstForBdtOfDay(7200)),
                kSpeedOfLight * 5e-9 * slant(look.elevation), 1e-6)
        << el_deg;
  }
  EXPECT_EQ(beidouKlobucharDelay(alpha, beta, site, LookAngles{-0.01, 0}, gpstForBdtOfDay(50400)), 0.0);
}

TEST(BeidouIonosphere, AmplitudeTakesThePiercePointsGeographicLatitude) {
  // Only alpha1: the day peak is alpha1 · |phi_M| / pi. Looking due north
  // the pierce point stays on the receiver's meridian (local time fixed).
  const std::array<double, 4> alpha{0, 1e-7, 0, 0}, beta{100000, 0, 0, 0};
  for (double lat_deg : {-35.0, 10.0, 48.0}) {
    for (double el_deg : {10.0, 40.0, 75.0}) {
      const Geodetic site{lat_deg * M_PI / 180, 0.0, 0.0};
      const double el = el_deg * M_PI / 180;
      // The ray from (R, 0) in the meridian plane (x up, y north) at
      // elevation el meets the sphere of radius R + h at distance s.
      const double b = kR * std::sin(el);
      const double s = -b + std::sqrt(b * b + (kR + kH) * (kR + kH) - kR * kR);
      const double up = kR + s * std::sin(el), north = s * std::cos(el);
      const double phi_m = site.lat_rad + std::atan2(north, up);
      const double expected = kSpeedOfLight * (5e-9 + 1e-7 * std::abs(phi_m) / M_PI) * slant(el);
      EXPECT_NEAR(beidouKlobucharDelay(alpha, beta, site, LookAngles{el, 0.0}, gpstForBdtOfDay(50400)), expected,
                  1e-6)
          << lat_deg << " " << el_deg;
    }
  }
}

TEST(BeidouIonosphere, PeriodIsHeldTo72000And172800Seconds) {
  const std::array<double, 4> alpha{1e-7, 0, 0, 0};
  const Geodetic equator{0.0, 0.0, 0.0};
  const LookAngles zenith{M_PI / 2, 0.0};
  // 172 800 s at most: 6 h after the peak is an eighth of the period, cos(pi/4).
  EXPECT_NEAR(beidouKlobucharDelay(alpha, {1e6, 0, 0, 0}, equator, zenith, gpstForBdtOfDay(50400 + 21600)),
              kSpeedOfLight * (5e-9 + 1e-7 * std::cos(M_PI / 4)), 1e-6);
  // 72 000 s at least: 6 h is past a quarter period (18 000 s), the floor.
  EXPECT_NEAR(beidouKlobucharDelay(alpha, {1000, 0, 0, 0}, equator, zenith, gpstForBdtOfDay(50400 + 21600)),
              kSpeedOfLight * 5e-9, 1e-6);
  // 5 h with the lower bound: cos(2 pi 18000/72000 - ...) just inside: 4.9 h.
  const double dt = 4.9 * 3600;
  EXPECT_NEAR(beidouKlobucharDelay(alpha, {1000, 0, 0, 0}, equator, zenith, gpstForBdtOfDay(50400 + dt)),
              kSpeedOfLight * (5e-9 + 1e-7 * std::cos(2 * M_PI * dt / 72000)), 1e-6);
  // A negative amplitude polynomial is held at 0.
  EXPECT_NEAR(beidouKlobucharDelay({-1e-7, 0, 0, 0}, {90000, 0, 0, 0}, equator, zenith, gpstForBdtOfDay(50400)),
              kSpeedOfLight * 5e-9, 1e-6);
}

TEST(BeidouIonosphere, LocalTimeIsBdtNotGpst) {
  // 7 s in GPST past the day window's end (50400 + 18000) is 7 s before it in
  // BDT: the day term is still there, cos(2 pi 17993 / 72000) > 0.
  const std::array<double, 4> alpha{1e-6, 0, 0, 0}, beta{72000, 0, 0, 0};
  const Geodetic equator{0.0, 0.0, 0.0};
  const LookAngles zenith{M_PI / 2, 0.0};
  const double gpst = kWeek + 2 * 86400.0 + 50400 + 18000 + 7;
  const double expected = kSpeedOfLight * (5e-9 + 1e-6 * std::cos(2 * M_PI * 17993 / 72000));
  EXPECT_NEAR(beidouKlobucharDelay(alpha, beta, equator, zenith, gpst), expected, 1e-6);
  EXPECT_GT(expected - kSpeedOfLight * 5e-9, 0.1);
}

// Converts one C12 range observed at `hours` GPST on 2016-06-06 from `rx`
// with each set of records; checks that the difference of the two
// conversions is the difference of the two models at the range's look
// angles and returns it (NaN on a failed check).
double convertedDifference(const BroadcastEphemerides& plain, const BroadcastEphemerides& with_bds,
                           const io::IonosphereCoefficients& gps, const Eigen::Vector3d& rx, double range_m,
                           double hours) {
  const int hour = static_cast<int>(hours), minute = static_cast<int>(std::lround((hours - hour) * 60));
  const GpsSeconds t_gpst = 1900 * 604800.0 + 86400.0 + hours * 3600;
  char first_obs[64], epoch_line[64];
  std::snprintf(first_obs, sizeof first_obs, "  2016     6     6%6d%6d    0.0000000     GPS", hour, minute);
  std::snprintf(epoch_line, sizeof epoch_line, "> 2016 06 06 %02d %02d  0.0000000  0  1\n", hour, minute);
  char approx[128];
  std::snprintf(approx, sizeof approx, "%14.4f%14.4f%14.4f", rx.x(), rx.y(), rx.z());
  char range[64];
  std::snprintf(range, sizeof range, "%14.3f", range_m);
  const auto line = [](const char* content, const char* label) {
    char text[96];
    std::snprintf(text, sizeof text, "%-60.60s%s\n", content, label);
    return std::string(text);
  };
  std::ostringstream obs;
  obs << line("     3.03           OBSERVATION DATA    M", "RINEX VERSION / TYPE") << line(approx, "APPROX POSITION XYZ")
      << line("C    1 C2I", "SYS / # / OBS TYPES")
      << line(first_obs, "TIME OF FIRST OBS") << line("", "END OF HEADER")
      << epoch_line << "C12" << range << "\n";
  PseudorangeModelOptions options;
  options.systems.assign(1, 'C');  // (assigning a literal trips GCC 12's -Wrestrict false positive here)
  options.troposphere = false;
  options.group_delay = false;
  double converted[2] = {0, 0};
  Eigen::Vector3d satellite;
  for (int k = 0; k < 2; ++k) {
    std::istringstream in(obs.str());
    io::RinexObsReader reader(in, "bds_test.rnx");
    EXPECT_TRUE(reader.ok()) << reader.status().message();
    if (!reader.ok()) return NAN;
    RinexPseudoranges converter(k == 0 ? plain : with_bds, reader.header(), options, &gps,
                                k == 0 ? &plain : &with_bds);
    io::ObservationEpoch epoch;
    if (reader.next(epoch) != io::ReadStatus::kOk) return NAN;
    const Epoch e = converter.convert(epoch);
    EXPECT_EQ(e.pseudoranges.size(), 1u);
    if (e.pseudoranges.size() != 1) return NAN;
    converted[k] = e.pseudoranges[0].pseudorange;
    satellite = Eigen::Vector3d(e.pseudoranges[0].satellite[0], e.pseudoranges[0].satellite[1],
                                e.pseudoranges[0].satellite[2]);
  }
  const LookAngles look = lookAngles(rx, satellite);
  EXPECT_GT(look.elevation, 30.0 * M_PI / 180);
  const Geodetic geo = ecefToGeodetic(rx);
  const double b1i = (1575.42 / 1561.098) * (1575.42 / 1561.098);
  const io::IonosphereCoefficients& bds = *with_bds.ionosphere("BDS");
  const double gps_model = klobucharDelay(gps.alpha, gps.beta, geo, look, t_gpst) * b1i;
  const double bds_model = beidouKlobucharDelay(bds.alpha, bds.beta, geo, look, t_gpst);
  EXPECT_NEAR(converted[0] - converted[1], bds_model - gps_model, 2e-3) << hours << " h";
  return converted[0] - converted[1];
}

// The converter takes BeiDou's own model for BeiDou ranges when the
// navigation file carries BDSA/BDSB, GPS's scaled to B1I otherwise: one
// C12 range (the excerpt's BeiDou record) seen from a receiver 20° off its
// sub-satellite point, converted with and without the BDS coefficients,
// differs by exactly the two models' difference at its look angles.
TEST(BeidouIonosphere, ConverterUsesTheBdsCoefficientsForBeidouRanges) {
  Result<io::NavFile> nav = io::loadRinexNav(std::string(FIXLAG_TEST_DATA_DIR) + "/rinex/brdc_mixed_excerpt.rnx");
  ASSERT_TRUE(nav.ok()) << nav.status().message();
  ASSERT_FALSE(nav->beidou.empty());
  ASSERT_EQ(nav->ionosphere.count("BDS"), 0u);
  io::IonosphereCoefficients gps{{1.1e-8, 1.5e-8, -6e-8, -6e-8}, {9.0e4, 1.6e4, -2e5, -1.3e5}, true, true};
  // A period of 172 800 s keeps the day term on at every local time but 00-02 h.
  io::IonosphereCoefficients bds{{5e-8, 0, 0, 0}, {172800, 0, 0, 0}, true, true};
  BroadcastEphemerides plain, with_bds;
  plain.add(*nav);
  nav->ionosphere["BDS"] = bds;
  with_bds.add(*nav);

  // Receivers 20° off C12's sub-satellite point in four directions, at three
  // times within the record's 6 h: every one must match the models'
  // difference; some see the day side, where the two models part.
  double largest = 0;
  int checked = 0;
  for (const double hours : {9.5, 12.0, 14.5}) {
    for (int direction = 0; direction < 4; ++direction) {
      const GpsSeconds t = 1900 * 604800.0 + 86400.0 + hours * 3600;  // 2016-06-06, GPST
      const auto sat = plain.state('C', 12, t);
      ASSERT_TRUE(sat.has_value());
      const Eigen::Vector3d up = sat->position.normalized();
      const Eigen::Vector3d east = up.cross(Eigen::Vector3d::UnitZ()).normalized().eval() * -1.0;
      const Eigen::Vector3d north = up.cross(east);
      const Eigen::Vector3d side = direction == 0 ? east : direction == 1 ? -east : direction == 2 ? north : -north;
      const double off = 20.0 * M_PI / 180;
      const Eigen::Vector3d rx = 6371e3 * (std::cos(off) * up + std::sin(off) * side);
      const double diff = convertedDifference(plain, with_bds, gps, rx, (sat->position - rx).norm(), hours);
      ASSERT_TRUE(std::isfinite(diff));
      ++checked;
      largest = std::max(largest, std::abs(diff));
    }
  }
  EXPECT_EQ(checked, 12);
  EXPECT_GT(largest, 1.0);  // the two models tell apart on the day side
}

}  // namespace
}  // namespace fixlag::gnss
