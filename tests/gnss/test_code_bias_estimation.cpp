// P1-C1 satellite biases from a receiver's own C1, P2 and carriers
// (P1C1BiasEstimator): recovered from ranges drawn with known biases, a
// known ionosphere and code noise; and, on ARL1 (a receiver that tracks C1
// and P1), the estimate from C1 minus the one from P1 equals the receiver's
// own mean C1 − P1 per satellite.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include "fixlag/common/constants.hpp"
#include "fixlag/common/geodesy.hpp"
#include "fixlag/gnss/atmosphere.hpp"
#include "fixlag/gnss/code_bias_estimation.hpp"
#include "fixlag/gnss/gnss_time.hpp"
#include "fixlag/gnss/rinex_epoch_source.hpp"
#include "fixlag/gnss/single_epoch_fix.hpp"
#include "fixlag/io/rinex_nav.hpp"

namespace fixlag::gnss {
namespace {

constexpr double kF1 = 1575.42e6, kF2 = 1227.60e6;
constexpr double kGamma = (kF1 / kF2) * (kF1 / kF2);

// Satellites on circular 55° orbits (an Earth-fixed geometry is enough for
// elevations and pierce points), each with its own TGD.
class CircularOrbits : public SatelliteEphemerides {
 public:
  std::optional<SatelliteState> state(char system, int prn, GpsSeconds t) const override {
    if (system != 'G' || prn < 1 || prn > 24) return std::nullopt;
    const double node = (prn % 6) * M_PI / 3, phase = prn * 1.91 + t * 2 * M_PI / 43080.0, inc = 55 * M_PI / 180;
    const double r = 26560e3;
    const Eigen::Vector3d in_plane(r * std::cos(phase), r * std::sin(phase), 0);
    SatelliteState s;
    s.position = Eigen::Vector3d(in_plane.x() * std::cos(node) - in_plane.y() * std::cos(inc) * std::sin(node),
                                 in_plane.x() * std::sin(node) + in_plane.y() * std::cos(inc) * std::cos(node),
                                 in_plane.y() * std::sin(inc));
    s.group_delay = tgd(prn);
    return s;
  }
  static double tgd(int prn) { return (prn % 5 - 2) * 1.7e-9; }
};

io::ObservationHeader rinex2Header() {
  io::ObservationHeader h;
  h.version = 2.11;
  h.observation_types['*'] = {"C1", "P2", "L1", "L2"};
  return h;
}

// RINEX 3 spells the same observations C1C C2W L1C L2W, per system.
io::ObservationHeader rinex3Header() {
  io::ObservationHeader h;
  h.version = 3.04;
  h.system = 'M';
  h.observation_types['G'] = {"C1C", "C2W", "L1C", "L2W"};
  return h;
}

io::ObservationEpoch epochAt(double seconds_of_day) {
  io::ObservationEpoch e;
  const int s = static_cast<int>(seconds_of_day);
  e.time = io::CivilTime{2020, 3, 1, s / 3600, (s / 60) % 60, seconds_of_day - 60.0 * (s / 60)};
  return e;
}

class CodeBiasEstimationBothVersions : public ::testing::TestWithParam<int> {};

TEST_P(CodeBiasEstimationBothVersions, RecoversKnownBiasesUnderAKnownIonosphere) {
  const CircularOrbits orbits;
  const io::ObservationHeader header = GetParam() == 2 ? rinex2Header() : rinex3Header();
  const Eigen::Vector3d receiver = geodeticToEcef(Geodetic{35.0 * M_PI / 180, 139.6 * M_PI / 180, 50});
  const Geodetic geo = ecefToGeodetic(receiver);
  std::mt19937 rng(17);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::uniform_real_distribution<double> bias_draw(-0.8, 0.8), ambiguity(-1e4, 1e4);
  std::map<int, double> bias, n1, n2;  // C1 − P1, m; carrier constants, cycles
  for (int prn = 1; prn <= 24; ++prn) bias[prn] = bias_draw(rng), n1[prn] = ambiguity(rng), n2[prn] = ambiguity(rng);
  const double lambda1 = kSpeedOfLight / kF1, lambda2 = kSpeedOfLight / kF2;
  CodeBiasEstimationOptions options;
  options.vtec_node_spacing_s = 1800;  // the sine below departs from its chords by < 5 cm at this spacing
  P1C1BiasEstimator estimator(orbits, orbits, header, receiver, options);
  std::map<int, int> seen;
  for (double sod = 0; sod < 4 * 3600; sod += 30) {
    io::ObservationEpoch e = epochAt(sod);
    const GpsSeconds t = toGpst(e.time, io::TimeSystem::kGps);
    for (int prn = 1; prn <= 24; ++prn) {
      const auto s = orbits.state('G', prn, t);
      const LookAngles look = lookAngles(receiver, s->position);
      if (look.elevation < 5 * M_PI / 180) continue;
      // The ionosphere: a thin shell at 350 km whose vertical delay rises and
      // falls over the hours (a sine, not the estimator's piecewise line) with
      // a north gradient.
      const double shell = 6371e3 + 350e3;
      const double zenith = std::asin(6371e3 / shell * std::cos(look.elevation));
      const double psi = M_PI / 2 - look.elevation - zenith;
      const double lat = std::asin(std::sin(geo.lat_rad) * std::cos(psi) +
                                   std::cos(geo.lat_rad) * std::sin(psi) * std::cos(look.azimuth));
      const double vertical = 3.0 + 2.0 * std::sin(sod / 14400.0 * M_PI) + 4.0 * (lat - geo.lat_rad);
      const double iono = vertical / std::cos(zenith);
      const double geometry = (s->position - receiver).norm() + 1234.5;  // clocks cancel in the combinations
      const double p1 = geometry + iono;
      const double p2 = geometry + kGamma * iono + kSpeedOfLight * (kGamma - 1) * CircularOrbits::tgd(prn);
      io::SatelliteObservations sat;
      sat.system = 'G';
      sat.prn = prn;
      sat.values = {{p1 + bias[prn] + noise(rng), true}, {p2 + noise(rng), true},
                    {(geometry - iono) / lambda1 + n1[prn], true}, {(geometry - kGamma * iono) / lambda2 + n2[prn], true}};
      e.satellites.push_back(sat);
      ++seen[prn];
    }
    estimator.add(e);
  }
  const Result<CodeBiasEstimate> est = estimator.estimate();
  ASSERT_TRUE(est.ok()) << est.status().message();
  EXPECT_EQ(est->biases.kind, "P1-C1");
  ASSERT_GE(est->biases.satellites.size(), 8u);
  double mean_true = 0;
  for (const auto& b : est->biases.satellites) mean_true += bias[b.prn];
  mean_true /= static_cast<double>(est->biases.satellites.size());
  double worst = 0;
  for (const auto& b : est->biases.satellites) {
    const double c1_minus_p1 = -b.value_ns * 1e-9 * kSpeedOfLight;
    worst = std::max(worst, std::abs(c1_minus_p1 - (bias[b.prn] - mean_true)));
  }
  // Code noise 0.42 m on C1 − P2 over arcs of 100+ epochs: a few cm; the
  // ionosphere's departure from the piecewise line adds about as much.
  EXPECT_LT(worst, 0.12) << "fit RMS " << est->fit_rms_m;
  std::printf("RINEX %d: %zu satellites, worst bias error %.3f m, fit RMS %.3f m\n", GetParam(), est->biases.satellites.size(), worst, est->fit_rms_m);
  EXPECT_LT(est->fit_rms_m, 0.05);  // the levelled carrier has no code noise left

}

INSTANTIATE_TEST_SUITE_P(Rinex, CodeBiasEstimationBothVersions, ::testing::Values(2, 3));

TEST(CodeBiasEstimation, TooFewSatellitesIsAClearError) {
  const CircularOrbits orbits;
  const io::ObservationHeader header = rinex2Header();
  const Eigen::Vector3d receiver = geodeticToEcef(Geodetic{35.0 * M_PI / 180, 139.6 * M_PI / 180, 50});
  P1C1BiasEstimator estimator(orbits, orbits, header, receiver);
  io::ObservationEpoch e = epochAt(0);
  io::SatelliteObservations sat;
  sat.prn = 3;
  sat.values = {{2.2e7, true}, {2.2e7, true}, {0, false}, {0, false}};  // no carriers
  e.satellites.push_back(sat);
  estimator.add(e);
  const Result<CodeBiasEstimate> est = estimator.estimate();
  ASSERT_FALSE(est.ok());
  EXPECT_NE(est.status().message().find("fewer than two GPS satellites"), std::string::npos);
  CodeBiasEstimationOptions bad;
  bad.min_arc_ranges = 1;
  EXPECT_FALSE(bad.validate().ok());
}

const std::string kArl1 = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/gpstk_arl1_20150719/";

std::map<int, double> arl1Estimate(const std::vector<std::string>& ca_codes, std::map<int, double>* c1_minus_p1) {
  const auto nav = io::loadRinexNav(kArl1 + "arlm2000.15n");
  EXPECT_TRUE(nav.ok());
  BroadcastEphemerides eph;
  eph.add(*nav);
  io::RinexObsReader reader(kArl1 + "arlm200b.15o");
  EXPECT_TRUE(reader.ok());
  const auto& h = reader.header();
  CodeBiasEstimationOptions options;
  options.ca_codes = ca_codes;
  P1C1BiasEstimator estimator(eph, eph, h, Eigen::Vector3d(h.approx_position[0], h.approx_position[1], h.approx_position[2]),
                              options);
  std::map<int, std::pair<double, int>> sums;
  io::ObservationEpoch e;
  while (reader.next(e) == io::ReadStatus::kOk) {
    estimator.add(e);
    const int c1 = h.typeIndex('G', "C1"), p1 = h.typeIndex('G', "P1");
    for (const auto& s : e.satellites)
      if (s.values[c1].present && s.values[p1].present) {
        sums[s.prn].first += s.values[c1].value - s.values[p1].value;
        ++sums[s.prn].second;
      }
  }
  const Result<CodeBiasEstimate> est = estimator.estimate();
  EXPECT_TRUE(est.ok()) << est.status().message();
  std::map<int, double> out;
  if (!est.ok()) return out;
  for (const auto& b : est->biases.satellites) out[b.prn] = -b.value_ns * 1e-9 * kSpeedOfLight;
  if (c1_minus_p1)
    for (const auto& [prn, s] : sums) (*c1_minus_p1)[prn] = s.first / s.second;
  return out;
}

TEST(CodeBiasEstimation, Arl1EstimateFromC1MinusFromP1IsTheReceiversC1MinusP1) {
  if (!std::filesystem::exists(kArl1 + "arlm200b.15o")) GTEST_SKIP() << kArl1 << " is absent";
  std::map<int, double> measured;
  const auto from_c1 = arl1Estimate({"C1"}, &measured);
  const auto from_p1 = arl1Estimate({"P1"}, nullptr);
  ASSERT_GE(from_c1.size(), 8u);
  ASSERT_EQ(from_c1.size(), from_p1.size());
  double mean = 0;
  for (const auto& [prn, v] : from_c1) mean += measured.at(prn);
  mean /= static_cast<double>(from_c1.size());
  double worst = 0, spread = 0;
  for (const auto& [prn, v] : from_c1) {
    const double expected = measured.at(prn) - mean;
    worst = std::max(worst, std::abs((v - from_p1.at(prn)) - expected));
    spread = std::max(spread, std::abs(expected));
  }
  std::printf("ARL1: C1-P1 spread %.2f m, estimate(C1) - estimate(P1) off by at most %.3f m\n", spread, worst);
  EXPECT_GT(spread, 0.3);   // the satellites' C1 − P1 differ by more than the check's tolerance
  EXPECT_LT(worst, 0.35);   // one hour of arcs: the two estimates share the ionosphere model's error
}

const std::string kGeonet = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/geonet_0759_3040_20050402/";

// Median up error of the single-epoch fixes of GEONET 0759's
// ionosphere-free ranges, with or without the estimated P1-C1 biases.
double geonetMedianUp(bool estimate) {
  RinexInput in;
  in.obs = kGeonet + "07590920.05o";
  in.nav = {kGeonet + "07590920.05n"};
  in.model.ionosphere_free = true;
  in.model.systems = "G";
  in.model.elevation_mask_deg = 10;
  in.estimate_p1_c1 = estimate;
  auto source = RinexEpochSource::open(in);
  EXPECT_TRUE(source.ok()) << source.status().message();
  if (!source.ok()) return NAN;
  const Eigen::Vector3d truth(-3976219.1454, 3382371.6073, 3652511.1964);
  const Eigen::Matrix3d enu = ecefToEnuRotation(truth);
  std::vector<double> up;
  Epoch epoch;
  while ((*source)->next(epoch) == io::ReadStatus::kOk) {
    SingleEpochFixOptions o = robustSingleEpochFixOptions();
    o.initial_position = truth;
    const SingleEpochFix fix = solveSingleEpochFix(epoch.pseudoranges, o);
    if (fix.ok()) up.push_back((enu * (fix.position - truth)).z());
  }
  EXPECT_GT(up.size(), 100u);
  std::nth_element(up.begin(), up.begin() + up.size() / 2, up.end());
  return up[up.size() / 2];
}

TEST(CodeBiasEstimation, GeonetIonosphereFreeHeightBiasShrinksWithEstimatedBiases) {
  if (!std::filesystem::exists(kGeonet + "07590920.05o")) GTEST_SKIP() << kGeonet << " is absent";
  const double without = geonetMedianUp(false), with = geonetMedianUp(true);
  std::printf("GEONET 0759 IF, median up: %.2f m without, %.2f m with estimated P1-C1\n", without, with);
  EXPECT_GT(without, 3.5);  // docs/gnss_frontend.md: the C1/P2 combination sits 4.2 m up
  EXPECT_LT(std::abs(with), 2.0) << "without " << without;
}

}  // namespace
}  // namespace fixlag::gnss
