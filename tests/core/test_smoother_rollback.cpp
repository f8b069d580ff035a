// A refused update leaves no trace. The smoother journals what an update
// changes (linearization points, factor linearizations and weights, the
// relinearization and re-weighting queues) and rolls it back on failure;
// the journal reuses its storage from update to update. Two smoothers get
// the same epochs, one of them also a refused update now and then (a
// non-finite factor, found after the update has relinearized and re-weighted
// what the previous one queued, or a rank-deficient variable, found at
// elimination after every dirty factor was relinearized): their estimates
// must stay bit for bit equal.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

// Cauchy with scale 1: redescending, so re-weighting happens.
class UnitCauchy final : public RobustKernel {
 public:
  double rho(double e) const override { return 0.5 * std::log1p(e * e); }
  double derivative(double e) const override { return e / (1 + e * e); }
  double weight(double e) const override { return 1 / (1 + e * e); }
  std::string name() const override { return "unit-cauchy"; }
};

class SmootherRollback : public ::testing::TestWithParam<test::SmootherFactory> {};

TEST_P(SmootherRollback, RefusedUpdatesLeaveNoTrace) {
  constexpr int kD = 2;
  constexpr double kDt = 1.0, kQ = 0.05, kSigma = 0.3;
  SmootherOptions opt;
  opt.lag = 6.0;
  opt.relinearize_threshold = 0.01;  // small: something is queued at most updates
  opt.reweight_threshold = 0.05;
  auto a = GetParam().make(opt);
  auto b = GetParam().make(opt);
  ASSERT_TRUE(a && b) << GetParam().name << " smoother not available";

  const auto kernel = std::make_shared<const UnitCauchy>();
  const std::vector<Eigen::Vector2d> beacons{{0, 0}, {100, 0}, {0, 80}, {90, 100}, {50, -40}};
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  const Eigen::MatrixXd F = test::cvTransition(kD, kDt);
  Eigen::Vector4d truth(20, 30, 1.5, 0.8);
  Eigen::VectorXd last = truth;
  int refused = 0, relinearized = 0, reweighted = 0;

  for (int k = 0; k < 60; ++k) {
    const Key key = symbol('x', static_cast<std::uint64_t>(k));
    if (k > 0) truth = F * truth + Eigen::Vector4d(0, 0, 0.3 * n01(rng), 0.3 * n01(rng));
    UpdateRequest req;
    Eigen::VectorXd initial = (F * last).eval();
    initial.head(2) += Eigen::Vector2d(0.7, -0.5);
    req.addVector(key, initial, k * kDt);
    if (k == 0)
      req.addFactor(std::make_shared<test::PriorFactor>(key, truth, NoiseModel::isotropic(4, 2.0)));
    else
      req.addFactor(std::make_shared<test::CvFactor>(symbol('x', static_cast<std::uint64_t>(k - 1)), key, kD,
                                                     kDt, kQ));
    for (std::size_t i = 0; i < beacons.size(); ++i) {
      // Every seventh epoch one range is off by 3 m: its weight drops, and
      // rises again as later epochs pull the state back.
      const double fault = (k % 7 == 3 && i == static_cast<std::size_t>(k) % beacons.size()) ? 3.0 : 0.0;
      req.addFactor(std::make_shared<test::RangeFactor>(
          key, beacons[i], (truth.head(2) - beacons[i]).norm() + kSigma * n01(rng) + fault, kSigma, kernel));
    }

    if (k > 0 && k % 3 == 0) {
      UpdateRequest bad = req;
      const Values before = a->estimates();
      if (k % 2 == 0) {
        // Refused at linearization of the new factors, after the queued
        // relinearization and re-weighting were applied.
        bad.addFactor(std::make_shared<test::NanFactor>(key, 4));
      } else {
        // Refused at elimination, after every dirty factor was relinearized
        // and re-weighted: a 2-D variable seen by one 1-D measurement.
        const Key lone = symbol('y', static_cast<std::uint64_t>(k));
        bad.addVector(lone, Eigen::Vector2d(1, 2), k * kDt);
        bad.addFactor(std::make_shared<test::ComponentFactor>(lone, 2, 0, 1.5, 0.1));
      }
      const UpdateResult r = a->update(bad);
      ASSERT_FALSE(r.ok()) << "epoch " << k;
      ++refused;
      relinearized += r.stats.variables_relinearized;
      reweighted += r.stats.factors_reweighted;
      const Values after = a->estimates();
      ASSERT_EQ(after.size(), before.size());
      for (const auto& [vk, entry] : before.entries()) EXPECT_EQ(after.at(vk), entry.value) << keyToString(vk);
    }
    const UpdateResult ra = a->update(req);
    const UpdateResult rb = b->update(req);
    ASSERT_TRUE(ra.ok() && rb.ok()) << "epoch " << k << ": " << ra.message << " / " << rb.message;
    const Values ea = a->estimates(), eb = b->estimates();
    ASSERT_EQ(ea.size(), eb.size()) << "epoch " << k;
    for (const auto& [vk, entry] : eb.entries()) {
      ASSERT_TRUE(ea.contains(vk)) << "epoch " << k << " " << keyToString(vk);
      EXPECT_EQ(ea.at(vk), entry.value) << "epoch " << k << " " << keyToString(vk);
    }
    EXPECT_EQ(a->numFactors(), b->numFactors());
    last = rb.newest_estimate;
  }
  EXPECT_EQ(refused, 19);
  // The refused updates had something to undo (the batch smoother has no
  // queues to replay).
  if (GetParam().name == "Incremental") {
    EXPECT_GT(relinearized, 20);
    EXPECT_GT(reweighted, 5);
  }
}

INSTANTIATE_TEST_SUITE_P(Smoothers, SmootherRollback,
                         ::testing::Values(test::incrementalFactory(), test::batchFactory()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace fixlag
