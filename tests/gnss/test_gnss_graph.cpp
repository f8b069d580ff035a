// The factors together: small noise-free gnss-cv and gnss-odo graphs solved by
// core's batch solver return the true trajectory, so residual signs, layouts
// and Jacobians agree with each other and with the single-epoch fix.
#include <gtest/gtest.h>

#include <random>

#include "../factors/factor_test_util.hpp"
#include "fixlag/core/batch_solver.hpp"
#include "fixlag/factors/clock_factor.hpp"
#include "fixlag/factors/constant_velocity_factor.hpp"
#include "fixlag/common/geodesy.hpp"
#include "fixlag/factors/odometry_factor.hpp"
#include "fixlag/factors/prior_factor.hpp"
#include "fixlag/factors/pseudorange_factor.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/gnss/single_epoch_fix.hpp"
#include "fixlag/factors/yaw_rate_factor.hpp"

namespace fixlag::gnss {
namespace {

constexpr double kDt = 0.2;
constexpr double kIsb = 30.0;

struct Sky {
  std::vector<Eigen::Vector3d> sats;
  std::vector<int> isb_index;  // -1 GPS (reference), 0 Galileo
};

Sky makeSky(std::mt19937& rng, const Eigen::Vector3d& rx) {
  Sky sky;
  for (int i = 0; i < 9; ++i) {
    sky.sats.push_back(test::satelliteAbove(rng, rx, 15.0));
    sky.isb_index.push_back(i < 6 ? -1 : 0);
  }
  return sky;
}

std::vector<PseudorangeRecord> epochMeasurements(const Sky& sky, const Eigen::Vector3d& p, double b) {
  std::vector<PseudorangeRecord> m;
  for (std::size_t i = 0; i < sky.sats.size(); ++i) {
    PseudorangeRecord r;
    r.satellite = {sky.sats[i].x(), sky.sats[i].y(), sky.sats[i].z()};
    r.pseudorange = predictPseudorange(sky.sats[i], p, b, sky.isb_index[i] >= 0 ? kIsb : 0.0);
    r.variance = 4.0;
    r.system = sky.isb_index[i] >= 0 ? Constellation::kGalileo : Constellation::kGps;
    m.push_back(r);
  }
  return m;
}

Eigen::Vector3d satelliteOf(const PseudorangeRecord& m) { return {m.satellite[0], m.satellite[1], m.satellite[2]}; }

TEST(GnssGraph, ConstantVelocityProblemRecoversTruth) {
  std::mt19937 rng(3);
  const auto layout = GnssStateLayout::constantVelocity(1);
  const Eigen::Vector3d p0 = test::receiverNearBerlin(rng);
  const Eigen::Vector3d v(5.0, -3.0, 0.5);
  const double b0 = 1e5, d = 2.0;
  const Sky sky = makeSky(rng, p0);
  const int n_epochs = 6;

  FactorGraph graph;
  Values values;
  std::vector<Eigen::VectorXd> truth;
  for (int k = 0; k < n_epochs; ++k) {
    const Eigen::Vector3d p = p0 + k * kDt * v;
    const double b = b0 + k * kDt * d;
    Eigen::VectorXd x(layout.dim);
    x << p, v, b, d, kIsb;
    truth.push_back(x);
    const auto meas = epochMeasurements(sky, p, b);
    for (const auto& m : meas)
      graph.push_back(std::make_shared<PseudorangeFactor>(symbol('x', k), layout, satelliteOf(m), m.pseudorange,
                                                          m.variance, m.system == Constellation::kGalileo ? 0 : -1));
    if (k == 0) {
      const SingleEpochFix fix = solveSingleEpochFix(meas);
      ASSERT_TRUE(fix.ok());
      Eigen::VectorXd mean(layout.dim), sig(layout.dim);
      // Prior means consistent with the truth so that the truth has zero cost.
      mean << fix.position, v, fix.clock, d, fix.isb[0];
      sig << 100, 100, 100, 10, 10, 10, 1000, 100, 1000;
      graph.push_back(std::make_shared<PriorFactor>(symbol('x', 0), mean, NoiseModel::diagonal(sig)));
      values.insertVector(symbol('x', 0), mean);
    } else {
      graph.push_back(std::make_shared<ConstantVelocityFactor>(symbol('x', k - 1), symbol('x', k), layout, kDt));
      Eigen::VectorXd guess = x;
      guess.head<3>() += Eigen::Vector3d(20, -10, 5);
      guess[cv_state::kClock] += 30;
      values.insertVector(symbol('x', k), guess);
    }
  }
  BatchSolverOptions opt;
  opt.max_iterations = 100;
  opt.step_tolerance = 1e-6;  // m: ECEF coordinates (6e6 m) cannot resolve 1e-10 steps
  const BatchSolverSummary summary = solveBatch(graph, values, opt);
  ASSERT_TRUE(summary.success) << summary.message;
  for (int k = 0; k < n_epochs; ++k) {
    const Eigen::VectorXd& x = values.at(symbol('x', k));
    EXPECT_LE((x.head<3>() - truth[k].head<3>()).norm(), 1e-3) << "epoch " << k;
    EXPECT_NEAR(x[cv_state::kClock], truth[k][cv_state::kClock], 1e-3);
    EXPECT_NEAR(x[cv_state::kIsb], kIsb, 1e-3);
    EXPECT_LE((x.segment<3>(cv_state::kVelocity) - v).norm(), 1e-2);
  }
}

TEST(GnssGraph, OdometryProblemRecoversTruth) {
  std::mt19937 rng(4);
  const auto layout = GnssStateLayout::odometry(1);
  const Eigen::Vector3d p0 = test::receiverNearBerlin(rng);
  const Eigen::Matrix3d R = ecefToEnuRotation(p0);
  const double speed = 7.0, yaw_rate = 0.1, psi0 = 0.3;
  const double b0 = -1.3e5, d = 1.0;
  const Sky sky = makeSky(rng, p0);
  const int n_epochs = 8;
  const Key isb_key = symbol('i', 0);

  // Piecewise straight chords between epochs with the heading of the start of
  // each chord: exactly what the odometry factor models.
  std::vector<Eigen::Vector3d> pos{p0};
  std::vector<double> psi{psi0};
  for (int k = 1; k < n_epochs; ++k) {
    const Eigen::Vector3d enu(std::cos(psi.back()), std::sin(psi.back()), 0.0);
    pos.push_back(pos.back() + R.transpose() * (speed * kDt * enu));
    psi.push_back(psi.back() + yaw_rate * kDt);
  }

  FactorGraph graph;
  Values values;
  // (the problem's ISB prior is N(0, 10²); centred on the truth here so that the truth has zero cost)
  graph.push_back(std::make_shared<PriorFactor>(isb_key, Eigen::VectorXd::Constant(1, kIsb), NoiseModel::isotropic(1, 10.0)));
  values.insertVector(isb_key, Eigen::VectorXd::Constant(1, 0.0));
  for (int k = 0; k < n_epochs; ++k) {
    const double b = b0 + k * kDt * d;
    for (const auto& m : epochMeasurements(sky, pos[k], b)) {
      if (m.system == Constellation::kGalileo)
        graph.push_back(std::make_shared<PseudorangeFactor>(symbol('x', k), isb_key, layout, satelliteOf(m),
                                                            m.pseudorange, m.variance, 0));
      else
        graph.push_back(std::make_shared<PseudorangeFactor>(symbol('x', k), layout, satelliteOf(m),
                                                            m.pseudorange, m.variance));
    }
    Eigen::VectorXd guess(layout.dim);
    guess << pos[k] + Eigen::Vector3d(3, -2, 1), psi[k] + 0.2, b + 10, 0.0;
    values.insertVector(symbol('x', k), guess);
    if (k == 0) {
      std::vector<int> comps{0, 1, 2, odo_state::kClock, odo_state::kDrift};
      Eigen::VectorXd mean(5), sig(5);
      mean << pos[0], b0, d;  // consistent with the truth: zero cost there
      sig << 100, 100, 100, 1000, 100;
      graph.push_back(std::make_shared<PriorFactor>(symbol('x', 0), layout.dim, comps, mean, NoiseModel::diagonal(sig)));
    } else {
      const Key a = symbol('x', k - 1), c = symbol('x', k);
      graph.push_back(std::make_shared<OdometryFactor>(a, c, layout, R, kDt, Eigen::Vector3d(speed, 0, 0),
                                                       Eigen::Vector3d(0.0025, 0.0009, 0.0009)));
      graph.push_back(std::make_shared<YawRateFactor>(a, c, layout, kDt, yaw_rate, 4e-6));
      graph.push_back(std::make_shared<ClockFactor>(a, c, layout, kDt));
    }
  }
  BatchSolverOptions opt;
  opt.max_iterations = 100;
  opt.step_tolerance = 1e-6;  // m: ECEF coordinates (6e6 m) cannot resolve 1e-10 steps
  const BatchSolverSummary summary = solveBatch(graph, values, opt);
  ASSERT_TRUE(summary.success) << summary.message;
  for (int k = 0; k < n_epochs; ++k) {
    const Eigen::VectorXd& x = values.at(symbol('x', k));
    EXPECT_LE((x.head<3>() - pos[k]).norm(), 1e-3) << "epoch " << k;
    // Heading is observed only through the odometry: GNSS positions are exact,
    // so the chords pin it down.
    EXPECT_NEAR(x[odo_state::kHeading], psi[k], 1e-4) << "epoch " << k;
    EXPECT_NEAR(x[odo_state::kClock], b0 + k * kDt * d, 1e-3);
  }
  EXPECT_NEAR(values.at(isb_key)[0], kIsb, 1e-3);
}

}  // namespace
}  // namespace fixlag::gnss
