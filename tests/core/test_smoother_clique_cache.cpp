// Each clique keeps the sum of its own factors' information
// (SmootherOptions::cache_clique_information): re-eliminating a clique whose
// factors did not change adds that sum instead of every factor again. What
// must hold: the estimates are the same to the bit as with every factor
// summed anew, through re-weighting, relinearization and marginalization,
// while re-eliminated cliques take the cached sum; and a window of states
// with a bias each is solved as the batch smoother solves it.
#include <gtest/gtest.h>

#include <cmath>

#include "fixlag/core/key.hpp"
#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

// r = |p − beacon| + b − z on a [p; v] state (2-D) and a scalar bias b.
class BiasedRange final : public Factor {
 public:
  BiasedRange(Key state, Key bias, Eigen::Vector2d beacon, double z, RobustKernelPtr kernel)
      : Factor({state, bias}, NoiseModel::isotropic(1, 0.5), std::move(kernel)), beacon_(beacon), z_(z) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    const Eigen::Vector2d diff = Eigen::Map<const Eigen::Vector2d>(x[0]) - beacon_;
    const double rho = diff.norm();
    if (!(rho > 0)) return false;
    r[0] = rho + x[1][0] - z_;
    if (!J.empty()) {
      J[0].setZero(1, 4);
      J[0].leftCols(2) = (diff / rho).transpose();
      J[1](0, 0) = 1.0;
    }
    return true;
  }

 private:
  Eigen::Vector2d beacon_;
  double z_;
};

// r = uᵀp + b − z: the range's linear counterpart, which one Gauss-Newton
// step solves exactly.
class BiasedProjection final : public Factor {
 public:
  BiasedProjection(Key state, Key bias, Eigen::Vector2d u, double z)
      : Factor({state, bias}, NoiseModel::isotropic(1, 0.5)), u_(u.normalized()), z_(z) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r[0] = u_.dot(Eigen::Map<const Eigen::Vector2d>(x[0])) + x[1][0] - z_;
    if (!J.empty()) {
      J[0].setZero(1, 4);
      J[0].leftCols(2) = u_.transpose();
      J[1](0, 0) = 1.0;
    }
    return true;
  }

 private:
  Eigen::Vector2d u_;
  double z_;
};

Key stateKey(int k) { return symbol('x', static_cast<std::uint64_t>(k)); }
Key biasKey(int k) { return symbol('b', static_cast<std::uint64_t>(k)); }

// A vehicle circling five beacons; every seventh range is 20 σ late
// (linear: projections on the beacons' directions instead of ranges).
UpdateRequest epoch(int k, const RobustKernelPtr& kernel, bool linear = false) {
  UpdateRequest req;
  const double t = 0.2 * k;
  const Eigen::Vector2d p(30 * std::cos(0.05 * t), 30 * std::sin(0.05 * t));
  const Eigen::Vector2d v(-1.5 * std::sin(0.05 * t), 1.5 * std::cos(0.05 * t));
  const double bias = 3.0 + 0.01 * k;
  Eigen::VectorXd x0(4);
  x0 << p + Eigen::Vector2d(0.3, -0.2), v;
  req.addVector(stateKey(k), x0, t);
  req.addVector(biasKey(k), Eigen::VectorXd::Constant(1, 0.0), t);
  if (k == 0) {
    req.addFactor(std::make_shared<test::PriorFactor>(stateKey(0), x0, NoiseModel::isotropic(4, 10.0)));
    req.addFactor(std::make_shared<test::PriorFactor>(biasKey(0), Eigen::VectorXd::Zero(1), NoiseModel::isotropic(1, 100.0)));
  } else {
    req.addFactor(std::make_shared<test::CvFactor>(stateKey(k - 1), stateKey(k), 2, 0.2, 0.5));
    req.addFactor(std::make_shared<test::RandomWalk>(biasKey(k - 1), biasKey(k), 0.05));
  }
  const Eigen::Vector2d beacons[] = {{0, 100}, {100, 0}, {-80, -60}, {50, 90}, {-100, 10}};
  for (int i = 0; i < 5; ++i) {
    const int n = 5 * k + i;
    const double z = (p - beacons[i]).norm() + bias + 0.3 * std::sin(1.3 * n) + (n % 7 == 0 ? 10.0 : 0.0);
    if (linear)
      req.addFactor(std::make_shared<BiasedProjection>(stateKey(k), biasKey(k), beacons[i], beacons[i].normalized().dot(p) + bias + 0.3 * std::sin(1.3 * n)));
    else
      req.addFactor(std::make_shared<BiasedRange>(stateKey(k), biasKey(k), beacons[i], z, kernel));
  }
  return req;
}

