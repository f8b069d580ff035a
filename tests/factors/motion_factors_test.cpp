#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "factor_test_util.hpp"
#include "fixlag/factors/clock_factor.hpp"
#include "fixlag/factors/constant_velocity_factor.hpp"
#include "fixlag/factors/isb_random_walk_factor.hpp"
#include "fixlag/factors/random_walk_factor.hpp"

namespace fixlag {
namespace {

Eigen::VectorXd randomCvState(std::mt19937& rng, int n_isb) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::VectorXd x(cv_state::dim(n_isb));
  x.head<3>() = test::receiverNearBerlin(rng);
  for (int i = 3; i < 6; ++i) x[i] = 10.0 * n(rng);
  x[cv_state::kClock] = 1e5 + 1e3 * n(rng);
  x[cv_state::kDrift] = n(rng);
  for (int i = 0; i < n_isb; ++i) x[cv_state::kIsb + i] = 30.0 * n(rng);
  return x;
}

TEST(ConstantVelocityFactor, ZeroResidualOnConstantVelocityTrajectory) {
  std::mt19937 rng(11);
  const int n_isb = 2;
  const auto layout = GnssStateLayout::constantVelocity(n_isb);
  const Eigen::VectorXd x0 = randomCvState(rng, n_isb);
  for (double dt : {0.1, 0.2, 1.0, 3.7}) {
    Eigen::VectorXd x1 = x0;
    x1.segment<3>(cv_state::kPosition) += dt * x0.segment<3>(cv_state::kVelocity);
    x1[cv_state::kClock] += dt * x0[cv_state::kDrift];
    ConstantVelocityFactor f(symbol('x', 0), symbol('x', 1), layout, dt);
    EXPECT_EQ(f.residualDim(), 8 + n_isb);
    const Eigen::VectorXd r = test::residualAt(f, {x0, x1});
    EXPECT_LE(r.cwiseAbs().maxCoeff(), 1e-8) << r.transpose();
  }
}

TEST(ConstantVelocityFactor, ResidualComponents) {
  std::mt19937 rng(12);
  const auto layout = GnssStateLayout::constantVelocity(1);
  const Eigen::VectorXd x0 = randomCvState(rng, 1), x1 = randomCvState(rng, 1);
  const double dt = 0.4;
  ConstantVelocityFactor f(0, 1, layout, dt);
  const Eigen::VectorXd r = test::residualAt(f, {x0, x1});
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(r[a], x1[a] - x0[a] - dt * x0[3 + a], 1e-6);
    EXPECT_NEAR(r[3 + a], x1[3 + a] - x0[3 + a], 1e-12);
  }
  EXPECT_NEAR(r[6], x1[6] - x0[6] - dt * x0[7], 1e-9);
  EXPECT_NEAR(r[7], x1[7] - x0[7], 1e-12);
  EXPECT_NEAR(r[8], x1[8] - x0[8], 1e-12);
}

