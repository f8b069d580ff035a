// The incremental smoother's work per update must not grow with the window:
// on a linear chain with no relinearization, the number of cliques
// re-eliminated per update is the same for lags of 10, 100 and 1000 epochs.
#include <gtest/gtest.h>

#include <algorithm>

#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

struct ChainRun {
  int max_cliques_late = 0;  // over the last 100 updates
  std::size_t window = 0;
};

ChainRun runChain(const test::SmootherFactory& factory, int lag, int epochs) {
  SmootherOptions opt;
  opt.lag = lag;
  opt.relinearize_threshold = 1e9;  // never relinearize
  opt.reweight_threshold = 1e9;
  auto s = factory.make(opt);
  ChainRun run;
  if (!s) return run;
  for (int k = 0; k < epochs; ++k) {
    const Key key = symbol('x', static_cast<std::uint64_t>(k));
    UpdateRequest req;
    req.addVector(key, Eigen::Vector2d(k, 1.0), k);
    if (k == 0)
      req.addFactor(std::make_shared<test::PriorFactor>(key, Eigen::Vector2d(0, 1), NoiseModel::isotropic(2, 1.0)));
    else
      req.addFactor(std::make_shared<test::CvFactor>(symbol('x', static_cast<std::uint64_t>(k - 1)), key, 1, 1.0, 0.1));
    req.addFactor(std::make_shared<test::PositionFactor>(key, Eigen::VectorXd::Constant(1, k + 0.1 * (k % 3)), 0.5));
    const UpdateResult r = s->update(req);
    EXPECT_TRUE(r.ok()) << "lag " << lag << " epoch " << k << ": " << r.message;
    if (!r.ok()) return run;
    if (k >= epochs - 100) run.max_cliques_late = std::max(run.max_cliques_late, r.stats.cliques_reeliminated);
    if (k >= lag) {
      EXPECT_EQ(s->numVariables(), static_cast<std::size_t>(lag + 1)) << "lag " << lag << " epoch " << k;
      EXPECT_EQ(r.stats.variables_in_window, lag + 1) << "lag " << lag << " epoch " << k;
    }
  }
  run.window = s->numVariables();
  return run;
}

TEST(SmootherBounded, CliquesReeliminatedDoNotGrowWithTheLag) {
  const auto factory = test::incrementalFactory();
  const ChainRun r10 = runChain(factory, 10, 1100);
  const ChainRun r100 = runChain(factory, 100, 1100);
  const ChainRun r1000 = runChain(factory, 1000, 1100);
  EXPECT_EQ(r10.window, 11u);
  EXPECT_EQ(r100.window, 101u);
  EXPECT_EQ(r1000.window, 1001u);
  EXPECT_GT(r10.max_cliques_late, 0);
  EXPECT_EQ(r100.max_cliques_late, r10.max_cliques_late);
  EXPECT_EQ(r1000.max_cliques_late, r10.max_cliques_late);
  // A chain's update touches the root and a clique or two below it.
  EXPECT_LE(r10.max_cliques_late, 4);
}

TEST(SmootherBounded, BatchSmootherWindowHoldsLagPlusOne) {
  // The batch oracle re-solves everything, but its window is the same.
  const ChainRun r = runChain(test::batchFactory(), 100, 300);
  EXPECT_EQ(r.window, 101u);
}

}  // namespace
}  // namespace fixlag
