#include "fixlag/factors/prior_factor.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "factor_test_util.hpp"
#include "fixlag/factors/gnss_state.hpp"

namespace fixlag {
namespace {

TEST(PriorFactor, FullVariable) {
  Eigen::VectorXd mean(3);
  mean << 1.0, -2.0, 3.0;
  PriorFactor f(symbol('i', 0), mean, NoiseModel::isotropic(3, 10.0));
  Eigen::VectorXd x(3);
  x << 1.5, -2.0, 0.0;
  const Eigen::VectorXd r = test::residualAt(f, {x});
  EXPECT_NEAR(r[0], 0.5, 1e-15);
  EXPECT_NEAR(r[1], 0.0, 1e-15);
  EXPECT_NEAR(r[2], -3.0, 1e-15);
  const auto J = test::analyticJacobians(f, {x});
  EXPECT_TRUE(J[0].isApprox(Eigen::MatrixXd::Identity(3, 3)));
}

TEST(PriorFactor, SelectedComponentsOfGnssState) {
  // Epoch-0 prior of gnss-cv on position and clock only.
  const auto layout = GnssStateLayout::constantVelocity(1);
  std::vector<int> comps{cv_state::kPosition, cv_state::kPosition + 1, cv_state::kPosition + 2,
                         cv_state::kClock};
  Eigen::VectorXd mean(4), sig(4);
  mean << 3785108.0, 899901.0, 5037234.0, 1e5;
  sig << 100, 100, 100, 1000;
  PriorFactor f(symbol('x', 0), layout.dim, comps, mean, NoiseModel::diagonal(sig));
  EXPECT_EQ(f.residualDim(), 4);
  std::mt19937 rng(71);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::VectorXd x(layout.dim);
  for (int i = 0; i < layout.dim; ++i) x[i] = n(rng);
  x.head<3>() += mean.head<3>();
  x[cv_state::kClock] += 1e5 + 7.0;
  const Eigen::VectorXd r = test::residualAt(f, {x});
  EXPECT_NEAR(r[3], x[cv_state::kClock] - 1e5, 1e-9);
  EXPECT_NEAR(r[0], x[0] - mean[0], 1e-9);
  const auto J = test::analyticJacobians(f, {x});
  ASSERT_EQ(J[0].cols(), layout.dim);
  EXPECT_EQ(J[0](3, cv_state::kClock), 1.0);
  EXPECT_EQ(J[0].cwiseAbs().sum(), 4.0);
  test::expectJacobiansMatch(f, {x}, 1e-6, 1e-3);

  x[cv_state::kVelocity] = std::numeric_limits<double>::quiet_NaN();  // not selected: fine
  Eigen::VectorXd rr(4);
  const double* p = x.data();
  EXPECT_TRUE(f.evaluate(std::span<const double* const>(&p, 1), rr, {}));
  x[cv_state::kClock] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(f.evaluate(std::span<const double* const>(&p, 1), rr, {}));
}

TEST(PriorFactor, RejectsBadConstruction) {
  Eigen::VectorXd v(2);
  v << 1, 2;
  test::expectInvalid(PriorFactor(0, v, NoiseModel::isotropic(3, 1.0)), "PriorFactor",
                      "a value of 2 and a noise model of 3");
  test::expectInvalid(PriorFactor(0, 4, {0, 4}, v, NoiseModel::isotropic(2, 1.0)), "PriorFactor",
                      "component 4 is out of range");
  test::expectInvalid(PriorFactor(0, 4, {1, 1}, v, NoiseModel::isotropic(2, 1.0)), "PriorFactor",
                      "component 1 is out of range or repeated");
  test::expectInvalid(PriorFactor(0, 0, {0}, v.head(1), NoiseModel::isotropic(1, 1.0)),
                      "PriorFactor", "variable dimension 0");
  test::expectInvalid(PriorFactor(0, Eigen::Vector2d(1, NAN), NoiseModel::isotropic(2, 1.0)),
                      "PriorFactor", "not finite");
  // The noise model's own failure is the factor's.
  test::expectInvalid(PriorFactor(0, v, NoiseModel::isotropic(2, -1.0)), "NoiseModel::isotropic",
                      "sigma -1");
  test::expectInvalid(PriorFactor(0, v, NoiseModelPtr{}), "Factor", "noise model is null");
  EXPECT_TRUE(PriorFactor(0, v, NoiseModel::isotropic(2, 1.0)).status().ok());
}

}  // namespace
}  // namespace fixlag
