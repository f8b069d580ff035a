#include "fixlag/factors/pseudorange_factor.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "factor_test_util.hpp"
#include "fixlag/common/constants.hpp"
#include "fixlag/factors/pseudorange_model.hpp"

namespace fixlag {
namespace {

using test::Point;

// One satellite/receiver pair, worked out by hand (40-digit decimal arithmetic):
//   range  = sqrt((15600000-3785108.25)² + (7540000-899901.5)² + (20140000-5037234.75)²)
//          = 20292266.836175003220718770
//   sagnac = 7.2921151467e-5 / 299792458 * (15600000*899901.5 - 7540000*3785108.25)
//          = -3.5272670276937507712
const Eigen::Vector3d kSat(15600000.0, 7540000.0, 20140000.0);
const Eigen::Vector3d kRx(3785108.25, 899901.5, 5037234.75);
constexpr double kRange = 20292266.836175003220718770;
constexpr double kSagnac = -3.5272670276937507712;

TEST(PseudorangeModel, MatchesHandComputation) {
  EXPECT_NEAR(sagnacRange(kSat, kRx), kRange + kSagnac, 1e-7);
  EXPECT_NEAR(predictPseudorange(kSat, kRx, 1e5, 30.0), 20392293.308907975526968, 1e-7);
  // The Sagnac term from its definition, term by term.
  const double k = kEarthRotationRate / kSpeedOfLight;
  EXPECT_NEAR(k * (kSat.x() * kRx.y() - kSat.y() * kRx.x()), kSagnac, 1e-12);
}

TEST(PseudorangeFactor, ResidualOneKeyWithIsbInState) {
  const auto layout = GnssStateLayout::constantVelocity(2);
  const double rho = 20392290.0;
  PseudorangeFactor f(symbol('x', 0), layout, kSat, rho, 4.0, /*isb_index=*/1);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.dim);
  x.segment<3>(cv_state::kPosition) = kRx;
  x[cv_state::kClock] = 1e5;
  x[cv_state::kIsb + 0] = -1000.0;  // another constellation's ISB: must not enter
  x[cv_state::kIsb + 1] = 30.0;
  const Eigen::VectorXd r = test::residualAt(f, {x});
  EXPECT_NEAR(r[0], kRange + kSagnac + 1e5 + 30.0 - rho, 1e-7);
  EXPECT_EQ(f.residualDim(), 1);
  // σ² = 4: whitened residual is r / 2.
  Eigen::VectorXd e(1);
  const double* p = x.data();
  ASSERT_TRUE(f.whitened(std::span<const double* const>(&p, 1), e, {}));
  EXPECT_NEAR(e[0], r[0] / 2.0, 1e-9);
}

TEST(PseudorangeFactor, ResidualReferenceConstellation) {
  const auto layout = GnssStateLayout::constantVelocity(1);
  PseudorangeFactor f(symbol('x', 0), layout, kSat, 20392290.0, 4.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.dim);
  x.segment<3>(0) = kRx;
  x[cv_state::kClock] = 1e5;
  x[cv_state::kIsb] = 30.0;  // ignored for the reference constellation
  EXPECT_NEAR(test::residualAt(f, {x})[0], kRange + kSagnac + 1e5 - 20392290.0, 1e-7);
}

TEST(PseudorangeFactor, ResidualSeparateIsbKey) {
  const auto layout = GnssStateLayout::odometry(2);
  PseudorangeFactor f(symbol('x', 3), symbol('i', 0), layout, kSat, 20392290.0, 4.0, 0);
  ASSERT_EQ(f.keys().size(), 2u);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(odo_state::kDim);
  x.segment<3>(odo_state::kPosition) = kRx;
  x[odo_state::kHeading] = 1.0;
  x[odo_state::kClock] = 1e5;
  Eigen::VectorXd isb(2);
  isb << 30.0, -7.0;
  EXPECT_NEAR(test::residualAt(f, {x, isb})[0], kRange + kSagnac + 1e5 + 30.0 - 20392290.0, 1e-7);
}

TEST(PseudorangeFactor, JacobiansMatchFiniteDifferences) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    const Eigen::Vector3d rx = test::receiverNearBerlin(rng);
    for (int trial = 0; trial < 4; ++trial) {
      const Eigen::Vector3d sat = test::satelliteAbove(rng, rx);
      // gnss-cv, ISB inside the state.
      const auto cv = GnssStateLayout::constantVelocity(2);
      Eigen::VectorXd x(cv.dim);
      x << rx, 10 * n(rng), 10 * n(rng), n(rng), 1e5 + 100 * n(rng), n(rng), 30 + n(rng), -5 + n(rng);
      const double rho = predictPseudorange(sat, rx, 1e5, 30.0) + 20 * n(rng);
      PseudorangeFactor f_cv(symbol('x', 1), cv, sat, rho, 9.0, 0);
      test::expectJacobiansMatch(f_cv, {x}, 1e-6, 1e-2);
      PseudorangeFactor f_ref(symbol('x', 1), cv, sat, rho, 9.0);
      test::expectJacobiansMatch(f_ref, {x}, 1e-6, 1e-2);
      // gnss-odo, static ISB variable.
      const auto odo = GnssStateLayout::odometry(2);
      Eigen::VectorXd y(odo.dim);
      y << rx, 3.0 * n(rng), 1e5 + 100 * n(rng), n(rng);
      Eigen::VectorXd isb(2);
      isb << 30 + n(rng), n(rng);
      PseudorangeFactor f_odo(symbol('x', 1), symbol('i', 0), odo, sat, rho, 9.0, 1);
      test::expectJacobiansMatch(f_odo, {y, isb}, 1e-6, 1e-2);
    }
  }
}

