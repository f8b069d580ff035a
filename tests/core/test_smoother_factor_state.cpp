// Smoother::factorState: every request factor still in the window answers
// with the state of the factor evaluated directly at the smoother's
// estimates; any other id (one that left the window, one never handed out,
// or an internal one such as a marginal prior's) answers nothing or a
// finite state, and never reads or writes out of bounds.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

class SmootherFactorState : public ::testing::TestWithParam<test::SmootherFactory> {};

TEST_P(SmootherFactorState, EveryWindowFactorIncludingMarginalPriors) {
  SmootherOptions opt;
  opt.lag = 3.0;
  auto smoother = GetParam().make(opt);
  ASSERT_TRUE(smoother);
  constexpr int kD = 1;
  std::vector<std::pair<FactorId, FactorPtr>> handed_out;
  for (int k = 0; k < 20; ++k) {
    const Key key = symbol('x', static_cast<std::uint64_t>(k));
    UpdateRequest req;
    Eigen::VectorXd guess = Eigen::VectorXd::Constant(2 * kD, 0.1 * k);
    req.addVector(key, guess, k * 1.0);
    if (k == 0) {
      req.addFactor(std::make_shared<test::PriorFactor>(key, Eigen::VectorXd::Zero(2 * kD),
                                                        NoiseModel::isotropic(2 * kD, 1.0)));
    } else {
      req.addFactor(std::make_shared<test::CvFactor>(symbol('x', static_cast<std::uint64_t>(k - 1)), key, kD,
                                                     1.0, 0.5));
    }
    req.addFactor(std::make_shared<test::PositionFactor>(key, Eigen::VectorXd::Constant(kD, 0.3 * k), 0.6));
    const UpdateResult res = smoother->update(req);
    ASSERT_TRUE(res.ok()) << res.message;
    ASSERT_EQ(res.factor_ids.size(), req.factors.size());
    for (std::size_t i = 0; i < req.factors.size(); ++i) handed_out.emplace_back(res.factor_ids[i], req.factors[i]);
  }
  ASSERT_FALSE(smoother->marginalPriors().empty()) << "the chain should have left marginal priors";

  // Independent: each request factor still in the window, evaluated at the
  // window's estimates.
  const Values est = smoother->estimates();
  const FactorGraph window = smoother->windowGraph();
  std::size_t in_window = 0;
  for (const auto& [id, f] : handed_out) {
    const bool present = std::find(window.begin(), window.end(), f) != window.end();
    const auto s = smoother->factorState(id);
    ASSERT_EQ(s.has_value(), present) << "factor " << id;
    if (!present) continue;
    ++in_window;
    std::vector<const double*> x;
    for (Key k : f->keys()) x.push_back(est.at(k).data());
    Eigen::VectorXd e(f->residualDim());
    ASSERT_TRUE(f->whitened(x, e, {}));
    EXPECT_NEAR(s->whitened_norm, e.norm(), 1e-9 * (1 + e.norm())) << "factor " << id;
  }
  EXPECT_GT(in_window, 0u);
  EXPECT_LT(in_window, handed_out.size()) << "some factors should have left the window";

  // Every other id: nothing, or a finite state (a marginal prior's).
  for (FactorId id = 0; id < 500; ++id) {
    if (const auto s = smoother->factorState(id)) {
      EXPECT_TRUE(std::isfinite(s->whitened_norm)) << "factor " << id;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Smoothers, SmootherFactorState,
                         ::testing::Values(test::incrementalFactory(), test::batchFactory()),
                         [](const ::testing::TestParamInfo<test::SmootherFactory>& info) { return info.param.name; });

}  // namespace
}  // namespace fixlag
