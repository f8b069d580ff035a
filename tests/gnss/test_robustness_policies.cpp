// The robustness policies one by one (start window, lock-in guard, skew
// adaptation) and the order chooseKernel() decides in: each is driven with
// made-up weights, residuals and times and checked against what its contract
// says must happen.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "fixlag/gnss/kernel_choice.hpp"
#include "fixlag/gnss/lock_in_guard.hpp"
#include "fixlag/gnss/skew_adaptation.hpp"
#include "fixlag/gnss/start_window.hpp"
#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"

namespace fixlag::gnss {
namespace {

KernelInstance kernel(const char* spec) {
  static const KernelRegistry registry = KernelRegistry::withBuiltins();
  auto k = registry.create(spec);
  EXPECT_TRUE(k.ok()) << k.status().message();
  return *k;
}

// ---------------------------------------------------------------- start window

TEST(StartWindow, ClosesStartWindowSecondsAfterTheFirstAcceptedEpochWithPseudoranges) {
  StartWindowOptions o;
  o.duration_s = 10.0;
  StartWindow w(o, kernel("dcs"), true);
  ASSERT_TRUE(w.applies());
  // Before anything was accepted, any time is the start.
  EXPECT_TRUE(w.open(1e6));
  w.accept(100.0, false);  // accepted, but without pseudoranges: not the origin
  EXPECT_FALSE(w.startTime().has_value());
  EXPECT_TRUE(w.open(500.0));
  w.accept(102.5, true);
  ASSERT_TRUE(w.startTime().has_value());
  EXPECT_EQ(*w.startTime(), 102.5);
  EXPECT_TRUE(w.open(102.5));
  EXPECT_TRUE(w.open(112.49));
  EXPECT_FALSE(w.open(112.5));  // [start, start + duration)
  EXPECT_FALSE(w.open(200.0));
  w.accept(300.0, true);  // later epochs do not move the origin
  EXPECT_EQ(*w.startTime(), 102.5);
  ASSERT_TRUE(w.proposal(105.0));
  EXPECT_EQ(w.proposal(105.0)->name(), "skew");
  EXPECT_EQ(w.proposal(113.0), nullptr);
}

TEST(StartWindow, OnlyReplacesKernelsThatCanLockIn) {
  const StartWindowOptions o;
  EXPECT_TRUE(StartWindow(o, kernel("cauchy"), true).applies());
  EXPECT_TRUE(StartWindow(o, kernel("switch"), true).applies());
  EXPECT_FALSE(StartWindow(o, kernel("l2"), true).applies());     // convex: one minimum
  EXPECT_FALSE(StartWindow(o, kernel("huber"), true).applies());  // convex
  EXPECT_FALSE(StartWindow(o, kernel("skew"), true).applies());   // already skew
  EXPECT_FALSE(StartWindow(o, kernel("cauchy"), false).applies());  // Cauchy initial fix
  StartWindowOptions none;
  none.duration_s = 0;
  StartWindow w(none, kernel("cauchy"), true);
  EXPECT_FALSE(w.applies());
  EXPECT_FALSE(w.open(0.0));
  EXPECT_EQ(w.proposal(0.0), nullptr);
}

TEST(StartWindow, ValidateSaysWhatToChange) {
  EXPECT_TRUE(StartWindowOptions{}.validate().ok());
  for (double bad : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    StartWindowOptions o;
    o.duration_s = bad;
    const Status s = o.validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("duration_s must be finite and >= 0"), std::string::npos) << s.message();
  }
}

// ---------------------------------------------------------------- lock-in guard

// One accepted epoch of `n` pseudoranges of which `down` are down-weighted
// (weight 0.1; the others 0.9), read back through a reader that knows them.
struct GuardDriver {
  LockInGuard guard;
  FactorId next = 1;
  std::vector<double> weights{0.0};  // by factor id
  explicit GuardDriver(LockInGuardOptions o, const char* k = "cauchy", double distance = 150.0)
      : guard(o, kernel(k), distance) {}
  void epoch(int n, int down, std::optional<double> fix_distance = std::nullopt) {
    std::vector<WatchedPseudorange> watched;
    for (int i = 0; i < n; ++i) {
      weights.push_back(i < down ? 0.1 : 0.9);
      watched.push_back({next++, 0});
    }
    guard.accept(watched, fix_distance, [this](const WatchedPseudorange& w) -> std::optional<double> {
      return weights.at(w.factor);
    });
  }
};

TEST(LockInGuard, EntersAboveItsShareAndLeavesBelowTheLeaveShare) {
  LockInGuardOptions o;
  o.delay_epochs = 0;  // read each epoch at once
  o.smoothing = 1.0;   // the share is the newest epoch's: no averaging to follow
  o.enter_share = 0.8;
  o.leave_share = 0.5;
  o.fix_interval_epochs = 0;
  GuardDriver d(o);
  ASSERT_TRUE(d.guard.active());
  d.epoch(10, 8);  // 0.8: not above
  EXPECT_FALSE(d.guard.recovering());
  EXPECT_EQ(d.guard.proposal(), nullptr);
  d.epoch(10, 9);  // 0.9 > 0.8: enters
  EXPECT_TRUE(d.guard.shareAlarm());
  EXPECT_TRUE(d.guard.recovering());
  ASSERT_NE(d.guard.proposal(), nullptr);
  // Convex (IRLS cannot stay stuck): ρ has non-negative second differences.
  const RobustKernelPtr k = d.guard.proposal();
  for (double e = -20; e <= 20; e += 0.25) EXPECT_GE(k->rho(e - 0.25) - 2 * k->rho(e) + k->rho(e + 0.25), -1e-12) << e;
  d.epoch(10, 6);  // 0.6: between leave and enter, stays
  EXPECT_TRUE(d.guard.recovering());
  d.epoch(10, 5);  // 0.5: not below
  EXPECT_TRUE(d.guard.recovering());
  d.epoch(10, 4);  // 0.4 < 0.5: leaves
  EXPECT_FALSE(d.guard.recovering());
  EXPECT_EQ(d.guard.proposal(), nullptr);
}

TEST(LockInGuard, ReadsWeightsDelayEpochsLateAndAveragesThem) {
  LockInGuardOptions o;
  o.delay_epochs = 3;
  o.smoothing = 0.5;
  o.fix_interval_epochs = 0;
  GuardDriver d(o);
  // Weights that change after the epoch was added: only the value read
  // delay_epochs epochs later counts.
  d.epoch(4, 4);
  for (FactorId id = 1; id <= 4; ++id) d.weights[id] = 0.9;  // refined: none down-weighted any more
  d.epoch(4, 4);
  d.epoch(4, 4);
  EXPECT_EQ(d.guard.downweightedShare(), 0.0);  // nothing read yet
  d.epoch(4, 4);  // reads epoch 1 (now 0 of 4 down)
  EXPECT_EQ(d.guard.downweightedShare(), 0.0);
  d.epoch(4, 4);  // reads epoch 2 (4 of 4): 0 + 0.5 (1 - 0)
  EXPECT_DOUBLE_EQ(d.guard.downweightedShare(), 0.5);
  d.epoch(4, 4);  // reads epoch 3: 0.5 + 0.5 (1 - 0.5)
  EXPECT_DOUBLE_EQ(d.guard.downweightedShare(), 0.75);
}

TEST(LockInGuard, DistanceAlarmOnTheMedianOfTheLastFixes) {
  LockInGuardOptions o;
  o.delay_epochs = 0;
  o.fix_samples = 3;
  GuardDriver d(o, "cauchy", 100.0);
  d.epoch(5, 0, 500.0);  // one sample: no median yet
  d.epoch(5, 0, 500.0);
  EXPECT_FALSE(d.guard.distanceAlarm());
  d.epoch(5, 0, 20.0);  // median of {500, 500, 20} = 500 > 100
  EXPECT_TRUE(d.guard.distanceAlarm());
  EXPECT_TRUE(d.guard.recovering());
  d.epoch(5, 0);  // epochs without a fix leave the samples alone
  EXPECT_TRUE(d.guard.distanceAlarm());
  d.epoch(5, 0, 60.0);  // {500, 20, 60}: 60, between 50 and 100: stays
  EXPECT_TRUE(d.guard.distanceAlarm());
  d.epoch(5, 0, 30.0);  // {20, 60, 30}: 30 < 50: leaves
  EXPECT_FALSE(d.guard.distanceAlarm());
  EXPECT_FALSE(d.guard.recovering());
}

TEST(LockInGuard, FixDueEveryIntervalEpochsFromTheFirst) {
  LockInGuardOptions o;
  o.fix_interval_epochs = 3;
  LockInGuard g(o, kernel("dcs"), 150.0);
  std::vector<bool> due;
  for (int i = 0; i < 7; ++i) due.push_back(g.fixDue());
  EXPECT_EQ(due, (std::vector<bool>{true, false, false, true, false, false, true}));
  o.fix_interval_epochs = 0;
  LockInGuard none(o, kernel("dcs"), 150.0);
  EXPECT_FALSE(none.fixDue());
}

TEST(LockInGuard, InactiveForConvexKernelsOrWhenDisabled) {
  LockInGuardOptions o;
  o.delay_epochs = 0;
  o.smoothing = 1.0;
  EXPECT_FALSE(mayLockIn(kernel("l2")));
  EXPECT_FALSE(mayLockIn(kernel("huber")));
  EXPECT_TRUE(mayLockIn(kernel("cauchy")));
  EXPECT_TRUE(mayLockIn(kernel("switch")));
  EXPECT_FALSE(mayLockIn(KernelInstance{}));  // plain least squares
  GuardDriver huber(o, "huber");
  EXPECT_FALSE(huber.guard.active());
  huber.epoch(10, 10);
  EXPECT_FALSE(huber.guard.recovering());
  EXPECT_FALSE(huber.guard.fixDue());
  o.enabled = false;
  GuardDriver off(o, "cauchy");
  off.epoch(10, 10);
  EXPECT_FALSE(off.guard.recovering());
}

TEST(LockInGuard, ValidateSaysWhatToChange) {
  EXPECT_TRUE(LockInGuardOptions{}.validate().ok());
  const auto message = [](auto change) {
    LockInGuardOptions o;
    change(o);
    const Status s = o.validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    return s.message();
  };
  EXPECT_NE(message([](auto& o) { o.leave_share = 0.9; }).find("leave_share <= enter_share"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.smoothing = 0; }).find("smoothing must be in (0, 1]"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.delay_epochs = -1; }).find("delay_epochs must be >= 0"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.fix_samples = 0; }).find("fix_samples must be >= 1"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.fix_distance_m = -5; }).find("fix_distance_m must be positive"),
            std::string::npos);
}