TEST(PseudorangeFactor, NonFiniteInputReturnsFalse) {
  const auto layout = GnssStateLayout::constantVelocity(0);
  PseudorangeFactor f(symbol('x', 0), layout, kSat, 2e7, 4.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.dim);
  x.head<3>() = kRx;
  x[1] = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd r(1);
  const double* p = x.data();
  EXPECT_FALSE(f.evaluate(std::span<const double* const>(&p, 1), r, {}));
  // Receiver at the satellite: range derivative undefined.
  x.head<3>() = kSat;
  EXPECT_FALSE(f.evaluate(std::span<const double* const>(&p, 1), r, {}));
}

TEST(PseudorangeFactor, RejectsBadConstruction) {
  const auto cv = GnssStateLayout::constantVelocity(1);
  test::expectInvalid(PseudorangeFactor(0, cv, kSat, 2e7, 0.0), "PseudorangeFactor", "variance 0");
  test::expectInvalid(PseudorangeFactor(0, cv, kSat, 2e7, -4.0), "PseudorangeFactor", "variance -4");
  test::expectInvalid(PseudorangeFactor(0, cv, kSat, 2e7, 1.0, 1), "PseudorangeFactor",
                      "ISB index 1 is not inside the epoch state");
  test::expectInvalid(PseudorangeFactor(0, GnssStateLayout::odometry(1), kSat, 2e7, 1.0, 0),
                      "PseudorangeFactor", "ISB index 0 is not inside the epoch state");
  test::expectInvalid(PseudorangeFactor(0, 1, GnssStateLayout::odometry(1), kSat, 2e7, 1.0, 1),
                      "PseudorangeFactor", "ISB index 1 is outside the ISB variable");
  test::expectInvalid(PseudorangeFactor(0, 0, GnssStateLayout::odometry(1), kSat, 2e7, 1.0, 0),
                      "PseudorangeFactor", "state and ISB keys coincide");
  test::expectInvalid(PseudorangeFactor(0, cv, kSat, NAN, 1.0), "PseudorangeFactor", "not finite");
  test::expectInvalid(PseudorangeFactor(0, GnssStateLayout{}, kSat, 2e7, 1.0), "PseudorangeFactor",
                      "layout is invalid");
}

}  // namespace
}  // namespace fixlag
