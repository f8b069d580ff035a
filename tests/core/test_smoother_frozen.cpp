// Below the relinearization horizon cliques are frozen: back-substitution
// no longer descends into them, so its work per update does not grow with
// the lag, and their exact solution is computed when asked for. On a linear
// problem (where linearization points do not matter) every estimate the
// smoother gives must equal the exact solution of the window, which a twin
// smoother that solves the whole window at every update (no horizon, no
// partial back-substitution) provides.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "fixlag/core/smoother.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

UpdateRequest epoch(int k, std::mt19937& rng, Eigen::Vector2d& truth) {
  std::normal_distribution<double> n01;
  const double dt = 0.5;
  const Key key = symbol('x', static_cast<std::uint64_t>(k));
  truth = test::cvTransition(1, dt) * truth + Eigen::Vector2d(0, 0.2 * n01(rng));
  UpdateRequest req;
  req.addVector(key, truth + Eigen::Vector2d(1.0, -0.3), k * dt);
  if (k == 0)
    req.addFactor(std::make_shared<test::PriorFactor>(key, truth, NoiseModel::isotropic(2, 1.0)));
  else
    req.addFactor(std::make_shared<test::CvFactor>(symbol('x', static_cast<std::uint64_t>(k - 1)), key, 1, dt, 0.5));
  req.addFactor(std::make_shared<test::PositionFactor>(key, Eigen::VectorXd::Constant(1, truth[0] + 0.3 * n01(rng)), 0.3));
  return req;
}

TEST(SmootherFrozen, EstimatesBelowTheHorizonAreExactWhenAskedFor) {
  SmootherOptions frozen;
  frozen.lag = 30.0;
  frozen.relinearize_horizon = 3.0;
  frozen.wildfire_threshold = 0.0;  // above the horizon: every clique, every update
  SmootherOptions exact = frozen;
  exact.relinearize_horizon = 0.0;
  auto a = makeIncrementalSmoother(frozen).value();
  auto b = makeIncrementalSmoother(exact).value();
  std::mt19937 rng_a(5), rng_b(5);
  Eigen::Vector2d truth_a(0, 1), truth_b(0, 1);
  int max_backsubstituted = 0;
  for (int k = 0; k < 200; ++k) {
    const UpdateResult ra = a->update(epoch(k, rng_a, truth_a));
    const UpdateResult rb = b->update(epoch(k, rng_b, truth_b));
    ASSERT_TRUE(ra.ok() && rb.ok()) << "epoch " << k;
    if (k > 100) max_backsubstituted = std::max(max_backsubstituted, ra.stats.cliques_backsubstituted);
    // Every other epoch, every estimate of the window; else one old one.
    if (k % 2 == 0) {
      const Values ea = a->estimates(), eb = b->estimates();
      ASSERT_EQ(ea.size(), eb.size());
      for (const auto& [key, e] : eb.entries())
        ASSERT_NEAR((ea.at(key) - e.value).norm(), 0.0, 1e-9) << "epoch " << k << " " << keyToString(key);
    } else if (k > 70) {
      const Key old = symbol('x', static_cast<std::uint64_t>(k - 55));
      ASSERT_NEAR((*a->estimate(old) - *b->estimate(old)).norm(), 0.0, 1e-9) << "epoch " << k;
    }
  }
  // 60 epochs in the window, 6 within the horizon: back-substitution stays
  // near the horizon (the newest cliques, plus what was re-eliminated).
  EXPECT_LE(max_backsubstituted, 10);
}

}  // namespace
}  // namespace fixlag
