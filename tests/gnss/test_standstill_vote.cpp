// StandstillVote against pseudoranges drawn from a known static receiver:
// white noise, a per-epoch clock random walk, a Galileo ISB and NLOS
// delays (positive, repeated every epoch). The vote must find the receiver
// from a guess in the wrong place, where a least-squares fit of the same
// lines is pulled metres off; with too few clean satellites it must refuse.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <numbers>
#include <random>
#include <vector>

#include "fixlag/common/geodesy.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/gnss/standstill_vote.hpp"
#include "fixlag/io/data_reader.hpp"

namespace fixlag::gnss {
namespace {

const Eigen::Vector3d kReceiver(3783000.0, 899700.0, 5038500.0);  // Berlin, ECEF m

struct Sat {
  double az_deg, el_deg;
  Constellation system;
  double nlos_m;  ///< 0: clean
  double sigma;
};

Eigen::Vector3d satelliteAt(const Sat& s, double t) {
  const double az = (s.az_deg + 0.002 * t) * std::numbers::pi / 180, el = s.el_deg * std::numbers::pi / 180;
  const Eigen::Vector3d u_enu(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));
  return kReceiver + ecefToEnuRotation(kReceiver).transpose() * u_enu * 2.2e7;
}

/// The lines of `epochs` epochs at 10 Hz, one vector per epoch.
std::vector<std::vector<PseudorangeRecord>> draw(const std::vector<Sat>& sats, int epochs, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double isb_gal = 7.3;
  double clock = 1200.0, drift = 0.4;
  std::vector<std::vector<PseudorangeRecord>> out;
  for (int k = 0; k < epochs; ++k) {
    const double t = 0.1 * k;
    drift += 0.05 * n01(rng);
    clock += 0.1 * drift + 0.1 * n01(rng);
    std::vector<PseudorangeRecord> e;
    int id = 1;
    for (const Sat& s : sats) {
      PseudorangeRecord r;
      r.time = t;
      const Eigen::Vector3d p = satelliteAt(s, t);
      r.satellite = {p.x(), p.y(), p.z()};
      r.system = s.system;
      r.satellite_id = id++;
      r.variance = s.sigma * s.sigma;
      const double isb = s.system == Constellation::kGalileo ? isb_gal : 0.0;
      r.pseudorange = sagnacRange(p, kReceiver) + clock + isb + s.nlos_m * (1 + 0.05 * std::sin(t)) + s.sigma * n01(rng);
      e.push_back(r);
    }
    out.push_back(std::move(e));
  }
  return out;
}

double horizontalError(const Eigen::Vector3d& p) {
  return (ecefToEnuRotation(kReceiver) * (p - kReceiver)).head<2>().norm();
}

const std::vector<Sat> kCanyon = {
    {10, 70, Constellation::kGps, 0, 0.5},      {100, 55, Constellation::kGps, 0, 0.5},
    {200, 60, Constellation::kGps, 0, 0.5},     {300, 50, Constellation::kGps, 0, 0.6},
    {45, 40, Constellation::kGalileo, 0, 0.6},  {250, 65, Constellation::kGalileo, 0, 0.5},
    {160, 45, Constellation::kGalileo, 0, 0.6}, {80, 20, Constellation::kGps, 35.0, 4.0},
    {280, 25, Constellation::kGps, 48.0, 4.0},  {120, 30, Constellation::kGalileo, 27.0, 2.0},
    {330, 18, Constellation::kGalileo, 60.0, 5.0}, {190, 35, Constellation::kGps, 22.0, 1.5}};

TEST(StandstillVote, FindsTheReceiverUnderRepeatedNlosDelays) {
  StandstillVote vote;
  for (const auto& e : draw(kCanyon, 100, 3)) vote.add(e.front().time, e);
  EXPECT_EQ(vote.epochs(), 10);  // 10 s at 10 Hz taken every 1 s
  EXPECT_NEAR(vote.duration(), 9.9, 1e-9);
  // A guess 10 m off, as a canyon start's basin is.
  const Eigen::Vector3d guess = kReceiver + ecefToEnuRotation(kReceiver).transpose() * Eigen::Vector3d(8, -6, 4);
  const StandstillVoteResult r = vote.solve(guess);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_LT(horizontalError(r.position), 0.5);
  EXPECT_EQ(r.satellites, 12);
  EXPECT_EQ(r.unknowns, 5);
  EXPECT_EQ(r.inliers, 7);  // the clean ones
  EXPECT_LT(vote.cost(kReceiver), vote.cost(guess));

  // The same lines by least squares (Gauss-Newton, every epoch's clock and
  // one ISB free): the NLOS delays pull it metres off.
  Eigen::Vector3d p = guess;
  const auto epochs = draw(kCanyon, 100, 3);
  for (int it = 0; it < 10; ++it) {
    const int n_epochs = static_cast<int>(epochs.size()), dim = 4 + n_epochs;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
    for (int k = 0; k < n_epochs; ++k)
      for (const PseudorangeRecord& m : epochs[k]) {
        const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
        Eigen::Vector3d d;
        const double pred = sagnacRange(s, p, &d);
        Eigen::VectorXd J = Eigen::VectorXd::Zero(dim);
        J.head<3>() = d;
        J[3] = m.system == Constellation::kGalileo ? 1 : 0;
        J[4 + k] = 1;
        const double w = 1 / m.variance;
        // The clock and ISB are linear: solve them jointly from 0 each time.
        H += w * J * J.transpose();
        g += w * J * (m.pseudorange - pred);
      }
    H.topLeftCorner<3, 3>() += 1e-9 * Eigen::Matrix3d::Identity();
    const Eigen::VectorXd step = H.ldlt().solve(g);
    p += step.head<3>();
  }
  EXPECT_GT(horizontalError(p), 2.0) << "the test's NLOS delays must matter to least squares";
}

TEST(StandstillVote, RefusesWithoutRedundancyAmongTheCleanSatellites) {
  // Five clean satellites for five unknowns (position, clock, Galileo ISB).
  std::vector<Sat> sats = kCanyon;
  sats[1].nlos_m = 30;
  sats[6].nlos_m = 40;
  StandstillVote vote;
  for (const auto& e : draw(sats, 100, 5)) vote.add(e.front().time, e);
  const StandstillVoteResult r = vote.solve(kReceiver);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("too few inliers"), std::string::npos) << r.reason;
  EXPECT_EQ(r.unknowns, 5);
}

