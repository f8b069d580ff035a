// The residual zenith wet delay state: Chao's mapping against 1/sin e, the
// factor's Jacobians against finite differences, and a static receiver
// whose ranges carry a known wet delay (drawn noise, fixed seed): with the
// state the smoother recovers the delay and the height, without it the
// height takes the delay.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fixlag/common/geodesy.hpp"
#include "fixlag/core/smoother.hpp"
#include "fixlag/factors/pseudorange_factor.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/gnss/problem.hpp"
#include "fixlag/gnss/robust_pseudorange.hpp"
#include "fixlag/gnss/zenith_wet_delay.hpp"

namespace fixlag::gnss {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(ZenithWetDelay, ChaoMappingNearOneOverSine) {
  EXPECT_NEAR(wetMapping(90 * kDeg), 1.0, 1e-6);
  for (double e = 10; e <= 90; e += 5) EXPECT_NEAR(wetMapping(e * kDeg) * std::sin(e * kDeg), 1.0, 0.012) << e;
  for (double e = 3; e < 89; e += 1) EXPECT_GT(wetMapping(e * kDeg), wetMapping((e + 1) * kDeg));
  EXPECT_DOUBLE_EQ(wetMapping(0.0, 3 * kDeg), wetMapping(3 * kDeg));
  EXPECT_TRUE(std::isfinite(wetMapping(-0.1)));
}

TEST(ZenithWetDelay, FactorAddsMappedDelayWithItsJacobians) {
  const Eigen::Vector3d sat(1.5e7, 1.0e7, 1.8e7);
  auto inner = std::make_shared<PseudorangeFactor>(symbol('x', 0), GnssStateLayout::constantVelocity(0), sat,
                                                   2.1e7, 4.0);
  const double m = wetMapping(25 * kDeg);
  const WetDelayPseudorangeFactor f(inner, symbol('w', 0), m);
  ASSERT_TRUE(f.status().ok()) << f.status().message();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(8);
  x.head<3>() = Eigen::Vector3d(3.9e6, 3.0e5, 5.0e6);
  x[cv_state::kClock] = 120.0;
  Eigen::VectorXd z = Eigen::VectorXd::Constant(1, 0.17);
  const double* ptrs[] = {x.data(), z.data()};
  Eigen::VectorXd r(1), r_inner(1);
  std::vector<Eigen::MatrixXd> jac{Eigen::MatrixXd(1, 8), Eigen::MatrixXd(1, 1)};
  ASSERT_TRUE(f.evaluate(ptrs, r, jac));
  ASSERT_TRUE(inner->evaluate(std::span<const double* const>(ptrs, 1), r_inner, {}));
  EXPECT_NEAR(r[0] - r_inner[0], m * 0.17, 1e-9);
  EXPECT_NEAR(r[0], predictPseudorange(sat, x.head<3>(), 120.0) + m * 0.17 - 2.1e7, 1e-6);
  // Central differences, component by component.
  for (int k = 0; k < 2; ++k) {
    Eigen::VectorXd& v = k == 0 ? x : z;
    for (int i = 0; i < v.size(); ++i) {
      const double h = 1e-3, keep = v[i];
      Eigen::VectorXd rp(1), rm(1);
      v[i] = keep + h;
      ASSERT_TRUE(f.evaluate(ptrs, rp, {}));
      v[i] = keep - h;
      ASSERT_TRUE(f.evaluate(ptrs, rm, {}));
      v[i] = keep;
      // residuals of 1e7 m: round-off of 1e-9 / h
      EXPECT_NEAR(jac[k](0, i), (rp[0] - rm[0]) / (2 * h), 1e-5) << k << ' ' << i;
    }
  }
  // The wet-delay key must be its own; a kernel belongs to the wrapper.
  EXPECT_FALSE(WetDelayPseudorangeFactor(inner, symbol('x', 0), m).status().ok());
  EXPECT_FALSE(WetDelayPseudorangeFactor(inner, symbol('w', 0), -1).status().ok());
  EXPECT_FALSE(WetDelayPseudorangeFactor(nullptr, symbol('w', 0), m).status().ok());
}

struct StaticRun {
  double wet_delay = 0;  ///< last epoch's estimate
  double up_error = 0;   ///< mean over the last 20 epochs, m
};

// A receiver at rest with eight satellites from 12° to 85°: every range
// carries m_w(e) · 0.2 m of wet delay and N(0, 0.1²) noise.
StaticRun runStatic(bool wet_delay) {
  const Geodetic geo{46.9 * kDeg, 7.5 * kDeg, 950.0};
  const Eigen::Vector3d p = geodeticToEcef(geo);
  const Eigen::Matrix3d enu = ecefToEnuRotation(p);
  const double el[] = {12, 20, 30, 38, 45, 60, 75, 85}, az[] = {10, 200, 95, 290, 150, 330, 45, 250};
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  ProblemOptions options;
  options.lock_in.enabled = false;
  options.skew_adaptation.enabled = false;
  options.wet_delay.enabled = wet_delay;
  auto problem = makeProblem("gnss-cv", options).value();
  SmootherOptions so;
  so.lag = 20;
  auto smoother = makeIncrementalSmoother(so).value();
  StaticRun out;
  const int n = 120;
  for (int k = 0; k < n; ++k) {
    Epoch e;
    e.time = k;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d d_enu(std::cos(el[i] * kDeg) * std::sin(az[i] * kDeg),
                                  std::cos(el[i] * kDeg) * std::cos(az[i] * kDeg), std::sin(el[i] * kDeg));
      const Eigen::Vector3d s = p + enu.transpose() * d_enu * 2.2e7;
      PseudorangeRecord r;
      r.time = e.time;
      r.pseudorange = predictPseudorange(s, p, 150.0) + wetMapping(el[i] * kDeg) * 0.2 + noise(rng);
      r.variance = 0.01;
      r.satellite = {s.x(), s.y(), s.z()};
      r.satellite_id = i + 1;
      r.system = Constellation::kGps;
      r.elevation_deg = el[i];
      e.pseudoranges.push_back(r);
    }
    EpochPlan plan = problem->plan(e);
    EXPECT_TRUE(plan.status.ok()) << plan.status.message();
    EXPECT_EQ(plan.wet_delay_key != 0, wet_delay);
    const UpdateResult result = smoother->update(plan.request);
    EXPECT_TRUE(result.ok()) << result.message;
    problem->accept(plan, result, *smoother);
    if (k >= n - 20) out.up_error += (enu * (problem->position(result.newest_estimate) - p))[2] / 20.0;
    if (wet_delay && k == n - 1) out.wet_delay = smoother->estimate(plan.wet_delay_key).value()[0];
  }
  return out;
}

TEST(ZenithWetDelay, StaticReceiverRecoversTheDelayAndItsHeight) {
  const StaticRun with = runStatic(true), without = runStatic(false);
  EXPECT_NEAR(with.wet_delay, 0.2, 0.04);
  EXPECT_LT(std::abs(with.up_error), 0.06);
  // Without the state the height absorbs the delay (it pushes the fix up).
  EXPECT_GT(without.up_error, 0.15);
}

TEST(ZenithWetDelay, OptionsAreValidated) {
  ProblemOptions o;
  o.wet_delay.enabled = true;
  o.wet_delay.random_walk_m2_per_s = 0;
  EXPECT_FALSE(makeProblem("gnss-cv", o).ok());
  o.wet_delay.random_walk_m2_per_s = 1e-8;
  o.wet_delay.initial_sigma_m = -1;
  EXPECT_FALSE(makeProblem("gnss-odo", o).ok());
}

}  // namespace
}  // namespace fixlag::gnss
