// RINEX to pseudorange records on a static IGS station (ZIMM, 2021-01-01,
// first hour): single-epoch fixes from the converted ranges land where the
// station is (IGS20 coordinate), as RTKLIB's single-point fixes of the same
// data do (1.65 m 3D median on L1, rtklib/summary.txt); without the
// atmosphere models they land metres off, up (the delays push the fix).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "fixlag/common/constants.hpp"
#include "fixlag/common/geodesy.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/gnss/rinex_epoch_source.hpp"
#include "fixlag/gnss/rinex_pseudoranges.hpp"
#include "fixlag/gnss/single_epoch_fix.hpp"

namespace fixlag::gnss {
namespace {

const std::string kZimm = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/igs_zimm_20210101/";
const Eigen::Vector3d kZimmTruth(4331296.8452, 567556.1629, 4633134.1215);

struct Errors {
  double median_3d = 0, median_up = 0;
  long epochs = 0;
};

Errors fixErrors(const PseudorangeModelOptions& options, int max_epochs) {
  const auto nav = io::loadRinexNav(kZimm + "brdc0010.21n");
  EXPECT_TRUE(nav.ok());
  BroadcastEphemerides eph;
  eph.add(*nav);
  io::RinexObsReader reader(kZimm + "zimm0010.21o");
  EXPECT_TRUE(reader.ok());
  RinexPseudoranges converter(eph, reader.header(), options, eph.ionosphere("GPS"));
  std::vector<double> e3, up;
  io::ObservationEpoch epoch;
  const Eigen::Matrix3d enu = ecefToEnuRotation(kZimmTruth);
  while (static_cast<int>(e3.size()) < max_epochs && reader.next(epoch) == io::ReadStatus::kOk) {
    const Epoch converted = converter.convert(epoch);
    if (converted.pseudoranges.size() < 5) continue;
    const SingleEpochFix fix = solveSingleEpochFix(converted.pseudoranges, robustSingleEpochFixOptions());
    EXPECT_TRUE(fix.ok());
    e3.push_back((fix.position - kZimmTruth).norm());
    up.push_back((enu * (fix.position - kZimmTruth)).z());
  }
  Errors out;
  out.epochs = static_cast<long>(e3.size());
  std::nth_element(e3.begin(), e3.begin() + e3.size() / 2, e3.end());
  std::nth_element(up.begin(), up.begin() + up.size() / 2, up.end());
  out.median_3d = e3[e3.size() / 2];
  out.median_up = up[up.size() / 2];
  return out;
}

TEST(RinexPseudoranges, ZimmFixesFromConvertedRangesLandOnTheStation) {
  if (!std::filesystem::exists(kZimm + "zimm0010.21o")) GTEST_SKIP() << kZimm << " is absent";
  PseudorangeModelOptions options;
  options.elevation_mask_deg = 15;  // as RTKLIB's run
  const Errors modelled = fixErrors(options, 120);
  EXPECT_EQ(modelled.epochs, 120);
  EXPECT_LT(modelled.median_3d, 3.0);
  PseudorangeModelOptions raw = options;
  raw.ionosphere = raw.troposphere = false;
  const Errors unmodelled = fixErrors(raw, 120);
  EXPECT_GT(unmodelled.median_up, modelled.median_up + 3.0);
  std::printf("ZIMM first hour, L1 C/A, el 15: median 3D %.2f m (up %.2f); without atmosphere %.2f m (up %.2f)\n",
              modelled.median_3d, modelled.median_up, unmodelled.median_3d, unmodelled.median_up);
}

// Carrier smoothing on the station's ionosphere-free ranges (no code-carrier
// divergence): per range the smoothed code stays within the raw code's noise
// of it and is unbiased (mean difference a few cm against metres of spread),
// and the fixes come closer to the station.
TEST(RinexPseudoranges, CarrierSmoothingOfZimmsIonosphereFreeRangesIsUnbiasedAndNarrowsTheFixes) {
  if (!std::filesystem::exists(kZimm + "zimm0010.21o")) GTEST_SKIP() << kZimm << " is absent";
  PseudorangeModelOptions raw;
  raw.ionosphere_free = true;
  raw.elevation_mask_deg = 10;
  PseudorangeModelOptions smoothed = raw;
  smoothed.carrier_smoothing.window_s = 600;  // 20 epochs of 30 s
  ASSERT_TRUE(smoothed.validate().ok());

  const auto nav = io::loadRinexNav(kZimm + "brdc0010.21n");
  ASSERT_TRUE(nav.ok());
  BroadcastEphemerides eph;
  eph.add(*nav);
  io::RinexObsReader reader(kZimm + "zimm0010.21o");
  ASSERT_TRUE(reader.ok());
  RinexPseudoranges plain(eph, reader.header(), raw), carrier(eph, reader.header(), smoothed);
  double sum = 0, sq = 0;
  long n = 0;
  io::ObservationEpoch epoch;
  for (int k = 0; k < 240 && reader.next(epoch) == io::ReadStatus::kOk; ++k) {
    const Epoch a = plain.convert(epoch), b = carrier.convert(epoch);
    if (k < 20) continue;  // the window filling
    for (const auto& r : a.pseudoranges)
      for (const auto& q : b.pseudoranges)
        if (q.satellite_id == r.satellite_id) {
          const double d = q.pseudorange - r.pseudorange;
          sum += d;
          sq += d * d;
          ++n;
        }
  }
  ASSERT_GT(n, 1500);
  const double mean = sum / n, spread = std::sqrt(sq / n - mean * mean);
  EXPECT_LT(std::abs(mean), 0.1);
  EXPECT_GT(spread, 0.3);  // the IF code's noise and multipath it removes
  EXPECT_LT(spread, 3.0);
  EXPECT_GT(carrier.stats().carrier_smoothed, n);
  const Errors before = fixErrors(raw, 240), after = fixErrors(smoothed, 240);
  EXPECT_LT(after.median_3d, 0.95 * before.median_3d);
  std::printf("ZIMM IF, 2 h: smoothed - raw %.3f +- %.2f m over %ld ranges; fixes 3D median %.2f -> %.2f m\n", mean,
              spread, n, before.median_3d, after.median_3d);
}

// Single-frequency carrier smoothing carries twice the ionosphere's change
// (the carrier advances by −ΔI where the code does by +ΔI); the
// divergence-free carrier L1 + 2 (L1 − L2) / (γ − 1) does not. Between the
// two, ZIMM's smoothed C1 ranges (600 s, 2 h) must differ by exactly
//   D_k = (n − 1) / n · (D_{k−1} − 2 ΔI_k),   n = min(k, 600 s / Δt),
// ΔI the change of the geometry-free carrier (L1 − L2) / (γ − 1), computed
// here from the file's raw carriers (arcs restarted where the receiver
// flags loss of lock on either).
TEST(RinexPseudoranges, DivergenceFreeSmoothingRemovesTwiceTheIonospheresChange) {
  if (!std::filesystem::exists(kZimm + "zimm0010.21o")) GTEST_SKIP() << kZimm << " is absent";
  PseudorangeModelOptions plain_options;
  plain_options.systems = "G";
  plain_options.elevation_mask_deg = 10;
  plain_options.carrier_smoothing.window_s = 600;
  PseudorangeModelOptions df_options = plain_options;
  df_options.carrier_smoothing.divergence_free = true;
  ASSERT_TRUE(df_options.validate().ok());
  const auto nav = io::loadRinexNav(kZimm + "brdc0010.21n");
  ASSERT_TRUE(nav.ok());
  BroadcastEphemerides eph;
  eph.add(*nav);
  io::RinexObsReader reader(kZimm + "zimm0010.21o");
  ASSERT_TRUE(reader.ok());
  const io::ObservationHeader& h = reader.header();
  const int l1 = h.typeIndex('G', "L1"), l2 = h.typeIndex('G', "L2");
  ASSERT_GE(l1, 0);
  ASSERT_GE(l2, 0);
  RinexPseudoranges plain(eph, h, plain_options), df(eph, h, df_options);
  const double gamma = (1575.42 / 1227.60) * (1575.42 / 1227.60);
  struct Model {
    double t = 0, iono = 0, d = 0;
    long k = 0;
  };
  std::map<int, Model> model;
  long compared = 0, matched = 0;
  double largest = 0;
  io::ObservationEpoch epoch;
  for (int e = 0; e < 240 && reader.next(epoch) == io::ReadStatus::kOk; ++e) {
    const double t = toGpst(epoch.time, h.time_system);
    const Epoch a = plain.convert(epoch), b = df.convert(epoch);
    for (const auto& sat : epoch.satellites) {
      if (sat.system != 'G') continue;
      const auto& v1 = sat.values[static_cast<std::size_t>(l1)];
      const auto& v2 = sat.values[static_cast<std::size_t>(l2)];
      if (!v1.present || !v2.present) {
        model.erase(sat.prn);
        continue;
      }
      const double iono =
          (v1.value * kSpeedOfLight / 1575.42e6 - v2.value * kSpeedOfLight / 1227.60e6) / (gamma - 1.0);
      auto it = model.find(sat.prn);
      if (it == model.end() || (v1.lli & 1) || (v2.lli & 1) || t - it->second.t > 60) {
        model[sat.prn] = Model{t, iono, 0.0, 1};
      } else {
        Model& m = it->second;
        ++m.k;
        const double n = std::max(1.0, std::min(static_cast<double>(m.k), 600.0 / (t - m.t)));
        m.d = (n - 1.0) / n * (m.d - 2.0 * (iono - m.iono));
        m.t = t;
        m.iono = iono;
      }
      for (const auto& ra : a.pseudoranges)
        for (const auto& rb : b.pseudoranges)
          if (ra.satellite_id == sat.prn && rb.satellite_id == sat.prn) {
            ++compared;
            const double d = ra.pseudorange - rb.pseudorange;
            largest = std::max(largest, std::abs(d));
            if (std::abs(d - model[sat.prn].d) < 0.01) ++matched;
          }
    }
  }
  ASSERT_GT(compared, 1500);
  EXPECT_GT(largest, 0.3);  // the divergence is there to be removed
  EXPECT_GT(matched, 0.98 * compared) << matched << " of " << compared;
  std::printf("ZIMM L1, 2 h, 600 s: plain - divergence-free up to %.2f m; %ld of %ld ranges within 1 cm of the "
              "closed form\n", largest, matched, compared);
}

// ARL1 hour b with the day's SP3 orbits and clocks and the L1/L2
// ionosphere-free combination of P1/P2: single-epoch fixes against GPSTk's
// PRSolve on the same data (its per-epoch solutions, extracted from
// PRSolve_Required.exp): the target is 0.5 m median distance.
// Plain least squares, no elevation mask, as PRSolve was run (with RAIM).
TEST(RinexPseudoranges, Arl1IonosphereFreeWithSp3AgreesWithGpstkPrsolve) {
  const std::string dir = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/gpstk_arl1_20150719/";
  if (!std::filesystem::exists(dir + "arlm200b.15o")) GTEST_SKIP() << dir << " is absent";
  const auto sp3 = io::loadSp3(dir + "test_input_sp3_nav_2015_200.sp3");
  ASSERT_TRUE(sp3.ok());
  const PreciseEphemerides precise(*sp3);
  std::map<long, Eigen::Vector3d> gpstk;  // by seconds of week
  {
    std::ifstream in(dir + "rtklib/gpstk_PRSolve_Required_solutions.txt");
    int week;
    double sow, x, y, z;
    int n, flag;
    while (in >> week >> sow >> x >> y >> z >> n >> flag) gpstk[std::lround(sow)] = Eigen::Vector3d(x, y, z);
  }
  ASSERT_EQ(gpstk.size(), 120u);
  io::RinexObsReader reader(dir + "arlm200b.15o");
  ASSERT_TRUE(reader.ok());
  PseudorangeModelOptions options;
  options.ionosphere_free = true;
  RinexPseudoranges converter(precise, reader.header(), options);
  std::vector<double> distance;
  Eigen::Vector3d mean_enu = Eigen::Vector3d::Zero();
  std::vector<double> ours_truth, theirs_truth;
  io::ObservationEpoch epoch;
  while (reader.next(epoch) == io::ReadStatus::kOk) {
    const Epoch converted = converter.convert(epoch);
    const SingleEpochFix fix = solveSingleEpochFix(converted.pseudoranges, SingleEpochFixOptions{});
    ASSERT_TRUE(fix.ok());
    const auto it = gpstk.find(std::lround(secondsOfWeek(toGpst(epoch.time, reader.header().time_system))));
    ASSERT_NE(it, gpstk.end());
    distance.push_back((fix.position - it->second).norm());
    mean_enu += ecefToEnuRotation(it->second) * (fix.position - it->second) / 120.0;
    const Eigen::Vector3d truth(-740289.9180, -5457071.7340, 3207245.5420);
    ours_truth.push_back((fix.position - truth).norm());
    theirs_truth.push_back((it->second - truth).norm());
  }
  ASSERT_EQ(distance.size(), 120u);
  std::sort(distance.begin(), distance.end());
  std::printf("ARL1 hour b, IF + SP3: distance to GPSTk PRSolve median %.3f m, p95 %.3f m, max %.3f m\n",
              distance[60], distance[113], distance.back());
  std::sort(ours_truth.begin(), ours_truth.end());
  std::sort(theirs_truth.begin(), theirs_truth.end());
  std::printf("3D error median: fixlag %.3f m, PRSolve %.3f m\n", ours_truth[60], theirs_truth[60]);
  std::printf("mean ENU offset from PRSolve: %.3f %.3f %.3f m\n", mean_enu.x(), mean_enu.y(), mean_enu.z());
  EXPECT_LT(distance[60], 0.5);
  EXPECT_LT(ours_truth[60], 2.5);  // PRSolve: 1.67 m
}

// P1-C1 biases move each GPS C/A range by c times its satellite's bias (in
// the ionosphere-free combination by γ/(γ-1) times that), and nothing else.
TEST(RinexPseudoranges, P1C1BiasesMoveTheCaRangesOfTheirSatellites) {
  if (!std::filesystem::exists(kZimm + "brdc0010.21n")) GTEST_SKIP() << kZimm << " is absent";
  const auto nav = io::loadRinexNav(kZimm + "brdc0010.21n");
  ASSERT_TRUE(nav.ok());
  BroadcastEphemerides eph;
  eph.add(*nav);
  io::CodeBiasFile biases;
  biases.kind = "P1-C1";
  biases.satellites.push_back({'G', 21, "", 2.0, 0.01, 1});
  biases.satellites.push_back({'G', 23, "", -1.0, 0.01, 2});
  const auto convert = [&](bool with_biases, bool dual) {
    io::RinexObsReader reader(std::string(FIXLAG_TEST_DATA_DIR) + "/rinex/zimm0010_excerpt.21o");
    EXPECT_TRUE(reader.ok());
    PseudorangeModelOptions o;
    o.ionosphere = o.troposphere = false;
    o.ionosphere_free = dual;
    if (dual) o.codes_first['G'] = {"C1"};  // the C/A code, as receivers without P1 give it
    if (with_biases) o.p1_c1 = &biases;
    EXPECT_TRUE(o.validate().ok());
    RinexPseudoranges converter(eph, reader.header(), o);
    io::ObservationEpoch e;
    EXPECT_EQ(reader.next(e), io::ReadStatus::kOk);
    const Epoch out = converter.convert(e);
    if (with_biases) {
      EXPECT_EQ(converter.stats().code_bias_applied, 2);
      EXPECT_EQ(converter.stats().code_bias_missing, static_cast<long>(out.pseudoranges.size()) - 2);
    }
    return out.pseudoranges;
  };
  for (bool dual : {false, true}) {
    const auto plain = convert(false, dual);
    const auto biased = convert(true, dual);
    ASSERT_EQ(plain.size(), biased.size());
    ASSERT_GE(plain.size(), 5u);
    const double gamma = (1575.42 / 1227.60) * (1575.42 / 1227.60);
    const double scale = dual ? gamma / (gamma - 1.0) : 1.0;
    for (std::size_t i = 0; i < plain.size(); ++i) {
      const int prn = plain[i].satellite_id;
      const double expected = prn == 21 ? 2.0 : prn == 23 ? -1.0 : 0.0;
      EXPECT_NEAR(biased[i].pseudorange - plain[i].pseudorange, scale * kSpeedOfLight * expected * 1e-9, 1e-4) << "G" << prn;
    }
  }
  PseudorangeModelOptions wrong;
  io::CodeBiasFile p1p2;
  p1p2.kind = "P1-P2";
  wrong.p1_c1 = &p1p2;
  EXPECT_FALSE(wrong.validate().ok());
}

// P1-P2 satellite biases replace the broadcast TGD of single-frequency GPS
// ranges by the IS-GPS-200 relation TGD = DCB / (1 − γ): against the ranges
// without any group delay, a listed satellite moves by −c DCB / (1 − γ), an
// unlisted one by −c TGD as before; the ionosphere-free combination is
// untouched.
TEST(RinexPseudoranges, P1P2BiasesGiveTheGroupDelaysOfTheirSatellites) {
  if (!std::filesystem::exists(kZimm + "brdc0010.21n")) GTEST_SKIP() << kZimm << " is absent";
  const auto nav = io::loadRinexNav(kZimm + "brdc0010.21n");
  ASSERT_TRUE(nav.ok());
  BroadcastEphemerides eph;
  eph.add(*nav);
  io::CodeBiasFile dcb;
  dcb.kind = "P1-P2";
  dcb.satellites.push_back({'G', 21, "", 6.0, 0.01, 1});
  dcb.satellites.push_back({'G', 23, "", -3.5, 0.01, 2});
  dcb.satellites.push_back({'G', 0, "ZIMM 14001M004", 9.0, 0.03, 3});  // a station's: not a satellite's
  const auto convert = [&](bool group_delay, bool with_dcb, bool dual, long* from_dcb) {
    io::RinexObsReader reader(std::string(FIXLAG_TEST_DATA_DIR) + "/rinex/zimm0010_excerpt.21o");
    EXPECT_TRUE(reader.ok());
    PseudorangeModelOptions o;
    o.ionosphere = o.troposphere = false;
    o.group_delay = group_delay;
    o.ionosphere_free = dual;
    if (with_dcb) o.p1_p2 = &dcb;
    EXPECT_TRUE(o.validate().ok());
    RinexPseudoranges converter(eph, reader.header(), o);
    io::ObservationEpoch e;
    EXPECT_EQ(reader.next(e), io::ReadStatus::kOk);
    const Epoch out = converter.convert(e);
    if (from_dcb) *from_dcb = converter.stats().group_delay_from_dcb;
    return out.pseudoranges;
  };
  const double gamma = (1575.42 / 1227.60) * (1575.42 / 1227.60);
  long applied = 0;
  const auto none = convert(false, false, false, nullptr);
  const auto tgd = convert(true, false, false, nullptr);
  const auto from_dcb = convert(true, true, false, &applied);
  ASSERT_EQ(none.size(), from_dcb.size());
  ASSERT_EQ(tgd.size(), from_dcb.size());
  ASSERT_GE(none.size(), 5u);
  EXPECT_EQ(applied, 2);
  for (std::size_t i = 0; i < none.size(); ++i) {
    const int prn = none[i].satellite_id;
    const double ns = prn == 21 ? 6.0 : prn == 23 ? -3.5 : 0.0;
    const double expected = ns != 0.0 ? -kSpeedOfLight * ns * 1e-9 / (1.0 - gamma)
                                      : tgd[i].pseudorange - none[i].pseudorange;
    EXPECT_NEAR(from_dcb[i].pseudorange - none[i].pseudorange, expected, 1e-4) << "G" << prn;
  }
  const auto dual = convert(true, false, true, nullptr), dual_dcb = convert(true, true, true, &applied);
  ASSERT_EQ(dual.size(), dual_dcb.size());
  for (std::size_t i = 0; i < dual.size(); ++i) EXPECT_DOUBLE_EQ(dual[i].pseudorange, dual_dcb[i].pseudorange);
  EXPECT_EQ(applied, 0);
  PseudorangeModelOptions wrong;
  io::CodeBiasFile p1c1;
  p1c1.kind = "P1-C1";
  wrong.p1_p2 = &p1c1;
  EXPECT_FALSE(wrong.validate().ok());
}

// RINEX input takes bias files by their kind, one of each.
TEST(RinexPseudoranges, BiasFilesAreTakenByTheirKind) {
  const std::string data = std::string(FIXLAG_TEST_DATA_DIR);
  RinexInput in;
  in.obs = data + "/rinex/berlin_excerpt.16o";
  in.nav = {data + "/rinex/brdc1580_berlin_excerpt.16n"};
  in.dcb = {data + "/gnss/P1C1_sample.DCB", data + "/gnss/P1P2_sample.DCB"};
  auto source = RinexEpochSource::open(in);
  ASSERT_TRUE(source.ok()) << source.status().message();
  Epoch e;
  ASSERT_EQ((*source)->next(e), io::ReadStatus::kOk);
  EXPECT_GT((*source)->stats().group_delay_from_dcb, 0);  // G02 and G12 are in the excerpt
  in.dcb = {data + "/gnss/P1P2_sample.DCB", data + "/gnss/P1P2_sample.DCB"};
  const auto twice = RinexEpochSource::open(in);
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("a second P1-P2"), std::string::npos) << twice.status().message();
}

// GEONET's ionosphere-free vertical bias is the satellites'
// (docs/gnss_frontend.md): at the stations' known coordinates each
// satellite's IF residual (the epoch's mean removed, averaged over the
// hour) repeats at the two stations 3.3 km apart and matches the
// independent computation of scripts/static_code_biases.py (its own
// reader, orbits and troposphere); the fixes sit over 3 m up, and within
// half a metre of the station once those means are taken off the ranges.
TEST(RinexPseudoranges, GeonetIonosphereFreeBiasIsPerSatelliteAndRepeatsAtBothStations) {
  const std::string dir = std::string(FIXLAG_SHARED_DIR) + "/data/rinex/geonet_0759_3040_20050402/";
  if (!std::filesystem::exists(dir + "07590920.05o")) GTEST_SKIP() << dir << " is absent";
  struct Station {
    std::string name;
    Eigen::Vector3d truth;
    std::map<int, double> script;  ///< scripts/static_code_biases.py's per-satellite means, m
  };
  const std::vector<Station> stations = {
      {"0759", {-3976219.1454, 3382371.6073, 3652511.1964}, {{7, 0.38}, {11, -0.83}, {19, 2.09}, {24, -0.31}, {28, -1.82}}},
      {"3040", {-3978241.9155, 3382840.2354, 3649900.9067}, {{7, 0.41}, {11, -0.82}, {19, 1.97}, {24, -0.07}, {28, -1.70}}}};
  std::vector<std::map<int, double>> means;
  for (const Station& st : stations) {
    const auto nav = io::loadRinexNav(dir + st.name + "0920.05n");
    ASSERT_TRUE(nav.ok());
    BroadcastEphemerides eph;
    eph.add(*nav);
    io::RinexObsReader reader(dir + st.name + "0920.05o");
    ASSERT_TRUE(reader.ok());
    PseudorangeModelOptions o;
    o.ionosphere_free = true;
    o.elevation_mask_deg = 10;
    RinexPseudoranges converter(eph, reader.header(), o);
    std::vector<Epoch> epochs;
    std::map<int, std::pair<double, int>> sums;
    io::ObservationEpoch e;
    while (reader.next(e) == io::ReadStatus::kOk) {
      Epoch c = converter.convert(e);
      if (c.pseudoranges.size() < 5) continue;
      double mean = 0;
      for (const auto& r : c.pseudoranges)
        mean += r.pseudorange - sagnacRange(Eigen::Vector3d(r.satellite[0], r.satellite[1], r.satellite[2]), st.truth);
      mean /= static_cast<double>(c.pseudoranges.size());
      for (const auto& r : c.pseudoranges) {
        auto& [sum, n] = sums[r.satellite_id];
        sum += r.pseudorange - sagnacRange(Eigen::Vector3d(r.satellite[0], r.satellite[1], r.satellite[2]), st.truth) -
               mean;
        ++n;
      }
      epochs.push_back(std::move(c));
    }
    ASSERT_GE(epochs.size(), 115u);
    std::map<int, double> m;
    for (const auto& [prn, sn] : sums)
      if (sn.second >= 60) m[prn] = sn.first / sn.second;
    for (const auto& [prn, value] : st.script) {
      ASSERT_TRUE(m.count(prn)) << st.name << " G" << prn;
      EXPECT_NEAR(m[prn], value, 0.25) << st.name << " G" << prn;
    }
    // The fixes' height, as converted and with the means taken off.
    const Eigen::Matrix3d enu = ecefToEnuRotation(st.truth);
    std::vector<double> up, up_corrected;
    for (Epoch& c : epochs) {
      const SingleEpochFix fix = solveSingleEpochFix(c.pseudoranges, robustSingleEpochFixOptions());
      if (fix.ok()) up.push_back((enu * (fix.position - st.truth)).z());
      for (auto& r : c.pseudoranges)
        if (const auto it = m.find(r.satellite_id); it != m.end()) r.pseudorange -= it->second;
      const SingleEpochFix corrected = solveSingleEpochFix(c.pseudoranges, robustSingleEpochFixOptions());
      if (corrected.ok()) up_corrected.push_back((enu * (corrected.position - st.truth)).z());
    }
    ASSERT_GE(up.size(), 115u);
    std::nth_element(up.begin(), up.begin() + up.size() / 2, up.end());
    std::nth_element(up_corrected.begin(), up_corrected.begin() + up_corrected.size() / 2, up_corrected.end());
    EXPECT_GT(up[up.size() / 2], 3.0) << st.name;
    EXPECT_LT(std::abs(up_corrected[up_corrected.size() / 2]), 0.5) << st.name;
    std::printf("GEONET %s IF: fixes' up median %.2f m, with the per-satellite means off %.2f m\n", st.name.c_str(),
                up[up.size() / 2], up_corrected[up_corrected.size() / 2]);
    means.push_back(std::move(m));
  }
  int common = 0;
  for (const auto& [prn, value] : means[0])
    if (const auto it = means[1].find(prn); it != means[1].end()) {
      EXPECT_NEAR(value, it->second, 0.35) << "G" << prn;
      ++common;
    }
  EXPECT_GE(common, 6);
}

TEST(RinexPseudoranges, OptionsAreValidated) {
  PseudorangeModelOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.systems = "GX";
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.elevation_mask_deg = 95;
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.variance_m2 = 0;
  EXPECT_FALSE(o.validate().ok());
  EXPECT_EQ(textSystemCode('E'), 8);
  EXPECT_EQ(textSystemCode('C'), 32);
  EXPECT_EQ(textSystemCode('X'), 0);
}

}  // namespace
}  // namespace fixlag::gnss

