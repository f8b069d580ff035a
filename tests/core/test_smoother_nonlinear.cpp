// Non-linear window: ranges to fixed beacons, constant-velocity motion. After
// each update (with a few Gauss-Newton iterations and full relinearization)
// the window estimate must be the optimum of the window's own graph
// (marginal priors included), found independently by the batch solver.
#include <gtest/gtest.h>

#include <random>

#include "fixlag/core/batch_solver.hpp"
#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

class SmootherNonlinear : public ::testing::TestWithParam<test::SmootherFactory> {};

TEST_P(SmootherNonlinear, WindowEqualsBatchSolveOfTheWindow) {
  constexpr int kD = 2;
  constexpr double kDt = 1.0, kQ = 0.05, kSigma = 0.3;
  SmootherOptions opt;
  opt.lag = 6.0;
  opt.iterations = 5;
  opt.relinearize_threshold = 0.0;  // relinearize everything: the window converges fully
  opt.wildfire_threshold = 0.0;
  auto smoother = GetParam().make(opt);
  ASSERT_TRUE(smoother) << GetParam().name << " smoother not available";

  const std::vector<Eigen::Vector2d> beacons{{0, 0}, {100, 0}, {0, 80}, {90, 100}};
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  const Eigen::MatrixXd F = test::cvTransition(kD, kDt);
  Eigen::Vector4d truth(20, 30, 1.5, 0.8);
  Eigen::VectorXd last_estimate = truth;
  double worst_error = 0;

  for (int k = 0; k < 40; ++k) {
    const Key key = symbol('x', static_cast<std::uint64_t>(k));
    if (k > 0) truth = F * truth + Eigen::Vector4d(0, 0, 0.2 * n01(rng), 0.2 * n01(rng));
    UpdateRequest req;
    Eigen::VectorXd initial = (F * last_estimate).eval();
    initial.head(2) += Eigen::Vector2d(1.0, -0.8);  // a poor guess
    req.addVector(key, initial, k * kDt);
    if (k == 0) {
      req.addFactor(std::make_shared<test::PriorFactor>(
          key, truth + Eigen::Vector4d(0.5, -0.5, 0.1, 0.1), NoiseModel::isotropic(4, 2.0)));
    } else {
      req.addFactor(std::make_shared<test::CvFactor>(symbol('x', static_cast<std::uint64_t>(k - 1)),
                                                     key, kD, kDt, kQ));
    }
    for (const auto& b : beacons)
      req.addFactor(std::make_shared<test::RangeFactor>(
          key, b, (truth.head(2) - b).norm() + kSigma * n01(rng), kSigma));

    const UpdateResult res = smoother->update(req);
    ASSERT_TRUE(res.ok()) << "epoch " << k << ": " << res.message;
    last_estimate = res.newest_estimate;

    // Independent optimum of the same window graph, from the smoother's own
    // linearization point.
    const FactorGraph window = smoother->windowGraph();
    Values solved = smoother->linearizationPoint();
    BatchSolverOptions bo;
    bo.relative_cost_tolerance = 0;
    bo.step_tolerance = 1e-12;
    const auto summary = solveBatch(window, solved, bo);
    ASSERT_TRUE(summary.success) << "epoch " << k << ": " << summary.message;
    const Values est = smoother->estimates();
    ASSERT_EQ(est.size(), solved.size());
    for (const auto& [wk, entry] : est.entries()) {
      const Eigen::VectorXd diff = entry.value - solved.at(wk);
      EXPECT_LT(diff.cwiseAbs().maxCoeff(), 1e-6)
          << "epoch " << k << " variable " << keyToString(wk) << ": smoother "
          << entry.value.transpose() << " batch " << solved.at(wk).transpose();
    }
    worst_error = std::max(worst_error, (res.newest_estimate.head(2) - truth.head(2)).norm());
  }
  // And the answer is a sensible one (4 ranges at 0.3 m).
  EXPECT_LT(worst_error, 2.0);
}

INSTANTIATE_TEST_SUITE_P(Smoothers, SmootherNonlinear,
                         ::testing::Values(test::incrementalFactory(), test::batchFactory()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace fixlag
