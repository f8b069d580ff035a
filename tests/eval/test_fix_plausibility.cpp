// FixPlausibilityCheck against synthetic pseudoranges of a known position,
// and chiSquare3Quantile against the tabulated χ²₃ quantiles.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

#include "fixlag/eval/fix_plausibility.hpp"

namespace fixlag::eval {
namespace {

const Eigen::Vector3d kReceiver(3784500.0, 900280.0, 5037600.0);  // near Berlin, ECEF m
constexpr double kClock = 1234.5;                                   // m
constexpr double kSigma = 3.0;                                      // m

/// Ten satellites 20,200 km from the receiver above its horizon, ranges with white noise of kSigma.
std::vector<PseudorangeRecord> ranges(double time, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, kSigma);
  const Eigen::Vector3d up = kReceiver.normalized();
  const Eigen::Vector3d east = Eigen::Vector3d::UnitZ().cross(up).normalized(), north = up.cross(east);
  std::vector<PseudorangeRecord> out;
  for (int i = 0; i < 10; ++i) {
    const double az = 2.4 * i, el = 0.2 + 0.12 * i;
    const Eigen::Vector3d dir = std::cos(el) * (std::cos(az) * north + std::sin(az) * east) + std::sin(el) * up;
    const Eigen::Vector3d sat = kReceiver + 2.02e7 * dir;
    PseudorangeRecord r;
    r.time = time;
    r.satellite = {sat.x(), sat.y(), sat.z()};
    r.satellite_id = i + 1;
    r.variance = kSigma * kSigma;
    // PROBLEM.md's model: the geometric range plus the Sagnac term.
    const double sagnac = 7.2921151467e-5 / 299792458.0 * (sat.x() * kReceiver.y() - sat.y() * kReceiver.x());
    r.pseudorange = (sat - kReceiver).norm() + sagnac + kClock + noise(rng);
    out.push_back(r);
  }
  return out;
}

TEST(FixPlausibility, ChiSquareQuantileMatchesTheTable) {
  // Tabulated quantiles of χ² with 3 degrees of freedom.
  EXPECT_NEAR(chiSquare3Quantile(0.5), 2.365973884, 1e-8);
  EXPECT_NEAR(chiSquare3Quantile(0.95), 7.814727903, 1e-8);
  EXPECT_NEAR(chiSquare3Quantile(0.99), 11.34486673, 1e-7);
  EXPECT_NEAR(chiSquare3Quantile(0.999), 16.26623620, 1e-7);
}

TEST(FixPlausibility, JudgesByTheCovarianceAndTheDistance) {
  FixPlausibilityOptions o;
  o.interval_s = 0;        // every epoch
  o.screen_spread_m = 0;   // a fix at every check
  FixPlausibilityCheck check(o);
  const Eigen::Matrix3d tight = Eigen::Matrix3d::Identity();  // 1 m σ
  // At the receiver: plausible.
  auto out = check.check(0.0, ranges(0.0, 1), kReceiver, tight);
  EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kPlausible);
  EXPECT_LT(out.chi_square, chiSquare3Quantile(0.999));  // the fix is where its covariance says
  // 45 km off with a 1 m covariance: implausible, and the figures say why.
  const Eigen::Vector3d off = kReceiver + Eigen::Vector3d(30e3, -20e3, 27e3);
  out = check.check(0.1, ranges(0.1, 2), off, tight);
  EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kImplausible);
  EXPECT_NEAR(out.distance_m, (off - kReceiver).norm(), 30.0);
  EXPECT_GT(out.chi_square, 1e6);
  // The same estimate with a covariance that admits it (σ 100 km): plausible.
  out = check.check(0.2, ranges(0.2, 3), off, Eigen::Matrix3d::Identity() * 1e10);
  EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kPlausible);
  // 300 m off is far by a 1 m covariance but within min_distance_m: plausible.
  out = check.check(0.3, ranges(0.3, 4), kReceiver + Eigen::Vector3d(300, 0, 0), tight);
  EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kPlausible);
  // Without pseudoranges enough for a fix: not checked.
  std::vector<PseudorangeRecord> four = ranges(0.4, 5);
  four.resize(4);
  EXPECT_EQ(check.check(0.4, four, off, tight).verdict, FixPlausibilityCheck::Verdict::kNotChecked);
}