TEST(SmootherCliqueCache, SameToTheBitAsSummingEveryFactor) {
  const auto kernel = std::make_shared<test::CauchyLike>();
  SmootherOptions on;
  on.lag = 8.0;  // 40 epochs
  on.reweight_threshold = 0.03;  // re-weight often: old ranges' cliques re-sum, the path above takes the cache
  SmootherOptions off = on;
  off.cache_clique_information = false;
  auto a = makeIncrementalSmoother(on).value();
  auto b = makeIncrementalSmoother(off).value();
  long reeliminated = 0, summed_on = 0, summed_off = 0, reweighted = 0, relinearized = 0;
  for (int k = 0; k < 150; ++k) {
    const UpdateRequest req = epoch(k, kernel);
    const UpdateResult ra = a->update(req), rb = b->update(req);
    ASSERT_TRUE(ra.ok()) << ra.message;
    ASSERT_TRUE(rb.ok()) << rb.message;
    ASSERT_EQ(ra.stats.cliques_reeliminated, rb.stats.cliques_reeliminated) << k;
    reeliminated += ra.stats.cliques_reeliminated;
    summed_on += ra.stats.cliques_summed;
    summed_off += rb.stats.cliques_summed;
    reweighted += ra.stats.factors_reweighted;
    relinearized += ra.stats.variables_relinearized;
    const int oldest = std::max(0, k - 39);
    for (int j = oldest; j <= k; ++j)
      for (Key key : {stateKey(j), biasKey(j)}) {
        const auto ea = a->estimate(key), eb = b->estimate(key);
        ASSERT_TRUE(ea && eb) << k << " " << keyToString(key);
        ASSERT_EQ(*ea, *eb) << "update " << k << ", " << keyToString(key);
      }
  }
  EXPECT_GT(reweighted, 300) << "the kernel must re-weight old ranges for the cache to be tested";
  EXPECT_GT(relinearized, 100);
  EXPECT_EQ(summed_off, reeliminated);
  // Measured 1,307 of 2,492: every update relinearizes about three states,
  // whose cliques and their neighbours' sum their factors anew.
  EXPECT_LT(summed_on, reeliminated * 7 / 10) << "re-eliminated cliques take their cached sum";
}

TEST(SmootherCliqueCache, AStateAndItsBiasSolveAsTheBatch) {
  SmootherOptions o;
  o.lag = 4.0;
  o.wildfire_threshold = 0;  // back-substitute the whole window
  auto inc = makeIncrementalSmoother(o).value();
  auto batch = test::batchFactory().make(o);
  for (int k = 0; k < 60; ++k) {
    const UpdateRequest req = epoch(k, nullptr, true);
    const UpdateResult ri = inc->update(req), rb = batch->update(req);
    ASSERT_TRUE(ri.ok()) << ri.message;
    ASSERT_TRUE(rb.ok()) << rb.message;
    const Eigen::VectorXd xi = *inc->estimate(stateKey(k)), xb = *batch->estimate(stateKey(k));
    EXPECT_LT((xi - xb).cwiseAbs().maxCoeff(), 1e-9) << k;
    EXPECT_NEAR((*inc->estimate(biasKey(k)))[0], (*batch->estimate(biasKey(k)))[0], 1e-9) << k;
  }
}

}  // namespace
}  // namespace fixlag