namespace fixlag::gnss {
namespace {

// The shipped Berlin excerpt (u-blox, S1 C/N0 20-50 dBHz) through
// RinexEpochSource with every weighting off and on: each range's variance
// factor is 10^((ref - C/N0)/10) below the reference times 1/sin^2(el)
// (el at least 5 deg), computed here from the record's own C/N0 and
// elevation; the C/N0 mask leaves out exactly the ranges below it.
TEST(RinexPseudoranges, ElevationAndCn0WeightsAndMask) {
  const std::string dir = std::string(FIXLAG_TEST_DATA_DIR) + "/rinex/";
  RinexInput in;
  in.obs = dir + "berlin_excerpt.16o";
  in.nav = {dir + "brdc1580_berlin_excerpt.16n", dir + "brdc1580_berlin_excerpt.16g"};
  const auto read = [](const RinexInput& input) {
    auto source = RinexEpochSource::open(input);
    EXPECT_TRUE(source.ok()) << source.status().message();
    std::vector<PseudorangeRecord> all;
    Epoch e;
    while (source.ok() && (*source)->next(e) == io::ReadStatus::kOk)
      all.insert(all.end(), e.pseudoranges.begin(), e.pseudoranges.end());
    return all;
  };
  const std::vector<PseudorangeRecord> plain = read(in);
  ASSERT_GT(plain.size(), 300u);
  RinexInput weighted = in;
  weighted.model.elevation_weighting = true;
  weighted.model.cn0_weighting_reference_dbhz = 40;
  const std::vector<PseudorangeRecord> w = read(weighted);
  ASSERT_EQ(w.size(), plain.size());
  int below_reference = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const PseudorangeRecord& p = plain[i];
    ASSERT_EQ(w[i].satellite_id, p.satellite_id);
    EXPECT_EQ(w[i].pseudorange, p.pseudorange);
    EXPECT_DOUBLE_EQ(p.variance, in.model.variance_m2);
    const double s = std::sin(std::max(p.elevation_deg, 5.0) * M_PI / 180.0);
    const double cn0 = p.cn0_dbhz < 40 ? std::pow(10.0, (40 - p.cn0_dbhz) / 10) : 1.0;
    below_reference += p.cn0_dbhz < 40;
    EXPECT_NEAR(w[i].variance, p.variance * cn0 / (s * s), 1e-9 * w[i].variance) << i;
  }
  EXPECT_GT(below_reference, 50);
  RinexInput masked = in;
  masked.model.cn0_mask_dbhz = 30;
  const std::vector<PseudorangeRecord> m = read(masked);
  const auto kept = std::count_if(plain.begin(), plain.end(), [](const PseudorangeRecord& r) { return r.cn0_dbhz >= 30; });
  EXPECT_EQ(static_cast<long>(m.size()), kept);
  EXPECT_LT(m.size(), plain.size());
  for (const auto& r : m) EXPECT_GE(r.cn0_dbhz, 30);
  RinexInput bad = in;
  bad.model.cn0_weighting_reference_dbhz = -1;
  EXPECT_FALSE(RinexEpochSource::open(bad).ok());
}

}  // namespace
}  // namespace fixlag::gnss
