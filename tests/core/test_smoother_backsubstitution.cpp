// Partial back-substitution and the re-weighting trigger. The incremental
// smoother skips old cliques whose separator barely moved; what it skips must
// stay bounded by the threshold however many small moves add up (checked
// against the batch smoother, which solves the window exactly), a kernel
// whose weight never changes is never re-weighted, and a relinearization
// horizon keeps the checks to the newest part of the window.
#include <gtest/gtest.h>

#include <cmath>

#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

// e²/2 inside k, k(|e| − k/2) beyond: convex, so the window has one IRLS fixed point.
class HuberLike final : public RobustKernel {
 public:
  explicit HuberLike(double k) : k_(k) {}
  double rho(double e) const override {
    return std::abs(e) <= k_ ? 0.5 * e * e : k_ * (std::abs(e) - 0.5 * k_);
  }
  double derivative(double e) const override { return std::abs(e) <= k_ ? e : std::copysign(k_, e); }
  double weight(double e) const override { return std::abs(e) <= k_ ? 1.0 : k_ / std::abs(e); }
  std::string name() const override { return "huber-like"; }

 private:
  double k_;
};

Key key(int k) { return symbol('x', static_cast<std::uint64_t>(k)); }

// One epoch of a scalar random walk measured along an accelerating ramp, so
// that every new measurement drags all older estimates a little further the
// same way: the case where per-update changes below the threshold add up.
UpdateRequest epoch(int k, RobustKernelPtr kernel = nullptr) {
  UpdateRequest req;
  const double z = 0.002 * k * k;
  req.addVector(key(k), Eigen::VectorXd::Constant(1, z), k);
  if (k == 0)
    req.addFactor(std::make_shared<test::PriorFactor>(key(0), Eigen::VectorXd::Zero(1), NoiseModel::isotropic(1, 10.0)));
  else
    req.addFactor(std::make_shared<test::RandomWalk>(key(k - 1), key(k), 0.3));
  req.addFactor(std::make_shared<test::ScalarMeasurement>(key(k), z + 0.5 * std::sin(1.7 * k), 1.0, kernel));
  return req;
}

TEST(SmootherBacksubstitution, StalenessStaysBoundedByTheThreshold) {
  const double threshold = 0.05;
  SmootherOptions o;
  o.lag = 60;
  o.wildfire_threshold = threshold;
  auto incremental = test::incrementalFactory().make(o);
  auto batch = test::batchFactory().make(o);
  ASSERT_TRUE(incremental && batch);
  double worst = 0;
  int skipped = 0;
  for (int k = 0; k < 400; ++k) {
    const UpdateResult ri = incremental->update(epoch(k));
    const UpdateResult rb = batch->update(epoch(k));
    ASSERT_TRUE(ri.ok() && rb.ok()) << ri.message << rb.message;
    EXPECT_NEAR(ri.newest_estimate[0], rb.newest_estimate[0], 1e-9) << "epoch " << k;  // the root is exact
    skipped += static_cast<int>(incremental->numVariables()) - ri.stats.cliques_backsubstituted;
    const Values exact = batch->estimates();
    for (int j = std::max(0, k - 60); j <= k; ++j) {
      const auto a = incremental->estimate(key(j));
      const Values::Entry* b = exact.find(key(j));
      if (!a || !b) continue;
      worst = std::max(worst, std::abs((*a)[0] - b->value[0]));
    }
  }
  EXPECT_GT(skipped, 0) << "no clique was ever skipped: the test shows nothing";
  // A skipped clique is solved with a parent value within the threshold of
  // the current one, so down the chain the error is at most
  // threshold · G/(1 − G) for the conditionals' gain G (about 0.75 here).
  EXPECT_LT(worst, 4 * threshold) << "worst " << worst;
}

TEST(SmootherBacksubstitution, ConstantWeightKernelsAreNeverChecked) {
  for (const bool constant : {true, false}) {
    SmootherOptions o;
    o.lag = 30;
    auto s = test::incrementalFactory().make(o);
    ASSERT_TRUE(s);
    const RobustKernelPtr kernel = constant ? RobustKernelPtr(std::make_shared<QuadraticKernel>())
                                            : RobustKernelPtr(std::make_shared<test::CauchyLike>(1.0));
    long checked = 0;
    for (int k = 0; k < 100; ++k) {
      const UpdateResult r = s->update(epoch(k, kernel));
      ASSERT_TRUE(r.ok()) << r.message;
      checked += r.stats.weights_checked;
    }
    if (constant) {
      EXPECT_EQ(checked, 0);
    } else {
      EXPECT_GT(checked, 0);
    }
  }
}

