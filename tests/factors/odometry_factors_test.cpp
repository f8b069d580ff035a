#include <gtest/gtest.h>

#include <random>

#include "factor_test_util.hpp"
#include "fixlag/common/geodesy.hpp"
#include "fixlag/factors/odometry_factor.hpp"
#include "fixlag/factors/yaw_rate_factor.hpp"

namespace fixlag {
namespace {

const double kDeg = M_PI / 180.0;

Eigen::VectorXd odoState(const Eigen::Vector3d& p, double heading) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(odo_state::kDim);
  x.segment<3>(odo_state::kPosition) = p;
  x[odo_state::kHeading] = heading;
  x[odo_state::kClock] = 1e5;
  return x;
}

class OdometrySign : public ::testing::Test {
 protected:
  Geodetic ref{52.5096 * kDeg, 13.3762 * kDeg, 40.0};
  Eigen::Vector3d p0 = geodeticToEcef(ref);
  Eigen::Matrix3d R = ecefToEnuRotation(ref.lat_rad, ref.lon_rad);
  // ECEF directions of local East and North (rows of R).
  Eigen::Vector3d east = R.row(0).transpose();
  Eigen::Vector3d north = R.row(1).transpose();
};

TEST_F(OdometrySign, MovingNorthWithHeadingNorthIsForward) {
  const double speed = 8.0, dt = 0.2;
  const Eigen::Vector3d p1 = p0 + speed * dt * north;
  // Zero measurement: the residual is u itself.
  OdometryFactor f(0, 1, GnssStateLayout::odometry(), R, dt, Eigen::Vector3d::Zero(),
                   Eigen::Vector3d::Constant(0.01));
  const Eigen::VectorXd u = test::residualAt(f, {odoState(p0, M_PI / 2), odoState(p1, 0.0)});
  EXPECT_NEAR(u[0], speed, 1e-6);
  EXPECT_NEAR(u[1], 0.0, 1e-6);
  EXPECT_NEAR(u[2], 0.0, 1e-6);
}

TEST_F(OdometrySign, MovingEastWithHeadingNorthIsToTheRight) {
  // Heading north, moving east: the vehicle slides to its right, i.e. negative "left".
  const double speed = 3.0, dt = 0.5;
  const Eigen::Vector3d p1 = p0 + speed * dt * east;
  OdometryFactor f(0, 1, GnssStateLayout::odometry(), R, dt, Eigen::Vector3d::Zero(),
                   Eigen::Vector3d::Constant(0.01));
  const Eigen::VectorXd u = test::residualAt(f, {odoState(p0, M_PI / 2), odoState(p1, 0.0)});
  EXPECT_NEAR(u[0], 0.0, 1e-6);
  EXPECT_NEAR(u[1], -speed, 1e-6);
  // Heading east, moving east: forward.
  const Eigen::VectorXd v = test::residualAt(f, {odoState(p0, 0.0), odoState(p1, 0.0)});
  EXPECT_NEAR(v[0], speed, 1e-6);
  EXPECT_NEAR(v[1], 0.0, 1e-6);
}

TEST_F(OdometrySign, ResidualSubtractsMeasurement) {
  const double dt = 0.2;
  const Eigen::Vector3d p1 = p0 + 6.0 * dt * north + 0.1 * dt * (R.row(2).transpose());
  const Eigen::Vector3d meas(5.5, 0.0, 0.0);
  OdometryFactor f(0, 1, GnssStateLayout::odometry(), R, dt, meas, Eigen::Vector3d(0.0025, 0.0009, 0.0009));
  const Eigen::VectorXd r = test::residualAt(f, {odoState(p0, M_PI / 2), odoState(p1, 0.0)});
  EXPECT_NEAR(r[0], 0.5, 1e-6);
  EXPECT_NEAR(r[1], 0.0, 1e-6);
  EXPECT_NEAR(r[2], 0.1, 1e-6);
  EXPECT_NEAR(f.noise().sqrtInformationMatrix()(0, 0), 1.0 / 0.05, 1e-9);
}

TEST(OdometryFactor, JacobiansMatchFiniteDifferences) {
  for (unsigned seed : {51u, 52u, 53u, 54u}) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    std::uniform_real_distribution<double> u(-M_PI, M_PI);
    const Eigen::Vector3d p0 = test::receiverNearBerlin(rng);
    const Eigen::Matrix3d R = ecefToEnuRotation(p0);
    const double dt = 0.2 + 0.3 * (seed % 2);
    const Eigen::Vector3d p1 = p0 + dt * Eigen::Vector3d(10 * n(rng), 10 * n(rng), n(rng));
    OdometryFactor f(0, 1, GnssStateLayout::odometry(), R, dt, Eigen::Vector3d(6.0, 0.0, 0.0),
                     Eigen::Vector3d(0.0025, 0.0009, 0.0009));
    test::expectJacobiansMatch(f, {odoState(p0, u(rng)), odoState(p1, u(rng))}, 1e-6, 1e-6, 1e-7);
  }
}