TEST(StandstillVote, SkipsBadLinesAndValidatesOptions) {
  StandstillVote vote;
  std::vector<PseudorangeRecord> e = draw(kCanyon, 1, 1).front();
  e[0].variance = 0;
  e[1].pseudorange = std::nan("");
  vote.add(0.0, e);
  std::vector<std::pair<int, double>> means;
  vote.cost(kReceiver, &means);
  EXPECT_EQ(means.size(), 10u);
  vote.reset();
  EXPECT_EQ(vote.epochs(), 0);
  EXPECT_FALSE(vote.solve(kReceiver).accepted);

  StandstillVoteOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.search_step_m = 0;
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.search_radius_m = 1000;
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.min_redundancy = -1;
  EXPECT_FALSE(o.validate().ok());
}

// The simulator's drives stand still for their first 15 s (the truth's
// point3 lines do not move until 15.2 s). Voted over 0-15 s from a guess
// 6 m off (the basin the smoother settled in before the vote), against the
// drive's truth: within 1.5 m horizontally (the canyon's multipath,
// correlated over seconds, leaves about a metre on deep-urban_s1).
TEST(StandstillVote, SimulatedDeepUrbanStandstillAgainstItsTruth) {
  const std::string base = std::string(FIXLAG_SHARED_DIR) + "/data/sim/";
  for (const char* drive : {"deep-urban_s1_consumer", "suburban_s1_consumer"}) {
    const std::string input = base + drive + "_Input.txt", gt = base + drive + "_GT.txt";
    if (!std::filesystem::exists(input) || !std::filesystem::exists(gt)) GTEST_SKIP() << "no " << input;
    std::ifstream t(gt);
    std::string tag;
    double time = 0;
    Eigen::Vector3d truth;
    t >> tag >> time >> truth.x() >> truth.y() >> truth.z();
    ASSERT_EQ(tag, "point3");
    io::DataReader reader(input);
    ASSERT_TRUE(reader.ok());
    StandstillVote vote;
    Epoch e;
    while (reader.nextEpoch(e) == io::ReadStatus::kOk && e.time < 15.0) vote.add(e.time, e.pseudoranges);
    const Eigen::Matrix3d enu_to_ecef = ecefToEnuRotation(truth).transpose();
    const StandstillVoteResult r = vote.solve(truth + enu_to_ecef * Eigen::Vector3d(-4.5, 4.0, 3.0));
    ASSERT_TRUE(r.accepted) << drive << ": " << r.reason;
    const Eigen::Vector3d enu = ecefToEnuRotation(truth) * (r.position - truth);
    EXPECT_LT(enu.head<2>().norm(), 1.5) << drive << ": " << enu.transpose();
  }
}

}  // namespace
}  // namespace fixlag::gnss
