// Group delays (TGD) from broadcast navigation: the correction itself, the
// evidence that the Berlin receiver's ranges lack it (they differ from
// RTKLIB's processing of the same drive by c·TGD per satellite), and what it
// does to the accuracy on that drive.
#include "fixlag/gnss/group_delay.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "fixlag/common/constants.hpp"
#include "fixlag/io/load.hpp"
#include "fixlag/eval/run_output.hpp"
#include "run_test_util.hpp"

namespace fixlag::eval {
namespace {

const std::string kNav = FIXLAG_REPO_DATA_DIR "/brdc1580.16n";

PseudorangeRecord range(int id, Constellation system, double rho) {
  PseudorangeRecord r;
  r.satellite_id = id;
  r.system = system;
  r.pseudorange = rho;
  return r;
}

TEST(GroupDelay, SubtractsCTgdFromGpsRangesOnly) {
  gnss::GroupDelayCorrection c({{2, -2.0e-8}, {6, 4.2e-9}});
  Epoch e;
  e.pseudoranges = {range(2, Constellation::kGps, 2.1e7), range(6, Constellation::kGps, 2.2e7),
                    range(2, Constellation::kGlonass, 2.3e7), range(9, Constellation::kGps, 2.4e7)};
  EXPECT_EQ(c.apply(e), 2);
  EXPECT_DOUBLE_EQ(e.pseudoranges[0].pseudorange, 2.1e7 + kSpeedOfLight * 2.0e-8);  // a negative TGD lengthens
  EXPECT_DOUBLE_EQ(e.pseudoranges[1].pseudorange, 2.2e7 - kSpeedOfLight * 4.2e-9);
  EXPECT_EQ(e.pseudoranges[2].pseudorange, 2.3e7);  // GLONASS: no TGD in its message
  EXPECT_EQ(e.pseudoranges[3].pseudorange, 2.4e7);  // a GPS satellite the file does not list
  EXPECT_EQ(c.corrected(), 2);
  EXPECT_EQ(c.uncorrected(), 1);
}

TEST(GroupDelay, EachSatelliteGetsTheValueMostOfItsRecordsCarry) {
  std::vector<io::KeplerEphemeris> records(5);
  for (auto& r : records) r.prn = 14;
  records[0].orbit[22] = records[1].orbit[22] = records[3].orbit[22] = -9.3e-9;
  records[2].orbit[22] = -5.1e-9;
  records[4].prn = 3;
  records[4].orbit[22] = 1.9e-9;
  const gnss::GroupDelayCorrection c = gnss::GroupDelayCorrection::fromEphemerides(records);
  EXPECT_EQ(c.tgd().at(14), -9.3e-9);
  EXPECT_EQ(c.tgd().at(3), 1.9e-9);
  EXPECT_EQ(c.varying(), std::vector<int>{14});
}

TEST(GroupDelay, ANavigationFileThatCannotBeUsedIsAnErrorNamingIt) {
  std::string why;
  EXPECT_FALSE(gnss::GroupDelayCorrection::fromNavFile(test::berlinInput(), why));
  EXPECT_NE(why.find("Berlin_Potsdamer_Platz_Input.txt:1"), std::string::npos) << why;
  RunOptions o = test::berlinOptions("gnss-odo", "skew", 10);
  o.nav_path = test::berlinTruth();
  const RunResult r = run(o, test::registry());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("--nav"), std::string::npos) << r.error;
}

// Per GPS satellite, the median over the drive of (raw - RTKLIB) minus the
// same for PRN 12, which is tracked at every epoch: the epoch's clock
// difference cancels, what is left is the satellites' constant offset.
std::map<int, std::pair<double, int>> offsetsAgainstPrn12() {
  const Result<io::LoadedData> raw = io::loadFile(test::berlinInput());
  const Result<io::LoadedData> rtk = io::loadFile(FIXLAG_REPO_DATA_DIR "/Berlin_Potsdamer_Platz_RTK_Input.txt");
  if (!raw.ok() || !rtk.ok()) {
    ADD_FAILURE() << raw.status().message() << rtk.status().message();
    return {};
  }
  std::map<long, std::map<int, double>> rtk_by_time;  // ms -> PRN -> rho
  for (const auto& e : rtk->epochs)
    for (const auto& m : e.pseudoranges)
      if (m.system == Constellation::kGps) rtk_by_time[std::lround(e.time * 1e3)][m.satellite_id] = m.pseudorange;
  std::map<int, std::vector<double>> d;
  for (const auto& e : raw->epochs) {
    const auto it = rtk_by_time.find(std::lround(e.time * 1e3));
    if (it == rtk_by_time.end() || !it->second.count(12)) continue;
    double ref = 0;
    for (const auto& m : e.pseudoranges)
      if (m.system == Constellation::kGps && m.satellite_id == 12) ref = m.pseudorange - it->second.at(12);
    for (const auto& m : e.pseudoranges)
      if (m.system == Constellation::kGps && it->second.count(m.satellite_id))
        d[m.satellite_id].push_back(m.pseudorange - it->second.at(m.satellite_id) - ref);
  }
  std::map<int, std::pair<double, int>> out;
  for (auto& [prn, v] : d) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    out[prn] = {v[v.size() / 2], static_cast<int>(v.size())};
  }
  return out;
}