// ---------------------------------------------------------------- skew adaptation

std::vector<double> cleanEpoch(double early_inlier) {
  // NLOS-like: late ranges (negative) and small early ones, none early beyond 3σ.
  return {-5.0, -2.0, -0.5, early_inlier, early_inlier};
}

TEST(SkewAdaptation, CleanRegimeWidensTheEarlySideAndFitsTheLateSideToTheSpread) {
  SkewAdaptationOptions o;
  o.monitor.smoothing = 1.0;  // the share is the newest epoch's
  SkewAdaptation a(o, kernel("skew:early=1.0:late=0.5"));
  ASSERT_TRUE(a.active());
  EXPECT_FALSE(a.clean());  // not before the monitor has seen a clean epoch
  EXPECT_EQ(a.proposal(), nullptr);
  a.addResiduals(cleanEpoch(0.3));  // early spread 0.3
  ASSERT_TRUE(a.clean());
  const RobustKernelPtr k = a.proposal();
  ASSERT_NE(k, nullptr);
  // Late side min(0.5, 1.2 × 0.3 = 0.36) → 0.35 in steps of 0.05; early side 1 × 3.
  const RobustKernelPtr expected = makeSkewKernel(3.0, 0.35, 0.0);
  for (double e : {-4.0, -1.0, -0.2, 0.5, 2.0, 6.0}) EXPECT_DOUBLE_EQ(k->weight(e), expected->weight(e)) << e;
  EXPECT_EQ(a.proposal(), k);  // same spread: the cached kernel
}

