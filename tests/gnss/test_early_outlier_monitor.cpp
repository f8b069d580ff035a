// The early-outlier monitor against its closed form: the share is an
// exponential moving average, so after n epochs of constant share c it is
// c + (s0 − c)(1 − α)^n, and the regime flips where that crosses the
// enter / leave thresholds.
#include "fixlag/gnss/early_outlier_monitor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace fixlag::gnss {
namespace {

// Ten residuals of which `early` are early outliers (> 3σ) and the rest late
// NLOS delays or inliers, none of them early by more than 3σ.
std::vector<double> epochWith(int early) {
  std::vector<double> e = {-0.2, -5.0, 0.4, -12.0, 2.9, -1.0, 0.0, -30.0, 1.5, -0.7};
  for (int i = 0; i < early; ++i) e[static_cast<std::size_t>(i)] = 3.5 + i;
  return e;
}

// Epochs until the share, from s0 under constant c, passes `threshold`.
int epochsToCross(double s0, double c, double alpha, double threshold) {
  return static_cast<int>(std::ceil(std::log((threshold - c) / (s0 - c)) / std::log(1.0 - alpha)));
}

TEST(EarlyOutlierMonitor, EntersAndLeavesTheCleanRegimeWhereTheClosedFormSays) {
  const EarlyOutlierMonitorOptions o;  // α 0.05, s0 0.05, enter 0.01, leave 0.02
  EarlyOutlierMonitor m(o);
  EXPECT_FALSE(m.clean());
  const int enter = epochsToCross(o.initial_share, 0.0, o.smoothing, o.enter_share);
  for (int n = 1; n <= enter; ++n) {
    m.addEpoch(epochWith(0));
    EXPECT_NEAR(m.share(), o.initial_share * std::pow(1 - o.smoothing, n), 1e-12);
    EXPECT_EQ(m.clean(), n == enter) << "epoch " << n;
  }
  // Between the thresholds the regime holds (hysteresis).
  const double s1 = m.share();
  const int leave = epochsToCross(s1, 0.1, o.smoothing, o.leave_share);
  for (int n = 1; n <= leave; ++n) {
    m.addEpoch(epochWith(1));  // 10 % early outliers
    EXPECT_NEAR(m.share(), 0.1 + (s1 - 0.1) * std::pow(1 - o.smoothing, n), 1e-12);
    EXPECT_EQ(m.clean(), n < leave) << "epoch " << n;
  }
  EXPECT_EQ(m.epochs(), static_cast<std::size_t>(enter + leave));
}

TEST(EarlyOutlierMonitor, IgnoresNonFiniteResidualsAndEmptyEpochs) {
  EarlyOutlierMonitor a, b;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> with_nan = epochWith(2);
  with_nan.push_back(nan);
  with_nan.push_back(std::numeric_limits<double>::infinity());
  a.addEpoch(with_nan);
  b.addEpoch(epochWith(2));
  EXPECT_DOUBLE_EQ(a.share(), b.share());
  a.addEpoch({});
  a.addEpoch({nan});
  EXPECT_DOUBLE_EQ(a.share(), b.share());
  EXPECT_EQ(a.epochs(), 1u);
}

TEST(EarlyOutlierMonitor, LateOutliersNeverCount) {
  EarlyOutlierMonitor m;
  for (int n = 0; n < 200; ++n) m.addEpoch({-50.0, -8.0, -4.0, -3.5, 0.1});
  EXPECT_LT(m.share(), 1e-5);
  EXPECT_TRUE(m.clean());
}

TEST(EarlyOutlierMonitor, EarlySpreadIsTheMovingRootMeanSquareOfEarlyInliers) {
  const EarlyOutlierMonitorOptions o;
  EarlyOutlierMonitor m(o);
  EXPECT_TRUE(std::isnan(m.earlySpread()));
  m.addEpoch({-4.0, -0.5});  // no early inlier: still unknown
  EXPECT_TRUE(std::isnan(m.earlySpread()));
  // Early inliers 0.3 and 0.4 (mean square 0.125); late ones and the early
  // outlier 7.0 do not count. The first epoch sets the average.
  m.addEpoch({0.3, 0.4, -2.0, 7.0});
  EXPECT_NEAR(m.earlySpread(), std::sqrt(0.125), 1e-12);
  double ms = 0.125;
  for (int n = 0; n < 20; ++n) {
    m.addEpoch({1.0, -0.1});
    ms += o.smoothing * (1.0 - ms);
    EXPECT_NEAR(m.earlySpread(), std::sqrt(ms), 1e-12);
  }
}

}  // namespace
}  // namespace fixlag::gnss