TEST(ConstantVelocityFactor, CovarianceEqualsClosedForm) {
  const double dt = 0.25;
  const ConstantVelocityNoise noise;  // q_a = 1, q_b = 0.1, q_d = 0.01, q_isb = 1e-4
  const Eigen::MatrixXd S = ConstantVelocityFactor::covariance(dt, 1, noise);
  ASSERT_EQ(S.rows(), 9);
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(9, 9);
  for (int a = 0; a < 3; ++a) {
    expected(a, a) = 0.25 * 0.25 * 0.25 / 3.0;
    expected(a, a + 3) = expected(a + 3, a) = 0.25 * 0.25 / 2.0;
    expected(a + 3, a + 3) = 0.25;
  }
  expected(6, 6) = 0.1 * 0.25 + 0.01 * 0.25 * 0.25 * 0.25 / 3.0;
  expected(6, 7) = expected(7, 6) = 0.01 * 0.25 * 0.25 / 2.0;
  expected(7, 7) = 0.01 * 0.25;
  expected(8, 8) = 1e-4 * 0.25;
  EXPECT_LE((S - expected).cwiseAbs().maxCoeff(), 1e-15);

  // The factor's noise model whitens with exactly this covariance: WᵀW = Σ⁻¹.
  ConstantVelocityFactor f(0, 1, GnssStateLayout::constantVelocity(1), dt, noise);
  const Eigen::MatrixXd W = f.noise().sqrtInformationMatrix();
  const Eigen::MatrixXd should_be_identity = W * expected * W.transpose();
  EXPECT_LE((should_be_identity - Eigen::MatrixXd::Identity(9, 9)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ConstantVelocityFactor, JacobiansMatchFiniteDifferences) {
  for (unsigned seed : {21u, 22u, 23u}) {
    std::mt19937 rng(seed);
    for (int n_isb : {0, 1, 3}) {
      const auto layout = GnssStateLayout::constantVelocity(n_isb);
      ConstantVelocityFactor f(0, 1, layout, 0.2 + 0.1 * (seed % 3));
      test::expectJacobiansMatch(f, {randomCvState(rng, n_isb), randomCvState(rng, n_isb)}, 1e-6, 1e-3);
    }
  }
}

TEST(ClockFactor, ResidualAndCovariance) {
  const auto layout = GnssStateLayout::odometry();
  const double dt = 0.2;
  ClockFactor f(0, 1, layout, dt);
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6), x1 = Eigen::VectorXd::Zero(6);
  x0[odo_state::kClock] = 1000.0;
  x0[odo_state::kDrift] = 5.0;
  x1[odo_state::kClock] = 1001.5;
  x1[odo_state::kDrift] = 4.0;
  const Eigen::VectorXd r = test::residualAt(f, {x0, x1});
  EXPECT_NEAR(r[0], 1001.5 - 1000.0 - 0.2 * 5.0, 1e-12);
  EXPECT_NEAR(r[1], -1.0, 1e-12);
  const Eigen::Matrix2d S = clockCovariance(dt);
  EXPECT_NEAR(S(0, 0), 0.1 * dt + 0.01 * dt * dt * dt / 3.0, 1e-16);
  EXPECT_NEAR(S(0, 1), 0.01 * dt * dt / 2.0, 1e-16);
  EXPECT_NEAR(S(1, 0), 0.01 * dt * dt / 2.0, 1e-16);
  EXPECT_NEAR(S(1, 1), 0.01 * dt, 1e-16);
  const Eigen::MatrixXd W = f.noise().sqrtInformationMatrix();
  EXPECT_LE((W * S * W.transpose() - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ClockFactor, JacobiansMatchFiniteDifferences) {
  std::mt19937 rng(31);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int t = 0; t < 5; ++t) {
    Eigen::VectorXd x0(6), x1(6);
    for (int i = 0; i < 6; ++i) {
      x0[i] = n(rng);
      x1[i] = n(rng);
    }
    x0.head<3>() = test::receiverNearBerlin(rng);
    x1.head<3>() = test::receiverNearBerlin(rng);
    x0[odo_state::kClock] += 1e5;
    x1[odo_state::kClock] += 1e5;
    test::expectJacobiansMatch(ClockFactor(0, 1, GnssStateLayout::odometry(), 0.3), {x0, x1}, 1e-6, 1e-3);
    // Same class on the gnss-cv layout.
    test::expectJacobiansMatch(ClockFactor(0, 1, GnssStateLayout::constantVelocity(1), 0.3),
                               {randomCvState(rng, 1), randomCvState(rng, 1)}, 1e-6, 1e-3);
  }
}

TEST(IsbRandomWalkFactor, ResidualNoiseAndJacobians) {
  std::mt19937 rng(41);
  const auto layout = GnssStateLayout::constantVelocity(2);
  const double dt = 0.5;
  IsbRandomWalkFactor f(0, 1, layout, dt);
  const Eigen::VectorXd x0 = randomCvState(rng, 2), x1 = randomCvState(rng, 2);
  const Eigen::VectorXd r = test::residualAt(f, {x0, x1});
  EXPECT_NEAR(r[0], x1[8] - x0[8], 1e-12);
  EXPECT_NEAR(r[1], x1[9] - x0[9], 1e-12);
  EXPECT_NEAR(f.noise().sqrtInformationMatrix()(0, 0), 1.0 / std::sqrt(1e-4 * dt), 1e-9);
  test::expectJacobiansMatch(f, {x0, x1}, 1e-6, 1e-3);
}

TEST(MotionFactors, RejectBadConstruction) {
  const auto cv = GnssStateLayout::constantVelocity(0);
  test::expectInvalid(ConstantVelocityFactor(0, 1, cv, 0.0), "ConstantVelocityFactor", "dt 0 s");
  test::expectInvalid(ConstantVelocityFactor(0, 1, GnssStateLayout::odometry(), 0.2),
                      "ConstantVelocityFactor", "lacks velocity");
  ConstantVelocityNoise no_acceleration;
  no_acceleration.q_acceleration = 0.0;
  test::expectInvalid(ConstantVelocityFactor(0, 1, cv, 0.2, no_acceleration),
                      "ConstantVelocityFactor", "noise density");
  test::expectInvalid(ConstantVelocityFactor(3, 3, cv, 0.2), "ConstantVelocityFactor", "coincide");
  test::expectInvalid(ClockFactor(0, 1, GnssStateLayout::odometry(), -1.0), "ClockFactor", "dt -1 s");
  test::expectInvalid(ClockFactor(0, 1, cv, 0.2, ClockNoise{0.0, 1.0}), "ClockFactor", "q_bias 0");
  test::expectInvalid(ClockFactor(0, 0, cv, 0.2), "ClockFactor", "coincide");
  test::expectInvalid(IsbRandomWalkFactor(0, 1, cv, 0.2), "IsbRandomWalkFactor", "no ISB");
  test::expectInvalid(IsbRandomWalkFactor(0, 1, GnssStateLayout::constantVelocity(2), 0.2, -1.0),
                      "IsbRandomWalkFactor", "q_isb -1");
  test::expectInvalid(RandomWalkFactor(0, 1, 4, 3, Eigen::Vector2d(1, 1), 0.1), "RandomWalkFactor",
                      "outside a variable of 4");
  test::expectInvalid(RandomWalkFactor(0, 1, 4, 0, Eigen::Vector2d(1, 0), 0.1), "RandomWalkFactor",
                      "variance rate 0");
  test::expectInvalid(RandomWalkFactor(0, 1, 4, 0, Eigen::Vector2d(1, 1), 0.0), "RandomWalkFactor",
                      "dt 0 s");
}

}  // namespace
}  // namespace fixlag