// The screen passes an estimate whose ranges agree with it without solving a
// fix (distance and chi-square stay 0), and sends one they do not agree with
// (spread by its error) to the fix.
TEST(FixPlausibility, TheScreenSolvesAFixOnlyWhereTheRangesDisagree) {
  FixPlausibilityOptions o;
  o.interval_s = 0;
  FixPlausibilityCheck check(o);
  const Eigen::Matrix3d tight = Eigen::Matrix3d::Identity();
  auto out = check.check(0.0, ranges(0.0, 1), kReceiver + Eigen::Vector3d(5, -3, 4), tight);
  EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kPlausible);
  EXPECT_EQ(out.distance_m, 0.0);  // no fix was solved
  // A clock far off shifts every line alike: still no fix.
  auto shifted = ranges(0.1, 2);
  for (auto& r : shifted) r.pseudorange += 3e5;
  out = check.check(0.1, shifted, kReceiver, tight);
  EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kPlausible);
  EXPECT_EQ(out.distance_m, 0.0);
  // 45 km off: the lines spread by kilometres, the fix is solved and judges.
  const Eigen::Vector3d off = kReceiver + Eigen::Vector3d(30e3, -20e3, 27e3);
  out = check.check(0.2, ranges(0.2, 3), off, tight);
  EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kImplausible);
  EXPECT_NEAR(out.distance_m, (off - kReceiver).norm(), 30.0);
  // 1 km off (beyond min_distance_m): spread by hundreds of metres, so solved too.
  out = check.check(0.3, ranges(0.3, 4), kReceiver + Eigen::Vector3d(600, -500, 600), tight);
  EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kImplausible);
  EXPECT_GT(out.distance_m, 900.0);
}

TEST(FixPlausibility, RestartIsDueAfterFailuresInARowAndChecksKeepTheirInterval) {
  FixPlausibilityOptions o;  // once a second, three in a row
  FixPlausibilityCheck check(o);
  const Eigen::Vector3d off = kReceiver + Eigen::Vector3d(0, 0, 5e4);
  const Eigen::Matrix3d tight = Eigen::Matrix3d::Identity();
  int checked = 0;
  for (int k = 0; k <= 20; ++k) {  // 10 Hz for 2 s: checks at 0, 1 and 2 s
    const double t = 0.1 * k;
    const auto out = check.check(t, ranges(t, 10 + k), off, tight);
    if (out.verdict == FixPlausibilityCheck::Verdict::kNotChecked) continue;
    EXPECT_EQ(out.verdict, FixPlausibilityCheck::Verdict::kImplausible) << "t=" << t;
    ++checked;
    EXPECT_EQ(check.restartDue(), checked >= 3) << "t=" << t;
  }
  EXPECT_EQ(checked, 3);
  // A plausible check ends the run of failures.
  EXPECT_EQ(check.check(3.0, ranges(3.0, 40), kReceiver, tight).verdict, FixPlausibilityCheck::Verdict::kPlausible);
  EXPECT_FALSE(check.restartDue());
  // Disabled: never checked.
  o.enabled = false;
  FixPlausibilityCheck off_check(o);
  EXPECT_EQ(off_check.check(0.0, ranges(0.0, 50), off, tight).verdict, FixPlausibilityCheck::Verdict::kNotChecked);
}

TEST(FixPlausibility, OptionsAreValidated) {
  FixPlausibilityOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.false_alarm_probability = 0;
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.failures_to_restart = 0;
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.interval_s = -1;
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.min_distance_m = std::nan("");
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.screen_spread_m = -1;
  EXPECT_FALSE(o.validate().ok());
}

}  // namespace
}  // namespace fixlag::eval