TEST(SkewAdaptation, EarlyOutliersOrAWideSpreadEndTheCleanRegime) {
  SkewAdaptationOptions o;
  o.monitor.smoothing = 1.0;
  SkewAdaptation a(o, kernel("skew"));
  a.addResiduals(cleanEpoch(0.3));
  ASSERT_TRUE(a.clean());
  a.addResiduals({-5.0, 4.0, 6.0, 0.3, -1.0});  // symmetric faults: 2 of 5 early beyond 3σ
  EXPECT_FALSE(a.clean());
  EXPECT_EQ(a.proposal(), nullptr);
  a.addResiduals(cleanEpoch(0.3));
  EXPECT_TRUE(a.clean());
  // Early inliers as wide as σ says (spread 1 > max_early_spread 0.7): the
  // monitor is clean, but the regime is not (multipath early errors).
  SkewAdaptation wide(o, kernel("skew"));
  wide.addResiduals(cleanEpoch(1.0));
  EXPECT_TRUE(wide.monitor().clean());
  EXPECT_FALSE(wide.clean());
  EXPECT_EQ(wide.proposal(), nullptr);
}

TEST(SkewAdaptation, OnlySkewAdapts) {
  SkewAdaptationOptions o;
  o.monitor.smoothing = 1.0;
  for (const char* k : {"dcs", "cauchy", "l2", "switch"}) {
    SkewAdaptation a(o, kernel(k));
    EXPECT_FALSE(a.active()) << k;
    a.addResiduals(cleanEpoch(0.3));
    EXPECT_FALSE(a.clean()) << k;
  }
  o.enabled = false;
  EXPECT_FALSE(SkewAdaptation(o, kernel("skew")).active());
}

