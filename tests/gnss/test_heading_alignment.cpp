// fitHeading / fitConsistentHeading against tracks made from a known
// rotation and offset: exact without noise, the least-squares angle's
// closed-form σ under white noise (Monte Carlo), outliers re-weighted away,
// and a start whose GNSS side is bent refused until the stretch is past it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fixlag/gnss/heading_alignment.hpp"

namespace fixlag::gnss {
namespace {

using V2 = Eigen::Vector2d;

// A start from rest that bends: 0.5 a t² along x, then a left curve.
std::vector<V2> track(int n, double dt = 0.1) {
  std::vector<V2> p;
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    const double s = 0.5 * 1.5 * t * t;  // m along the path
    const double bend = 0.01 * s;        // rad, heading change along the path
    p.emplace_back(s * std::cos(bend), s * std::sin(bend));
  }
  return p;
}

V2 turn(const V2& a, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * a.x() - s * a.y(), s * a.x() + c * a.y()};
}

TEST(HeadingAlignment, NoiseFreeTrackGivesTheRotationAndOffset) {
  const std::vector<V2> dr = track(60);
  for (double angle : {-2.9, -1.0, 0.0, 0.4, 3.1}) {
    const V2 offset(3.0, -7.0);
    std::vector<V2> gnss;
    for (const V2& a : dr) gnss.push_back(turn(a, angle) + offset);
    const HeadingFit f = fitHeading(dr, gnss);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(std::remainder(f.angle - angle, 2 * M_PI), 0.0, 1e-9);
    EXPECT_NEAR((f.offset - offset).norm(), 0.0, 1e-8);
  }
}

TEST(HeadingAlignment, WhiteNoiseAngleErrorMatchesTheClosedFormSigma) {
  // With independent errors (correlated_epochs 1) the reported σ is the
  // least-squares one; the normalised errors of many draws have RMS ≈ 1.
  const std::vector<V2> dr = track(80);
  HeadingFitOptions o;
  o.correlated_epochs = 1.0;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double angle = 0.7;
  double sum2 = 0;
  const int trials = 400;
  for (int i = 0; i < trials; ++i) {
    std::vector<V2> gnss;
    for (const V2& a : dr) gnss.push_back(turn(a, angle) + V2(noise(rng), noise(rng)));
    const HeadingFit f = fitHeading(dr, gnss, o);
    ASSERT_TRUE(f.ok);
    const double z = std::remainder(f.angle - angle, 2 * M_PI) / f.sigma;
    sum2 += z * z;
  }
  const double rms = std::sqrt(sum2 / trials);
  EXPECT_GT(rms, 0.8);
  EXPECT_LT(rms, 1.25);
}

TEST(HeadingAlignment, OutliersAreReweightedAway) {
  const std::vector<V2> dr = track(80);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.5);
  const double angle = -1.2;
  std::vector<V2> gnss;
  for (std::size_t k = 0; k < dr.size(); ++k) {
    V2 g = turn(dr[k], angle) + V2(noise(rng), noise(rng));
    if (k >= 56 && k % 3 == 0) g += turn(V2(0.0, 25.0), angle);  // 1 in 3 of the last epochs 25 m off (NLOS)
    gnss.push_back(g);
  }
  HeadingFitOptions plain;
  plain.iterations = 0;
  const HeadingFit ls = fitHeading(dr, gnss, plain);
  const HeadingFit robust = fitHeading(dr, gnss);
  ASSERT_TRUE(ls.ok);
  ASSERT_TRUE(robust.ok);
  const double ls_err = std::abs(std::remainder(ls.angle - angle, 2 * M_PI));
  const double robust_err = std::abs(std::remainder(robust.angle - angle, 2 * M_PI));
  EXPECT_GT(ls_err, 0.05);
  EXPECT_LT(robust_err, 0.02);
  EXPECT_LT(robust_err, ls_err / 3);
}

TEST(HeadingAlignment, TooFewOrTooCloseIsNotAFit) {
  EXPECT_FALSE(fitHeading({V2(0, 0), V2(1, 0)}, {V2(0, 0), V2(1, 0)}).ok);
  const std::vector<V2> still(20, V2(1.0, 1.0));
  EXPECT_FALSE(fitHeading(still, still).ok);
  std::vector<V2> dr = track(20), gnss = dr;
  gnss.pop_back();
  EXPECT_FALSE(fitHeading(dr, gnss).ok);
  gnss = dr;
  gnss[3].x() = std::nan("");
  EXPECT_FALSE(fitHeading(dr, gnss).ok);
}

TEST(HeadingAlignment, BentStartIsRefusedUntilTheStretchIsPastIt) {
  // The GNSS side starts 6 m off across the path, the offset dying out over
  // the first 8 m (a standstill settled off, pulled out once moving).
  const std::vector<V2> dr = track(140);  // ~147 m
  const double angle = 2.0;
  std::vector<V2> gnss;
  for (const V2& a : dr) {
    const double s = a.norm();
    const double bias = s < 8.0 ? 6.0 * (1.0 - s / 8.0) : 0.0;
    gnss.push_back(turn(a + V2(0.0, bias), angle));
  }
  const double baseline = 15.0, tolerance = 0.1;
  // Over the first baseline the whole fit is far off, and the halves disagree.
  std::size_t k = 0;
  while (dr[k].norm() < baseline) ++k;
  const std::vector<V2> dr0(dr.begin(), dr.begin() + static_cast<std::ptrdiff_t>(k) + 1),
      g0(gnss.begin(), gnss.begin() + static_cast<std::ptrdiff_t>(k) + 1);
  const HeadingFit whole = fitHeading(dr0, g0);
  ASSERT_TRUE(whole.ok);
  EXPECT_GT(std::abs(std::remainder(whole.angle - angle, 2 * M_PI)), 0.15);
  EXPECT_FALSE(fitConsistentHeading(dr0, g0, baseline, tolerance).ok);
  // Growing the track epoch by epoch: the first consistent fit is close.
  for (std::size_t n = k + 1; n <= dr.size(); ++n) {
    const std::vector<V2> a(dr.begin(), dr.begin() + static_cast<std::ptrdiff_t>(n)),
        b(gnss.begin(), gnss.begin() + static_cast<std::ptrdiff_t>(n));
    const HeadingFit f = fitConsistentHeading(a, b, baseline, tolerance);
    if (!f.ok) continue;
    EXPECT_LT(std::abs(std::remainder(f.angle - angle, 2 * M_PI)), 0.05) << "at " << dr[n - 1].norm() << " m";
    return;
  }
  FAIL() << "never consistent";
}

}  // namespace
}  // namespace fixlag::gnss
