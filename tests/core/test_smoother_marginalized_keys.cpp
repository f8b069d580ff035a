// A late factor on a variable that has left the window is told apart from a
// factor on a key that was never added, however long ago the variable left:
// kMarginalizedKey for the first, kInvalidRequest for the second, both
// refused with the smoother unchanged.
#include <gtest/gtest.h>

#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

class SmootherMarginalizedKeys : public ::testing::TestWithParam<test::SmootherFactory> {};

TEST_P(SmootherMarginalizedKeys, EveryMarginalizedKeyIsRememberedAsSuch) {
  SmootherOptions options;
  options.lag = 2.0;
  auto smoother = GetParam().make(options);
  const double dt = 0.1;
  // Far more epochs than a bounded memory of recent keys would hold, with
  // a second kind of per-epoch variable added only every third epoch (keys
  // with gaps, as per-measurement variables have).
  const int epochs = GetParam().name == "Batch" ? 3000 : 20000;
  for (int k = 0; k < epochs; ++k) {
    UpdateRequest req;
    const Key x = symbol('x', k);
    req.addVector(x, Eigen::VectorXd::Constant(1, k * dt), k * dt);
    if (k == 0)
      req.addFactor(std::make_shared<test::PriorFactor>(x, Eigen::VectorXd::Zero(1), NoiseModel::isotropic(1, 1.0)));
    else
      req.addFactor(std::make_shared<test::PositionFactor>(x, Eigen::VectorXd::Constant(1, k * dt), 1.0));
    if (k % 3 == 0) {
      const Key y = symbol('y', 3 * k + 1);
      req.addVector(y, Eigen::VectorXd::Constant(1, 0.0), k * dt);
      req.addFactor(std::make_shared<test::PositionFactor>(y, Eigen::VectorXd::Constant(1, 0.0), 1.0));
    }
    ASSERT_TRUE(smoother->update(req).ok()) << "epoch " << k;
  }
  const std::size_t factors = smoother->numFactors();
  auto lateFactorOn = [&](Key key) {
    UpdateRequest late;
    late.addFactor(std::make_shared<test::PositionFactor>(key, Eigen::VectorXd::Constant(1, 0.0), 1.0));
    return smoother->update(late);
  };
  for (Key old : {symbol('x', 0), symbol('x', 1), symbol('x', epochs / 2), symbol('y', 1), symbol('y', 3 * 3 + 1)}) {
    const UpdateResult r = lateFactorOn(old);
    EXPECT_EQ(r.status, UpdateStatus::kMarginalizedKey) << keyToString(old) << ": " << r.message;
    ASSERT_EQ(r.involved.size(), 1u);
    EXPECT_EQ(r.involved[0], old);
  }
  // Keys in the gaps of y, and keys past the newest, were never added.
  for (Key unknown : {symbol('y', 2), symbol('y', 3 * 3), symbol('x', epochs + 5), symbol('z', 0)}) {
    const UpdateResult r = lateFactorOn(unknown);
    EXPECT_EQ(r.status, UpdateStatus::kInvalidRequest) << keyToString(unknown) << ": " << r.message;
  }
  EXPECT_EQ(smoother->numFactors(), factors);
  EXPECT_TRUE(lateFactorOn(symbol('x', epochs - 1)).ok());
}

INSTANTIATE_TEST_SUITE_P(Smoothers, SmootherMarginalizedKeys,
                         ::testing::Values(test::incrementalFactory(), test::batchFactory()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace fixlag