TEST(SmootherBacksubstitution, HorizonKeepsChecksToTheNewestEpochs) {
  const auto kernel = std::make_shared<test::CauchyLike>(1.0);
  int max_cliques[2] = {0, 0};
  for (const int horizon : {0, 3}) {
    SmootherOptions o;
    o.lag = 30;
    o.wildfire_threshold = 0;  // visit every clique, so that only the horizon limits the checks
    o.reweight_threshold = 0.01;
    o.relinearize_horizon = horizon;
    auto s = test::incrementalFactory().make(o);
    ASSERT_TRUE(s);
    for (int k = 0; k < 100; ++k) {
      const UpdateResult r = s->update(epoch(k, kernel));
      ASSERT_TRUE(r.ok()) << r.message;
      // One robust factor an epoch; with the horizon only epochs k-3..k are checked.
      if (horizon > 0) {
        EXPECT_LE(r.stats.weights_checked, 4) << "epoch " << k;
      }
      if (k > 40) max_cliques[horizon > 0] = std::max(max_cliques[horizon > 0], r.stats.cliques_reeliminated);
    }
  }
  // Re-weighting an epoch re-eliminates its path to the root: within the
  // horizon (plus the epoch checked by the previous update and the new one),
  // against most of the window without it.
  EXPECT_LE(max_cliques[1], 6);
  EXPECT_GT(max_cliques[0], 10);
}

// An outlier on a Huber kernel (k = 1): x has a prior N(0, 1) and the
// measurement 10, so x = 1 and the outlier's residual is −9 (weight 1/9).
// A second measurement −2 moves x to −0.5 (closed form: the Huber gradient
// is saturated at −1, so x + (x + 2) − 1 = 0), where the outlier's weight is
// 1/10.5: a weight change of only 0.016, but a change of w·e, the outlier's
// pull in the normal equations, of 0.17. Keeping the stale weight would give
// x = −0.42; the re-weighting trigger must see it.
TEST(SmootherBacksubstitution, ReweightsAnOutlierWhosePullChanged) {
  SmootherOptions o;
  o.lag = 100;
  o.iterations = 2;  // the second iteration takes the re-weight the first one's step triggers
  auto s = test::incrementalFactory().make(o);
  ASSERT_TRUE(s);
  const auto kernel = std::make_shared<HuberLike>(1.0);
  UpdateRequest first;
  first.addVector(key(0), Eigen::VectorXd::Constant(1, 1.0), 0);
  first.addFactor(std::make_shared<test::PriorFactor>(key(0), Eigen::VectorXd::Zero(1), NoiseModel::isotropic(1, 1.0)));
  first.addFactor(std::make_shared<test::ScalarMeasurement>(key(0), 10.0, 1.0, kernel));
  const UpdateResult r1 = s->update(first);
  ASSERT_TRUE(r1.ok()) << r1.message;
  ASSERT_NEAR(r1.newest_estimate[0], 1.0, 1e-9);
  UpdateRequest second;
  second.addFactor(std::make_shared<test::ScalarMeasurement>(key(0), -2.0, 1.0));
  const UpdateResult r2 = s->update(second);
  ASSERT_TRUE(r2.ok()) << r2.message;
  EXPECT_GE(r2.stats.factors_reweighted, 1);
  const auto x = s->estimate(key(0));
  ASSERT_TRUE(x);
  // The first iteration solves with the stale weight 1/9: x = (−2 + 10/9)/(2 + 1/9)
  // = −0.4211; the re-weighted second one with w = 1/10.421 from there:
  // x = (−2 + 10 w)/(2 + w) = −0.4964 (IRLS converges towards −0.5).
  const double stale = (-2 + 10.0 / 9) / (2 + 1.0 / 9);
  const double w = 1 / (10 - stale);
  EXPECT_NEAR((*x)[0], (-2 + 10 * w) / (2 + w), 1e-9) << "a stale weight leaves x at " << stale;
}

}  // namespace
}  // namespace fixlag
