// On a linear-Gaussian chain, a fixed-lag smoother is exact: its newest
// estimate and covariance are the Kalman filter's, and every estimate in its
// window is the full-history batch smoother's (marginalization of a quadratic
// loses nothing). Checked for several lags, for both smoothers.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <tuple>

#include "fixlag/core/batch_solver.hpp"
#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

constexpr int kD = 1;  // position dimension: state [p; v] of size 2
constexpr double kDt = 1.0, kQ = 0.5, kSigmaZ = 0.6;
constexpr int kEpochs = 120;

// An independent dense Kalman filter for the same model.
struct Kalman {
  Eigen::VectorXd x;
  Eigen::MatrixXd P;
  void predict(const Eigen::MatrixXd& F, const Eigen::MatrixXd& Q) {
    x = F * x;
    P = F * P * F.transpose() + Q;
  }
  void update(const Eigen::MatrixXd& H, const Eigen::VectorXd& z, const Eigen::MatrixXd& R) {
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
    x += K * (z - H * x);
    const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(P.rows(), P.cols()) - K * H;
    P = IKH * P * IKH.transpose() + K * R * K.transpose();  // Joseph form
  }
};

using Param = std::tuple<test::SmootherFactory, int>;

class SmootherKalman : public ::testing::TestWithParam<Param> {};

TEST_P(SmootherKalman, MatchesKalmanFilterAndFullBatch) {
  const auto& [factory, lag] = GetParam();
  SmootherOptions opt;
  opt.lag = lag * kDt;
  opt.wildfire_threshold = 0;  // solve the whole window
  auto smoother = factory.make(opt);
  ASSERT_TRUE(smoother) << factory.name << " smoother not available";

  std::mt19937 rng(42);
  std::normal_distribution<double> n01;
  const Eigen::MatrixXd F = test::cvTransition(kD, kDt);
  const Eigen::MatrixXd Q = test::cvProcessNoise(kD, kDt, kQ);
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(kD, 2 * kD);
  const Eigen::MatrixXd R = kSigmaZ * kSigmaZ * Eigen::MatrixXd::Identity(kD, kD);
  const Eigen::LLT<Eigen::MatrixXd> Qllt(Q);

  Eigen::VectorXd m0(2 * kD);
  m0 << 0.0, 1.0;
  Eigen::VectorXd p0sig(2 * kD);
  p0sig << 2.0, 1.0;

  Eigen::VectorXd truth = m0 + Eigen::VectorXd(p0sig.array() * 0.5);
  Kalman kf{m0, Eigen::MatrixXd(p0sig.array().square().matrix().asDiagonal())};
  FactorGraph all;  // every factor ever added, for the full batch solve
  Values full;

  for (int k = 0; k < kEpochs; ++k) {
    const Key key = symbol('x', static_cast<std::uint64_t>(k));
    UpdateRequest req;
    if (k > 0) {
      Eigen::VectorXd w(2 * kD);
      for (int i = 0; i < 2 * kD; ++i) w[i] = n01(rng);
      truth = F * truth + Qllt.matrixL() * w;
    }
    Eigen::VectorXd z(kD);
    for (int i = 0; i < kD; ++i) z[i] = truth[i] + kSigmaZ * n01(rng);

    if (k == 0) {
      req.addFactor(std::make_shared<test::PriorFactor>(key, m0, NoiseModel::diagonal(p0sig)));
    } else {
      kf.predict(F, Q);
      req.addFactor(std::make_shared<test::CvFactor>(symbol('x', static_cast<std::uint64_t>(k - 1)),
                                                     key, kD, kDt, kQ));
    }
    kf.update(H, z, R);
    req.addFactor(std::make_shared<test::PositionFactor>(key, z, kSigmaZ));
    // A deliberately wrong initial guess: the solve has to do the work.
    const Eigen::VectorXd initial = (k == 0 ? m0 : full.at(symbol('x', k - 1))) + Eigen::VectorXd::Constant(2 * kD, 0.7);
    req.addVector(key, initial, k * kDt);

    const UpdateResult res = smoother->update(req);
    ASSERT_TRUE(res.ok()) << "epoch " << k << ": " << res.message;
    ASSERT_TRUE(res.newest.has_value());
    EXPECT_EQ(*res.newest, key);
    EXPECT_TRUE(test::nearRel(res.newest_estimate, kf.x, 1e-9))
        << "epoch " << k << " estimate " << res.newest_estimate.transpose() << " KF " << kf.x.transpose();
    EXPECT_TRUE(test::nearRel(res.newest_covariance, kf.P, 1e-9))
        << "epoch " << k << " covariance\n" << res.newest_covariance << "\nKF\n" << kf.P;

    // The full-history batch solution.
    for (const auto& f : req.factors) all.push_back(f);
    full.insertVector(key, initial);
    const auto summary = solveBatch(all, full);
    ASSERT_TRUE(summary.success) << summary.message;
    const Values window = smoother->estimates();
    EXPECT_EQ(window.size(), static_cast<std::size_t>(std::min(k, lag) + 1)) << "epoch " << k;
    EXPECT_EQ(smoother->numVariables(), window.size());
    for (const auto& [wk, entry] : window.entries())
      EXPECT_TRUE(test::nearRel(entry.value, full.at(wk), 1e-9))
          << "epoch " << k << " variable " << keyToString(wk) << ": " << entry.value.transpose()
          << " vs batch " << full.at(wk).transpose();
    // What left the window is reported with its final (smoothed) value.
    if (k > lag) {
      ASSERT_EQ(res.marginalized_variables.size(), 1u) << "epoch " << k;
      EXPECT_EQ(res.marginalized_variables[0].key, symbol('x', static_cast<std::uint64_t>(k - lag - 1)));
      EXPECT_TRUE(smoother->contains(symbol('x', static_cast<std::uint64_t>(k - lag))));
      EXPECT_FALSE(smoother->contains(symbol('x', static_cast<std::uint64_t>(k - lag - 1))));
      EXPECT_FALSE(smoother->marginalPriors().empty());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Smoothers, SmootherKalman,
    ::testing::Combine(::testing::Values(test::incrementalFactory(), test::batchFactory()),
                       ::testing::Values(1, 5, 50)),
    [](const ::testing::TestParamInfo<Param>& info) {
      return std::get<0>(info.param).name + "Lag" + std::to_string(std::get<1>(info.param));
    });

}  // namespace
}  // namespace fixlag