TEST(YawRateFactor, ResidualAndJacobians) {
  const double dt = 0.2;
  YawRateFactor f(0, 1, GnssStateLayout::odometry(), dt, 0.1, 4e-6);
  const Eigen::Vector3d p = Eigen::Vector3d(3785108.0, 899901.0, 5037234.0);
  const Eigen::VectorXd r = test::residualAt(f, {odoState(p, 1.0), odoState(p, 1.03)});
  EXPECT_NEAR(r[0], 0.03 / dt - 0.1, 1e-12);
  // Across the ±π seam the wrapped difference is the short way round.
  const Eigen::VectorXd w = test::residualAt(f, {odoState(p, M_PI - 0.01), odoState(p, -M_PI + 0.01)});
  EXPECT_NEAR(w[0], 0.02 / dt - 0.1, 1e-9);
  EXPECT_NEAR(f.noise().sqrtInformationMatrix()(0, 0), 1.0 / 2e-3, 1e-9);
  std::mt19937 rng(61);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int t = 0; t < 5; ++t) {
    const double a = u(rng);
    test::expectJacobiansMatch(f, {odoState(p, a), odoState(p, a + 0.1 * u(rng))}, 1e-6);
  }
}

TEST(OdometryFactors, RejectBadConstruction) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const auto odo = GnssStateLayout::odometry();
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero(), ones = Eigen::Vector3d::Ones();
  test::expectInvalid(OdometryFactor(0, 1, GnssStateLayout::constantVelocity(0), I, 0.2, zero, ones),
                      "OdometryFactor", "no heading");
  test::expectInvalid(OdometryFactor(0, 1, odo, I, 0.0, zero, ones), "OdometryFactor", "dt 0 s");
  test::expectInvalid(OdometryFactor(0, 1, odo, I, 0.2, zero, Eigen::Vector3d(1, -1, 1)),
                      "OdometryFactor", "variance -1 of axis 1");
  test::expectInvalid(OdometryFactor(0, 1, odo, I, 0.2, Eigen::Vector3d(NAN, 0, 0), ones),
                      "OdometryFactor", "not finite");
  test::expectInvalid(OdometryFactor(2, 2, odo, I, 0.2, zero, ones), "OdometryFactor", "coincide");
  test::expectInvalid(YawRateFactor(0, 1, odo, 0.2, 0.0, 0.0), "YawRateFactor", "variance 0");
  test::expectInvalid(YawRateFactor(0, 1, odo, -0.2, 0.0, 1.0), "YawRateFactor", "dt -0.2 s");
  test::expectInvalid(YawRateFactor(0, 1, GnssStateLayout::constantVelocity(0), 0.2, 0.0, 1.0),
                      "YawRateFactor", "no heading");
}

}  // namespace
}  // namespace fixlag
