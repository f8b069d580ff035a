// The Hatch filter against closed forms and samples of known noise: while
// the window fills, the smoothed code is the carrier plus the arc's mean
// code-minus-carrier; with the window full, white code noise of σ comes
// out with the exponential average's σ / sqrt(2W − 1); the arc restarts at
// a flagged loss of lock, an unflagged slip and a gap.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fixlag/gnss/carrier_smoothing.hpp"
#include "fixlag/gnss/signal_frequency.hpp"

namespace fixlag::gnss {
namespace {

// A satellite's range over time, a carrier with a constant ambiguity, a code with white noise.
struct Arc {
  std::vector<double> range, code, carrier;
};

Arc makeArc(int epochs, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  Arc a;
  for (int k = 0; k < epochs; ++k) {
    const double rho = 2.2e7 + 650.0 * k - 0.3 * k * k;
    a.range.push_back(rho);
    a.carrier.push_back(rho - 1234.56);
    a.code.push_back(rho + noise(rng));
  }
  return a;
}

TEST(CarrierSmoothing, WhileTheWindowFillsItIsTheCarrierPlusTheArcsMeanCodeMinusCarrier) {
  CarrierSmoother smoother({.window_s = 50 * 30.0});
  const Arc a = makeArc(40, 2.0, 1);
  double sum = 0;
  for (int k = 0; k < 40; ++k) {
    const double s = smoother.smooth('G', 5, 30.0 * k, a.code[k], a.carrier[k], false);
    sum += a.code[k] - a.carrier[k];
    EXPECT_NEAR(s, a.carrier[k] + sum / (k + 1), 1e-6) << "epoch " << k;
  }
  EXPECT_EQ(smoother.smoothed(), 39);
  EXPECT_EQ(smoother.restarts(), 0);
}

TEST(CarrierSmoothing, FullWindowLeavesTheExponentialAveragesNoise) {
  const int window = 20;
  const double sigma = 1.5;
  CarrierSmoother smoother({.window_s = window * 1.0});
  const Arc a = makeArc(6000, sigma, 7);
  double sq = 0;
  long n = 0;
  for (int k = 0; k < 6000; ++k) {
    const double s = smoother.smooth('E', 11, 1.0 * k, a.code[k], a.carrier[k], false);
    if (k >= 5 * window) {
      sq += (s - a.range[k]) * (s - a.range[k]);
      ++n;
    }
  }
  const double expected = sigma / std::sqrt(2.0 * window - 1.0);  // 0.24 m
  EXPECT_NEAR(std::sqrt(sq / n), expected, 0.15 * expected);
}

// A window in seconds is the same time constant at any rate: white code
// noise comes out with σ / sqrt(2 T/Δt − 1) at 1 Hz and at 5 Hz, and on an
// irregular 0.2/0.3 s spacing each step's weight is Δt / T (checked against
// the recursion written out with that weight).
TEST(CarrierSmoothing, WindowInSecondsHoldsItsTimeConstantAtEveryRate) {
  const double window_s = 20, sigma = 1.5;
  for (double dt : {1.0, 0.2}) {
    CarrierSmoother smoother({.window_s = window_s});
    const Arc a = makeArc(20000, sigma, 11);
    double sq = 0;
    long n = 0;
    for (int k = 0; k < 20000; ++k) {
      const double s = smoother.smooth('G', 3, dt * k, a.code[k], a.carrier[k], false);
      if (k * dt >= 5 * window_s) {
        sq += (s - a.range[k]) * (s - a.range[k]);
        ++n;
      }
    }
    const double expected = sigma / std::sqrt(2.0 * window_s / dt - 1.0);
    EXPECT_NEAR(std::sqrt(sq / n), expected, 0.15 * expected) << "dt " << dt;
  }
  CarrierSmoother smoother({.window_s = 2.0});
  const Arc a = makeArc(200, sigma, 5);
  double t = 0, expected = 0;
  for (int k = 0; k < 200; ++k) {
    const double dt = (k % 2) ? 0.3 : 0.2;
    if (k > 0) t += dt;
    const double s = smoother.smooth('R', 4, t, a.code[k], a.carrier[k], false);
    if (k == 0) {
      expected = a.code[0];
    } else {
      const double w = std::max(1.0 / (k + 1), dt / 2.0);  // filling: 1/k; then Δt / T
      expected = w * a.code[k] + (1 - w) * (expected + a.carrier[k] - a.carrier[k - 1]);
    }
    EXPECT_NEAR(s, expected, 1e-6) << "epoch " << k;
  }
}

TEST(CarrierSmoothing, RestartsAtLossOfLockSlipAndGap) {
  CarrierSmoother smoother({.window_s = 100, .max_gap_s = 60, .slip_threshold_m = 15});
  const Arc a = makeArc(60, 1.0, 3);
  // Epochs 0-19 one arc, 20 flagged loss of lock, 30 an unflagged slip of
  // 100 L1 cycles, 40 after a 90 s gap: each restarts with the raw code and
  // then averages from there.
  double t = 0, sum = 0;
  int start = 0;
  double slip = 0;
  for (int k = 0; k < 60; ++k) {
    t += (k == 40) ? 90.0 : 1.0;
    if (k == 30) slip = 100 * 299792458.0 / 1575.42e6;
    const double carrier = a.carrier[k] + slip;
    const bool restart = k == 20 || k == 30 || k == 40;
    const double s = smoother.smooth('G', 9, t, a.code[k], carrier, k == 20);
    if (restart) {
      start = k;
      sum = 0;
    }
    sum += a.code[k] - carrier;
    EXPECT_NEAR(s, carrier + sum / (k - start + 1), 1e-6) << "epoch " << k;
    if (restart) {
      EXPECT_DOUBLE_EQ(s, a.code[k]) << "epoch " << k;
    }
  }
  EXPECT_EQ(smoother.restarts(), 3);
}

TEST(CarrierSmoothing, WithoutACarrierOrWhenOffTheCodeIsKept) {
  CarrierSmoother off({.window_s = 0});
  EXPECT_DOUBLE_EQ(off.smooth('G', 1, 0, 2.1e7, 2.1e7 - 5, false), 2.1e7);
  EXPECT_DOUBLE_EQ(off.smooth('G', 1, 1, 2.1e7 + 3, 2.1e7 - 5, false), 2.1e7 + 3);
  CarrierSmoother on({.window_s = 10});
  on.smooth('G', 1, 0, 2.1e7, 2.1e7 - 5, false);
  EXPECT_DOUBLE_EQ(on.smooth('G', 1, 1, 2.1e7 + 1, std::nullopt, false), 2.1e7 + 1);
  // The carrier's return starts a new arc.
  EXPECT_DOUBLE_EQ(on.smooth('G', 1, 2, 2.1e7 + 2, 2.1e7 - 4, false), 2.1e7 + 2);
  // Satellites are kept apart.
  EXPECT_DOUBLE_EQ(on.smooth('R', 1, 3, 2.0e7, 2.0e7 + 7, false), 2.0e7);
}

TEST(CarrierSmoothing, OptionsAreValidated) {
  EXPECT_TRUE(CarrierSmoothingOptions{}.validate().ok());
  EXPECT_FALSE(CarrierSmoothingOptions{.window_s = -1}.validate().ok());
  EXPECT_FALSE(CarrierSmoothingOptions{.window_s = std::nan("")}.validate().ok());
  EXPECT_FALSE(CarrierSmoothingOptions{.window_s = INFINITY}.validate().ok());
  EXPECT_FALSE((CarrierSmoothingOptions{.window_s = 10, .max_gap_s = 0}.validate().ok()));
  EXPECT_FALSE((CarrierSmoothingOptions{.window_s = 10, .slip_threshold_m = std::nan("")}.validate().ok()));
}

TEST(CarrierSmoothing, WindowIsWrittenWithItsUnit) {
  EXPECT_DOUBLE_EQ(*parseSmoothingWindow("600s"), 600.0);
  EXPECT_DOUBLE_EQ(*parseSmoothingWindow("2.5s"), 2.5);
  EXPECT_DOUBLE_EQ(*parseSmoothingWindow("10min"), 600.0);
  EXPECT_DOUBLE_EQ(*parseSmoothingWindow("0"), 0.0);
  EXPECT_DOUBLE_EQ(*parseSmoothingWindow("0s"), 0.0);
  for (const std::string bad : {"20", "", "s", "-1s", "10 s", "10sec", "1e400s", "nans", "0x10s", "10m"}) {
    const Result<double> r = parseSmoothingWindow(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.status().message().find("600s or 10min"), std::string::npos);
    EXPECT_NE(r.status().message().find("'" + bad + "'"), std::string::npos);
  }
}

TEST(SignalFrequency, BandsOfEverySystem) {
  EXPECT_DOUBLE_EQ(*carrierFrequency('G', '1'), 1575.42e6);
  EXPECT_DOUBLE_EQ(*carrierFrequency('G', '2'), 1227.60e6);
  EXPECT_DOUBLE_EQ(*carrierFrequency('R', '1', -7), 1598.0625e6);
  EXPECT_DOUBLE_EQ(*carrierFrequency('R', '2', 6), 1248.625e6);
  EXPECT_DOUBLE_EQ(*carrierFrequency('E', '5'), 1176.45e6);
  EXPECT_DOUBLE_EQ(*carrierFrequency('C', '2'), 1561.098e6);
  // GLONASS's two bands keep the ratio 9/7 on every channel.
  for (int k = -7; k <= 6; ++k)
    EXPECT_NEAR(*carrierFrequency('R', '1', k) / *carrierFrequency('R', '2', k), 9.0 / 7.0, 1e-12);
  EXPECT_FALSE(carrierFrequency('G', '7'));
  EXPECT_FALSE(carrierFrequency('S', '1'));
}

}  // namespace
}  // namespace fixlag::gnss