TEST(SkewAdaptation, ValidateSaysWhatToChange) {
  EXPECT_TRUE(SkewAdaptationOptions{}.validate().ok());
  SkewAdaptationOptions o;
  o.early_factor = 0;
  EXPECT_NE(o.validate().message().find("early_factor must be positive"), std::string::npos);
  o = {};
  o.monitor.enter_share = 0.5;  // above leave_share 0.02
  EXPECT_NE(o.validate().message().find("enter_share <= leave_share"), std::string::npos);
}

// ---------------------------------------------------------------- the decision

TEST(KernelChoice, RecoveryThenCleanRegimeThenStartWindowThenTheConfiguredKernel) {
  const RobustKernelPtr start = makeSkewKernel(), clean = makeSkewKernel(3.0, 0.35), recovery = makeSkewKernel(9, 9);
  const KernelInstance dcs = kernel("dcs");
  const KernelInstance sw = kernel("switch");
  struct Case {
    KernelProposals p;
    KernelRegime regime;
    RobustKernelPtr kernel;
  };
  const Case cases[] = {
      {{start, clean, recovery}, KernelRegime::kLockInRecovery, recovery},
      {{nullptr, nullptr, recovery}, KernelRegime::kLockInRecovery, recovery},
      {{start, clean, nullptr}, KernelRegime::kCleanRegime, clean},
      {{start, nullptr, nullptr}, KernelRegime::kStartWindow, start},
      {{nullptr, nullptr, nullptr}, KernelRegime::kConfigured, dcs.kernel},
  };
  for (const Case& c : cases) {
    const KernelDecision d = chooseKernel(dcs, c.p);
    EXPECT_EQ(d.regime, c.regime);
    EXPECT_EQ(d.kernel, c.kernel);
    EXPECT_FALSE(d.switched());
  }
  // A switch variable only when no policy proposes a kernel.
  const KernelDecision s = chooseKernel(sw, {});
  EXPECT_EQ(s.regime, KernelRegime::kSwitch);
  EXPECT_TRUE(s.switched());
  EXPECT_EQ(s.kernel, nullptr);
  EXPECT_EQ(chooseKernel(sw, {start, nullptr, nullptr}).regime, KernelRegime::kStartWindow);
  EXPECT_EQ(chooseKernel(sw, {nullptr, nullptr, recovery}).kernel, recovery);
  // Least squares configured: no kernel at all.
  EXPECT_EQ(chooseKernel(KernelInstance{}, {}).kernel, nullptr);
}

}  // namespace
}  // namespace fixlag::gnss