TEST(GroupDelay, BerlinReceiverRangesLackTheTgdThatRtklibApplied) {
  std::string why;
  const auto c = gnss::GroupDelayCorrection::fromNavFile(kNav, why);
  ASSERT_TRUE(c) << why;
  const auto offsets = offsetsAgainstPrn12();
  const double tgd12 = kSpeedOfLight * c->tgd().at(12);
  int checked = 0, large = 0;
  for (const auto& [prn, o] : offsets) {
    if (prn == 12 || o.second < 800) continue;  // satellites tracked through most of the drive
    const double expected = kSpeedOfLight * c->tgd().at(prn) - tgd12;
    EXPECT_NEAR(o.first, expected, 0.75) << "PRN " << prn;
    std::printf("PRN %2d: %4d ranges, raw - RTKLIB %6.2f m, c(TGD - TGD12) %6.2f m\n", prn, o.second, o.first, expected);
    large += std::abs(o.first) > 3.0;  // what an uncorrected file would not show
    ++checked;
  }
  EXPECT_GE(checked, 8);
  EXPECT_GE(large, 2);
}

TEST(GroupDelay, CorrectedBerlinRangesMeetTheAccuracyTargets) {
  // Issue 5's gnss-odo target: the best built-in kernel at lag 10 s reaches
  // a filtered 2D median of 6 m or less and a 3D RMSE of 10 m or less.
  RunOptions o = test::berlinOptions("gnss-odo", "skew", 0);
  o.max_epochs.reset();
  const RunResult plain = run(o, test::registry());
  o.nav_path = kNav;
  const RunResult corrected = run(o, test::registry());
  ASSERT_TRUE(plain.ok && corrected.ok) << plain.error << corrected.error;
  EXPECT_EQ(corrected.epochs_solved, 1372);
  ASSERT_TRUE(corrected.group_delay);
  EXPECT_EQ(corrected.group_delay->corrected, 11193);  // every GPS range (awk: system column 1)
  EXPECT_EQ(corrected.group_delay->uncorrected_gps, 0);
  const auto& p = plain.filtered_errors, &q = corrected.filtered_errors;
  ASSERT_TRUE(p.horizontal && q.horizontal && p.spatial && q.spatial);
  EXPECT_GT(p.horizontal->median, 6.5);  // without it the target is missed
  EXPECT_LE(q.horizontal->median, 6.0);
  EXPECT_LE(q.spatial->rmse, 10.0);
  EXPECT_LT(q.spatial->median, p.spatial->median);
  const nlohmann::json j = summaryJson(corrected);
  EXPECT_EQ(j["group_delay"]["corrected"].get<long>(), 11193);
  EXPECT_TRUE(summaryJson(plain)["group_delay"].is_null());
}

}  // namespace
}  // namespace fixlag::eval
