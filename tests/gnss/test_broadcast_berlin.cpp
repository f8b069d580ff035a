// Berlin, from the receiver's RINEX and the day's broadcast navigation:
// satellite positions and clocks at transmission against those RTKLIB put
// into the pre-processed text file of the same drive
// (data/Berlin_Potsdamer_Platz_RTK_Input.txt), every range of every epoch.
//
// That file was made with precise products (the data set's INFO.txt lists
// an SP3 orbit and an IONEX file with it; no broadcast record of the day
// reproduces its positions to better than 0.9 m), so what is compared is
// broadcast against precise: differences are the broadcast errors, constant
// per satellite over the 283 s (GPS up to 2.6 m, GLONASS up to 5.2 m; see
// docs/gnss_frontend.md). The checks: every range found and modelled; per
// satellite the position difference within the broadcast accuracy (GPS 3 m,
// GLONASS 6 m) and steady over the drive (a time-tag or transmission-time
// error would make it drift); the clock with TGD, after the a priori
// Klobuchar ionosphere and Saastamoinen troposphere, within 2.5 m (GPS) and
// 4.5 m (GLONASS) of the text's range above 5° elevation (below, the
// troposphere mappings part).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "fixlag/common/constants.hpp"
#include "fixlag/gnss/atmosphere.hpp"
#include "fixlag/gnss/signal_transmission.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/rinex_nav.hpp"
#include "fixlag/io/rinex_obs.hpp"

