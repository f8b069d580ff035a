// SmootherOptions::iteration_horizon: an update's iterations after the first
// relinearize and re-weight only what is younger than the horizon; older
// work waits in its queue for the next update's first iteration. So a later
// iteration re-eliminates only the top of the tree, and nothing is lost: once
// the data stop coming, the window still reaches the robust optimum of its
// own graph, which the batch solver finds independently.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "fixlag/core/batch_solver.hpp"
#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

constexpr double kDt = 1.0;

// A 1-D constant-velocity chain with a Cauchy-like position measurement an
// epoch; every fifth one is off by 8 σ, so weights keep moving as the window
// settles.
UpdateRequest epoch(int k, std::mt19937& rng, Eigen::Vector2d& truth, const RobustKernelPtr& kernel) {
  std::normal_distribution<double> n01;
  const Key key = symbol('x', static_cast<std::uint64_t>(k));
  truth = test::cvTransition(1, kDt) * truth + Eigen::Vector2d(0, 0.3 * n01(rng));
  UpdateRequest req;
  req.addVector(key, truth + Eigen::Vector2d(0.5, -0.2), k * kDt);
  if (k == 0)
    req.addFactor(std::make_shared<test::PriorFactor>(key, truth, NoiseModel::isotropic(2, 1.0)));
  else
    req.addFactor(std::make_shared<test::CvFactor>(symbol('x', static_cast<std::uint64_t>(k - 1)), key, 1, kDt, 0.3));
  const double z = truth[0] + 0.5 * n01(rng) + (k % 5 == 2 ? 4.0 : 0.0);
  req.addFactor(std::make_shared<test::ComponentFactor>(key, 2, 0, z, 0.5, kernel));
  return req;
}

TEST(SmootherIterationHorizon, LaterIterationsReeliminateOnlyTheTopOfTheTree) {
  const auto kernel = std::make_shared<test::CauchyLike>(1.0);
  constexpr int kWindow = 30, kIterations = 5;
  constexpr double kHorizon = 2.0;
  int worst[2] = {0, 0};  // [without, with] the horizon: most cliques re-eliminated by one update
  for (const bool bounded : {false, true}) {
    SmootherOptions o;
    o.lag = kWindow * kDt;
    o.iterations = kIterations;
    o.reweight_threshold = 0.001;
    o.relinearize_threshold = 0.001;
    o.iteration_horizon = bounded ? kHorizon : 0.0;
    auto s = test::incrementalFactory().make(o);
    ASSERT_TRUE(s);
    std::mt19937 rng(11);
    Eigen::Vector2d truth(0, 1);
    for (int k = 0; k < 120; ++k) {
      const UpdateResult r = s->update(epoch(k, rng, truth, kernel));
      ASSERT_TRUE(r.ok()) << "epoch " << k << ": " << r.message;
      if (k > kWindow + 5) worst[bounded] = std::max(worst[bounded], r.stats.cliques_reeliminated);
    }
  }
  // The first iteration may reach the root from anywhere in the window (31
  // cliques); each later one only from the horizon's epochs (the horizon,
  // the epoch on its edge and the newest: 4 cliques).
  const int bound = (kWindow + 1) + (kIterations - 1) * (static_cast<int>(kHorizon / kDt) + 2);
  EXPECT_LE(worst[1], bound);
  EXPECT_GT(worst[0], bound) << "the test does not exercise the horizon: later iterations stay short without it";
}

TEST(SmootherIterationHorizon, DeferredWorkIsDoneByTheNextUpdates) {
  const auto kernel = std::make_shared<test::CauchyLike>(1.0);
  SmootherOptions o;
  o.lag = 100;  // nothing leaves: the window graph is the whole problem
  o.iterations = 3;
  o.reweight_threshold = 0;
  o.relinearize_threshold = 0;
  // Back-substitution stops where the solution moved less than this, so an
  // old variable whose re-weighting was deferred may not be visited again:
  // only the queue remembers it.
  o.wildfire_threshold = 1e-3;
  o.relinearize_horizon = 0;  // the whole window stays free
  o.iteration_horizon = 1.0;
  auto s = test::incrementalFactory().make(o);
  ASSERT_TRUE(s);
  std::mt19937 rng(4);
  Eigen::Vector2d truth(0, 1);
  for (int k = 0; k < 25; ++k) ASSERT_TRUE(s->update(epoch(k, rng, truth, kernel)).ok()) << "epoch " << k;
  // Updates without data: each one's first iteration takes what waited.
  for (int k = 0; k < 40; ++k) ASSERT_TRUE(s->update(UpdateRequest{}).ok()) << "empty update " << k;

  const FactorGraph window = s->windowGraph();
  Values solved = s->linearizationPoint();
  BatchSolverOptions bo;
  bo.relative_cost_tolerance = 0;
  bo.step_tolerance = 1e-12;
  bo.max_iterations = 200;
  const auto summary = solveBatch(window, solved, bo);
  ASSERT_TRUE(summary.success) << summary.message;
  const Values est = s->estimates();
  ASSERT_EQ(est.size(), solved.size());
  for (const auto& [key, entry] : est.entries())
    EXPECT_LT((entry.value - solved.at(key)).cwiseAbs().maxCoeff(), 1e-6) << keyToString(key);
}

TEST(SmootherIterationHorizon, OptionIsValidated) {
  SmootherOptions o;
  o.iteration_horizon = -1;
  EXPECT_FALSE(o.validate().ok());
  o.iteration_horizon = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(o.validate().ok());
  o.iteration_horizon = 0.5;
  EXPECT_TRUE(o.validate().ok());
}

}  // namespace
}  // namespace fixlag
