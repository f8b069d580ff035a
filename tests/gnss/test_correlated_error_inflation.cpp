// CorrelatedErrorInflation against innovations drawn from known models:
// white noise is (almost) never inflated, a held bias is, by the factor the
// exponential average's closed form gives, and what every line shares (the
// clock, a drifting prediction) is not the lines' fault.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fixlag/gnss/correlated_error_inflation.hpp"

namespace fixlag::gnss {
namespace {

constexpr double kDt = 0.1;  // 10 Hz
constexpr int kLines = 12;

struct Drive {
  std::mt19937_64 rng{42};
  std::normal_distribution<double> unit{0.0, 1.0};
  std::vector<int> sats = std::vector<int>(kLines);
  std::vector<double> sigma = std::vector<double>(kLines), var = std::vector<double>(kLines);
  Drive() {
    for (int i = 0; i < kLines; ++i) {
      sats[i] = i + 1;
      sigma[i] = 0.5 + 0.1 * i;
      var[i] = sigma[i] * sigma[i];
    }
  }
  // Innovations: white noise of the reported σ, plus `bias` (in σ of the line), plus `common` m.
  std::vector<double> epoch(const std::vector<double>& bias, double common) {
    std::vector<double> r(kLines);
    for (int i = 0; i < kLines; ++i) r[i] = sigma[i] * (unit(rng) + bias[i]) + common;
    return r;
  }
};

TEST(CorrelatedErrorInflation, WhiteNoiseIsAlmostNeverInflated) {
  Drive d;
  CorrelatedErrorInflation c;
  long lines = 0;
  const std::vector<double> none(kLines, 0.0);
  for (int k = 0; k < 3000; ++k) {
    const auto& f = c.update(k * kDt, d.sats, d.epoch(none, 40.0 * std::sin(0.01 * k)), d.var);
    lines += kLines;
    for (double v : f) EXPECT_GE(v, 1.0);
  }
  // z² is χ²₁ under white noise: beyond the 99 % point about 1 % of the
  // time (the median removed makes the lines slightly dependent).
  EXPECT_LT(double(c.inflatedLines()) / double(lines), 0.02);
}

TEST(CorrelatedErrorInflation, HeldBiasIsInflatedByTheAveragesClosedForm) {
  Drive d;
  CorrelatedErrorOptions o;
  CorrelatedErrorInflation c(o);
  std::vector<double> bias(kLines, 0.0);
  const double b = 2.0;  // σ of line 3, held for 5 s (a multipath episode)
  bias[3] = b;
  std::vector<double> factor;
  for (int k = 0; k < 50; ++k) {
    const auto& f = c.update(k * kDt, d.sats, d.epoch(bias, 3.0), d.var);
    factor.push_back(f[3]);
  }
  // After 5 τ the average's variance under white noise is α/(2 − α) and its
  // mean is b (less the part of b the median took, at most b/kLines): z² ≈ b²(2 − α)/α.
  const double a = kDt / o.time_constant_s;
  const double expected = b * b * (2 - a) / a;
  EXPECT_GT(factor.back(), 0.5 * expected);
  EXPECT_LT(factor.back(), 1.6 * expected);
  // Not within the first time constant: a single large innovation is the kernel's.
  for (int k = 0; k < 9; ++k) EXPECT_EQ(factor[k], 1.0) << k;
}

TEST(CorrelatedErrorInflation, WhatEveryLineSharesIsNotInflated) {
  Drive d;
  CorrelatedErrorInflation c;
  // A prediction 1 m off projects onto each line differently: persistent
  // errors of ±1-2 σ on all lines at once.
  std::vector<double> bias(kLines);
  for (int i = 0; i < kLines; ++i) bias[i] = (i % 2 ? 1.0 : -1.0) * (1.0 + 0.1 * i);
  for (int k = 0; k < 100; ++k) c.update(k * kDt, d.sats, d.epoch(bias, 0.0), d.var);
  EXPECT_LT(c.inflatedLines(), 100 * kLines / 20) << "at most a few lines stand out of what all share";
}

TEST(CorrelatedErrorInflation, GapRestartsTheTrackAndBadOptionsAreRefused) {
  Drive d;
  CorrelatedErrorInflation c;
  std::vector<double> bias(kLines, 0.0);
  bias[0] = 3.0;
  for (int k = 0; k < 30; ++k) c.update(k * kDt, d.sats, d.epoch(bias, 0.0), d.var);
  EXPECT_GT(c.update(3.0, d.sats, d.epoch(bias, 0.0), d.var)[0], 1.0);
  // Seen again 5 s later: a fresh track, untested for one time constant.
  EXPECT_EQ(c.update(8.0, d.sats, d.epoch(bias, 0.0), d.var)[0], 1.0);
  // Fewer predicted lines than min_lines: nothing is tested.
  std::vector<double> few = d.epoch(bias, 0.0);
  for (int i = 3; i < kLines; ++i) few[i] = std::nan("");
  for (double f : c.update(8.1, d.sats, few, d.var)) EXPECT_EQ(f, 1.0);

  CorrelatedErrorOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.time_constant_s = 0;
  EXPECT_NE(o.validate().message().find("time_constant_s"), std::string::npos);
  o = {};
  o.threshold = std::nan("");
  EXPECT_NE(o.validate().message().find("threshold"), std::string::npos);
  o = {};
  o.min_lines = 1;
  EXPECT_NE(o.validate().message().find("min_lines"), std::string::npos);
}

}  // namespace
}  // namespace fixlag::gnss