namespace fixlag::gnss {
namespace {

const std::string kSet = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/smartloc_berlin_potsdamer_platz/";

struct Spread {
  long n = 0;
  double position_min = 1e9, position_max = 0, clock_min = 1e9, clock_max = -1e9;
};

TEST(BroadcastBerlin, PositionsAndClocksMatchRtklibsTextFileToBroadcastAccuracy) {
  if (!std::filesystem::exists(kSet + "Berlin_Potsdamer_Platz.obs")) GTEST_SKIP() << kSet << " is absent";
  BroadcastEphemerides eph;
  for (const std::string& nav : {std::string(FIXLAG_REPO_DATA_DIR) + "/brdc1580.16n", kSet + "brdc1580.16g"}) {
    const auto loaded = io::loadRinexNav(nav);
    ASSERT_TRUE(loaded.ok()) << loaded.status().message();
    eph.add(*loaded);
  }
  const io::IonosphereCoefficients* ion = eph.ionosphere("GPS");
  ASSERT_NE(ion, nullptr);
  std::map<double, Eigen::Vector3d> truth;  // receiver positions for elevations and the atmosphere
  {
    io::DataReader gt(std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_GT.txt");
    io::Record r;
    while (gt.next(r) == io::ReadStatus::kOk)
      if (const auto* p = std::get_if<PointRecord>(&r)) truth[p->time] = Eigen::Vector3d(p->position[0], p->position[1], p->position[2]);
  }
  ASSERT_FALSE(truth.empty());
  io::RinexObsReader obs(kSet + "Berlin_Potsdamer_Platz.obs");
  ASSERT_TRUE(obs.ok());
  const int c1 = obs.header().typeIndex('G', "C1");
  ASSERT_GE(c1, 0);
  std::map<long, io::ObservationEpoch> epochs;  // by GPST in ms
  io::ObservationEpoch e;
  while (obs.next(e) == io::ReadStatus::kOk) epochs[std::lround(toGpst(e.time, obs.header().time_system) * 1000)] = e;

  // Text time 0 is the first RINEX epoch (smartLoc README: GPST week 1900, 126641.7 s).
  const GpsSeconds t0 = toGpst(io::CivilTime{2016, 6, 6, 11, 10, 41.7}, io::TimeSystem::kGps);
  io::DataReader text(std::string(FIXLAG_REPO_DATA_DIR) + "/Berlin_Potsdamer_Platz_RTK_Input.txt");
  ASSERT_TRUE(text.ok());
  Epoch epoch;
  std::map<std::string, Spread> spread;
  long compared = 0, epochs_compared = 0;
  while (text.nextEpoch(epoch) == io::ReadStatus::kOk) {
    const double t_text = t0 + epoch.time;
    const auto it = epochs.lower_bound(std::lround(t_text * 1000) - 20);
    ASSERT_TRUE(it != epochs.end() && std::abs(it->first / 1000.0 - t_text) < 0.02) << "no RINEX epoch at t = " << epoch.time;
    const GpsSeconds t_rx = it->first / 1000.0;
    ++epochs_compared;
    const auto truth_it = truth.lower_bound(epoch.time - 0.05);
    const Eigen::Vector3d receiver = truth_it != truth.end() ? truth_it->second : truth.rbegin()->second;
    const Geodetic geo = ecefToGeodetic(receiver);
    for (const auto& m : epoch.pseudoranges) {
      const char system = m.system == Constellation::kGlonass ? 'R' : 'G';
      const int prn = system == 'R' ? m.satellite_id - 32 : m.satellite_id;  // RTKLIB numbers GLONASS from 33
      const io::SatelliteObservations* sat = nullptr;
      for (const auto& s : it->second.satellites)
        if (s.system == system && s.prn == prn) sat = &s;
      ASSERT_NE(sat, nullptr) << system << prn << " at t = " << epoch.time;
      ASSERT_TRUE(sat->values[static_cast<std::size_t>(c1)].present);
      const double raw = sat->values[static_cast<std::size_t>(c1)].value;
      const auto tx = transmissionFromPseudorange(eph, system, prn, t_rx, raw);
      ASSERT_TRUE(tx.has_value()) << system << prn << " at t = " << epoch.time;
      const double dp = (tx->state.position - Eigen::Vector3d(m.satellite[0], m.satellite[1], m.satellite[2])).norm();
      const LookAngles look = lookAngles(receiver, tx->state.position);
      EXPECT_NEAR(look.elevation * 180 / M_PI, m.elevation_deg, 0.1);
      double iono = klobucharDelay(ion->alpha, ion->beta, geo, look, tx->time);
      if (system == 'R') {
        const double f = 1602.0e6 + 0.5625e6 * *eph.glonassFrequency(prn);
        iono *= (1575.42e6 / f) * (1575.42e6 / f);
      }
      // RTKLIB's corrected range: raw + c (dt_sat - TGD) - ionosphere - troposphere.
      const double modelled = raw + kSpeedOfLight * (tx->state.clock - tx->state.group_delay) - iono -
                              saastamoinenDelay(geo, look.elevation);
      ++compared;
      if (m.elevation_deg < 5) continue;
      std::string key(1, system);
      key.append(std::to_string(prn));
      Spread& s = spread[key];
      ++s.n;
      s.position_min = std::min(s.position_min, dp);
      s.position_max = std::max(s.position_max, dp);
      s.clock_min = std::min(s.clock_min, modelled - m.pseudorange);
      s.clock_max = std::max(s.clock_max, modelled - m.pseudorange);
    }
  }
  EXPECT_EQ(epochs_compared, 1375);
  EXPECT_EQ(compared, 20084);  // every pseudorange3 line of the file
  for (const auto& [sat, s] : spread) {
    SCOPED_TRACE(sat);
    const bool glonass = sat[0] == 'R';
    EXPECT_LT(s.position_max, glonass ? 6.0 : 3.0);
    EXPECT_LT(s.position_max - s.position_min, 0.25);
    EXPECT_LT(std::max(std::abs(s.clock_min), std::abs(s.clock_max)), glonass ? 4.5 : 2.5);
    EXPECT_LT(s.clock_max - s.clock_min, 1.2);
    std::printf("%s: %ld ranges, position difference %.2f..%.2f m, range difference %.2f..%.2f m\n", sat.c_str(), s.n,
                s.position_min, s.position_max, s.clock_min, s.clock_max);
  }
}

}  // namespace
}  // namespace fixlag::gnss
