// Satellite states checked against independent computations: broadcast GPS
// orbits and clocks against the precise SP3 orbits and clocks of the same
// day (ARL1, 2015-07-19), SP3 interpolation against the samples it leaves
// out, GLONASS integration against the next broadcast record and against
// itself at a finer step, time scales against their definitions, the light
// time against its own equation.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "fixlag/common/constants.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/gnss/atmosphere.hpp"
#include "fixlag/gnss/signal_transmission.hpp"

namespace fixlag::gnss {
namespace {

const std::string kArl1 = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/gpstk_arl1_20150719/";

TEST(GnssTime, ScalesFollowTheirDefinitions) {
  // 2016-06-06 11:10:41.7 GPST is week 1900, 126641.7 s (the smartLoc README).
  const GpsSeconds t = toGpst(io::CivilTime{2016, 6, 6, 11, 10, 41.7}, io::TimeSystem::kGps);
  EXPECT_EQ(gpsWeek(t), 1900);
  EXPECT_NEAR(secondsOfWeek(t), 126641.7, 1e-6);
  // UTC then was GPST - 17 s; GLONASS time UTC + 3 h; BDT GPST - 14 s.
  EXPECT_NEAR(toGpst(io::CivilTime{2016, 6, 6, 11, 10, 24.7}, io::TimeSystem::kUtc), t, 1e-6);
  EXPECT_NEAR(toGpst(io::CivilTime{2016, 6, 6, 14, 10, 24.7}, io::TimeSystem::kGlonass), t, 1e-6);
  EXPECT_NEAR(toGpst(io::CivilTime{2016, 6, 6, 11, 10, 27.7}, io::TimeSystem::kBeidou), t, 1e-6);
  // Each scale's round trip gives back the civil time's seconds.
  const io::CivilTime day{2016, 6, 6, 0, 0, 0};
  for (auto s : {io::TimeSystem::kUtc, io::TimeSystem::kGlonass, io::TimeSystem::kBeidou, io::TimeSystem::kGalileo,
                 io::TimeSystem::kTai})
    EXPECT_NEAR(fromGpst(toGpst(day, s), s), io::secondsSinceGpsEpoch(day), 1e-6) << io::timeSystemName(s);
  // Leap seconds: 16 before 2015-07-01, 17 after, 18 from 2017.
  EXPECT_EQ(gpsMinusUtc(io::secondsSinceGpsEpoch({2015, 6, 30, 23, 59, 59})), 16);
  EXPECT_EQ(gpsMinusUtc(io::secondsSinceGpsEpoch({2015, 7, 1, 0, 0, 0})), 17);
  EXPECT_EQ(gpsMinusUtc(io::secondsSinceGpsEpoch({2021, 1, 1, 0, 0, 0})), 18);
  // A time of week resolved against a time in the next week.
  EXPECT_DOUBLE_EQ(nearestWeekTime(604000.0, 2 * kSecondsPerWeek + 100.0), 2 * kSecondsPerWeek - 800.0);
}

// Broadcast against precise: the broadcast orbit and clock errors of 2015
// GPS are about a metre (signal-in-space range errors below 1 m RMS), so
// positions within 4 m and clocks within 3 m (c·dt, after the mean
// difference of all satellites at the epoch, the precise clocks' reference)
// at every 15 min epoch of the day show the Keplerian model right; an error
// in any term (relativity, Ω, week handling) would be km or tens of m.
TEST(SatelliteStates, GpsBroadcastAgreesWithTheDaysPreciseOrbitsAndClocks) {
  if (!std::filesystem::exists(kArl1 + "arlm2000.15n")) GTEST_SKIP() << kArl1 << " is absent";
  const auto nav = io::loadRinexNav(kArl1 + "arlm2000.15n");
  const auto sp3 = io::loadSp3(kArl1 + "test_input_sp3_nav_2015_200.sp3");
  ASSERT_TRUE(nav.ok() && sp3.ok());
  BroadcastEphemerides broadcast;
  broadcast.add(*nav);
  const PreciseEphemerides precise_orbits(*sp3);
  long compared = 0;
  double worst_position = 0, worst_clock = 0;
  for (std::size_t k = 0; k < sp3->epochs.size(); k += 3) {
    const auto& epoch = sp3->epochs[k];
    const GpsSeconds t = toGpst(epoch.time, sp3->time_system);
    std::vector<double> clock_differences;
    for (const auto& s : epoch.satellites) {
      const auto b = broadcast.state('G', s.prn, t);
      if (!b || !s.has_clock) continue;
      const Eigen::Vector3d precise(s.position[0], s.position[1], s.position[2]);
      const double dp = (b->position - precise).norm();
      worst_position = std::max(worst_position, dp);
      EXPECT_LT(dp, 4.0) << "G" << s.prn << " at " << epoch.time.toString();
      // SP3 clocks leave out the relativistic term the broadcast clock has.
      const auto p = precise_orbits.state('G', s.prn, t);
      ASSERT_TRUE(p.has_value());
      clock_differences.push_back(kSpeedOfLight * (b->clock - p->clock));
      ++compared;
    }
    if (clock_differences.size() < 4) continue;
    double mean = 0;
    for (double d : clock_differences) mean += d / static_cast<double>(clock_differences.size());
    for (double d : clock_differences) {
      worst_clock = std::max(worst_clock, std::abs(d - mean));
      EXPECT_LT(std::abs(d - mean), 3.0) << epoch.time.toString();
    }
  }
  EXPECT_GT(compared, 1400);  // 96 epochs (every third) of 14-18 satellites
  RecordProperty("worst_position_m", std::to_string(worst_position));
  RecordProperty("worst_clock_m", std::to_string(worst_clock));
  std::printf("broadcast vs SP3: %ld states, worst position %.3f m, worst clock %.3f m\n", compared, worst_position, worst_clock);
}

// Interpolation reproduces a sample it is not given: every other epoch
// dropped (30 min spacing), the dropped ones predicted to a few cm.
TEST(SatelliteStates, Sp3InterpolationPredictsTheSamplesItLeavesOut) {
  if (!std::filesystem::exists(kArl1 + "test_input_sp3_nav_2015_200.sp3")) GTEST_SKIP() << kArl1 << " is absent";
  const auto sp3 = io::loadSp3(kArl1 + "test_input_sp3_nav_2015_200.sp3");
  ASSERT_TRUE(sp3.ok());
  io::Sp3File thinned = *sp3;
  thinned.epochs.clear();
  for (std::size_t k = 0; k < sp3->epochs.size(); k += 2) thinned.epochs.push_back(sp3->epochs[k]);
  thinned.interval = 2 * sp3->interval;
  const PreciseEphemerides precise(thinned);
  double worst = 0;
  long n = 0;
  for (std::size_t k = 11; k + 11 < sp3->epochs.size(); k += 2) {
    const GpsSeconds t = toGpst(sp3->epochs[k].time, sp3->time_system);
    for (const auto& s : sp3->epochs[k].satellites) {
      const auto p = precise.state(s.system, s.prn, t);
      ASSERT_TRUE(p.has_value());
      worst = std::max(worst, (p->position - Eigen::Vector3d(s.position[0], s.position[1], s.position[2])).norm());
      ++n;
    }
  }
  EXPECT_GT(n, 3000);
  EXPECT_LT(worst, 0.05);
  // Outside the file: nothing.
  EXPECT_FALSE(precise.state('G', 1, toGpst(sp3->epochs.back().time, sp3->time_system) + 3600).has_value());
  EXPECT_FALSE(precise.state('G', 8, toGpst(sp3->epochs[100].time, sp3->time_system)).has_value());  // not in the file
}

// GLONASS: RK4 at 60 s steps agrees with 5 s steps to millimetres, and a
// record propagated 30 min to the next record's tb lands within tens of
// metres of that record's state (each is fitted over its own interval).
TEST(SatelliteStates, GlonassIntegrationConvergesAndMeetsTheNextRecord) {
  const auto nav = io::loadRinexNav(std::string(FIXLAG_TEST_DATA_DIR) + "/rinex/brdc1580_excerpt.16g");
  ASSERT_TRUE(nav.ok()) << nav.status().message();
  ASSERT_GE(nav->glonass.size(), 2u);
  const io::GlonassEphemeris& g = nav->glonass[0];
  const GpsSeconds tb = glonassTb(g, nav->leap_seconds);
  const SatelliteState coarse = glonassState(g, tb + 900, 60.0);
  const SatelliteState fine = glonassState(g, tb + 900, 5.0);
  EXPECT_LT((coarse.position - fine.position).norm(), 0.005);
  // At tb the state is the record's.
  const SatelliteState at_tb = glonassState(g, tb);
  EXPECT_DOUBLE_EQ(at_tb.position.x(), g.position[0]);
  EXPECT_DOUBLE_EQ(at_tb.clock, g.clock_bias);
  // Energy-like check: |r| stays a GLONASS orbit radius over 15 min.
  EXPECT_NEAR(coarse.position.norm(), 25.5e6, 0.2e6);
  const io::GlonassEphemeris* next = nullptr;
  for (const auto& h : nav->glonass)
    if (h.slot == g.slot && glonassTb(h, nav->leap_seconds) > tb) next = next ? next : &h;
  if (next) {
    const GpsSeconds tb2 = glonassTb(*next, nav->leap_seconds);
    const SatelliteState p = glonassState(g, tb2);
    EXPECT_LT((p.position - Eigen::Vector3d(next->position[0], next->position[1], next->position[2])).norm(), 50.0);
  }
}

// The light-time solution satisfies its equation, and the pseudorange
// route gives the same transmission time when the pseudorange is built
// from the model (clock errors included).
TEST(SatelliteStates, TransmissionTimeSolvesTheLightTimeEquation) {
  const auto nav = io::loadRinexNav(std::string(FIXLAG_REPO_DATA_DIR) + "/brdc1580.16n");
  ASSERT_TRUE(nav.ok());
  BroadcastEphemerides eph;
  eph.add(*nav);
  const Eigen::Vector3d receiver(3783000.0, 899000.0, 5038000.0);  // Berlin
  const GpsSeconds t_rx = toGpst(io::CivilTime{2016, 6, 6, 11, 10, 41.7}, io::TimeSystem::kGps);
  const double receiver_clock = 2.5e-4;
  int checked = 0;
  for (int prn = 1; prn <= 32; ++prn) {
    const auto tx = transmissionFromGeometry(eph, 'G', prn, t_rx, receiver, receiver_clock);
    if (!tx) continue;
    const double range = sagnacRange(tx->state.position, receiver);
    // GpsSeconds resolves 0.24 µs in 2016 (gnss_time.hpp): the time of
    // flight is exact to that, the position to v · 0.24 µs < 1 mm.
    EXPECT_NEAR(t_rx - receiver_clock - tx->time, range / kSpeedOfLight, 5e-7);
    EXPECT_LE(tx->iterations, 5);
    const double pseudorange = range + kSpeedOfLight * (receiver_clock - tx->state.clock);
    const auto from_pr = transmissionFromPseudorange(eph, 'G', prn, t_rx, pseudorange);
    ASSERT_TRUE(from_pr.has_value());
    EXPECT_NEAR(from_pr->time, tx->time, 5e-7);
    EXPECT_LT((from_pr->state.position - tx->state.position).norm(), 2e-3);
    ++checked;
  }
  EXPECT_GE(checked, 20);  // every satellite with a record near that time
  // No record near a time: no state.
  EXPECT_FALSE(eph.state('G', 2, t_rx + 5 * 86400.0).has_value());
}

// Selection: the record nearest in toe wins; unhealthy and stale ones are
// not used; a required IODE picks that record.
TEST(SatelliteStates, EphemerisSelectionByAgeHealthAndIssueOfData) {
  const auto nav = io::loadRinexNav(std::string(FIXLAG_REPO_DATA_DIR) + "/brdc1580.16n");
  ASSERT_TRUE(nav.ok());
  io::NavFile edited = *nav;
  BroadcastEphemerides eph;
  eph.add(edited);
  const GpsSeconds t = toGpst(io::CivilTime{2016, 6, 6, 11, 10, 41.7}, io::TimeSystem::kGps);
  const io::KeplerEphemeris* chosen = eph.selectKepler('G', 12, t);
  ASSERT_NE(chosen, nullptr);
  for (const auto& e : nav->gps)
    if (e.prn == 12 && e.health() == 0) {
      EXPECT_LE(std::abs(t - keplerToe(*chosen)), std::abs(t - keplerToe(e)) + 1e-9);
    }
  const int iode = static_cast<int>(chosen->iode());
  // Mark the chosen record unhealthy: another one is taken.
  for (auto& e : edited.gps)
    if (e.prn == 12 && static_cast<int>(e.iode()) == iode) e.orbit[21] = 1;
  BroadcastEphemerides without(EphemerisSelection{});
  without.add(edited);
  const io::KeplerEphemeris* other = without.selectKepler('G', 12, t);
  ASSERT_NE(other, nullptr);
  EXPECT_NE(static_cast<int>(other->iode()), iode);
  EXPECT_EQ(without.selectKepler('G', 12, t, iode), nullptr);
  EXPECT_NE(eph.selectKepler('G', 12, t, static_cast<int>(other->iode())), nullptr);
  // Too old for a tight age limit.
  EphemerisSelection tight;
  tight.max_age_gps = 60;
  BroadcastEphemerides strict(tight);
  strict.add(*nav);
  EXPECT_EQ(strict.selectKepler('G', 12, t), nullptr);
  EXPECT_FALSE(EphemerisSelection{.max_age_gps = -1}.validate().ok());
}

// Galileo and BeiDou (the Berlin day's mixed file, no precise orbits at
// hand): two consecutive records of a satellite, each evaluated half-way
// between their toes, agree to metres (a wrong term of the model, or the
// GEO frame rotation, would part them by km), and the BeiDou GEO satellites
// sit over their published longitudes (C01 140°E, C02 80°E, C03 110.5°E,
// C04 160°E, C05 58.75°E) at the equator and 35786 km up.
TEST(SatelliteStates, GalileoAndBeidouRecordsAgreeWithTheirNeighboursAndGeosStayPut) {
  const std::string path = std::string(FIXLAG_SHARED_DIR) +
                           "/data/rinex/smartloc_berlin_potsdamer_platz/BRDC00WRD_U_20161580000_01D_MN.rnx";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  const auto nav = io::loadRinexNav(path);
  ASSERT_TRUE(nav.ok());
  int pairs = 0;
  for (const auto* list : {&nav->galileo, &nav->beidou}) {
    for (std::size_t i = 0; i < list->size(); ++i)
      for (std::size_t j = 0; j < list->size(); ++j) {
        const auto& a = (*list)[i];
        const auto& b = (*list)[j];
        const double gap = keplerToe(b) - keplerToe(a);
        if (a.prn != b.prn || gap <= 0 || gap > 3 * 3600.0) continue;
        if (a.system == 'E' && ((static_cast<long>(a.orbit[17]) & 2) != (static_cast<long>(b.orbit[17]) & 2))) continue;
        const GpsSeconds mid = keplerToe(a) + gap / 2;
        const double d = (keplerState(a, mid).position - keplerState(b, mid).position).norm();
        EXPECT_LT(d, a.system == 'E' ? 5.0 : 15.0) << a.system << a.prn << " toe " << a.toe() << " and " << b.toe();
        ++pairs;
      }
  }
  EXPECT_GT(pairs, 40);
  const double longitude[6] = {0, 140.0, 80.0, 110.5, 160.0, 58.75};
  for (int prn = 1; prn <= 5; ++prn) {
    const auto* rec = [&]() -> const io::KeplerEphemeris* {
      for (const auto& c : nav->beidou)
        if (c.prn == prn) return &c;
      return nullptr;
    }();
    ASSERT_NE(rec, nullptr) << "C0" << prn;
    ASSERT_TRUE(isBeidouGeo(prn));
    const SatelliteState s = keplerState(*rec, keplerToe(*rec) + 600);
    const Geodetic g = ecefToGeodetic(s.position);
    EXPECT_NEAR(g.lat_rad * 180 / M_PI, 0.0, 2.0) << "C0" << prn;
    EXPECT_NEAR(g.lon_rad * 180 / M_PI, longitude[prn], 1.5) << "C0" << prn;
    EXPECT_NEAR(g.height_m, 35786e3, 100e3) << "C0" << prn;
  }
}

}  // namespace
}  // namespace fixlag::gnss
