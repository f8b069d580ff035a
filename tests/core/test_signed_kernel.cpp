// A kernel that declares isSigned() receives the signed whitened residual of a
// one-dimensional factor (and the norm of larger ones), in the batch solver
// and in both smoothers. Checked on a 1D location with an asymmetric
// quadratic cost, whose minimizer (an expectile) has a closed form.
#include <gtest/gtest.h>

#include <cmath>

#include <algorithm>
#include <numeric>
#include <vector>

#include "fixlag/core/batch_solver.hpp"
#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

// ρ(e) = a e²/2 for e ≥ 0, b e²/2 for e < 0; `is_signed` chooses what it is told it gets.
class AsymmetricQuadratic final : public RobustKernel {
 public:
  AsymmetricQuadratic(double a, double b, bool is_signed) : a_(a), b_(b), signed_(is_signed) {}
  double rho(double e) const override { return 0.5 * (e >= 0 ? a_ : b_) * e * e; }
  double derivative(double e) const override { return (e >= 0 ? a_ : b_) * e; }
  double weight(double e) const override { return e >= 0 ? a_ : b_; }
  std::string name() const override { return "asymmetric-quadratic"; }
  bool isSigned() const override { return signed_; }

 private:
  double a_, b_;
  bool signed_;
};

// r = x − z in 2D with a kernel.
class Position2 final : public Factor {
 public:
  Position2(Key key, Eigen::Vector2d z, RobustKernelPtr kernel)
      : Factor({key}, NoiseModel::isotropic(2, 1.0), std::move(kernel)), z_(z) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r = Eigen::Map<const Eigen::Vector2d>(x[0]) - z_;
    if (!J.empty()) J[0].setIdentity(2, 2);
    return true;
  }

 private:
  Eigen::Vector2d z_;
};

// Minimizer of Σ ρ(x − zᵢ): on each interval between sorted z the stationarity
// condition is linear; the root lying inside its interval is the answer.
double expectile(std::vector<double> z, double a, double b) {
  std::sort(z.begin(), z.end());
  const int n = static_cast<int>(z.size());
  for (int k = 0; k < n; ++k) {  // z[0..k] at or below x
    const double below = std::accumulate(z.begin(), z.begin() + k + 1, 0.0);
    const double above = std::accumulate(z.begin() + k + 1, z.end(), 0.0);
    const double x = (a * below + b * above) / (a * (k + 1) + b * (n - k - 1));
    if (x >= z[k] && (k + 1 == n || x < z[k + 1])) return x;
  }
  return z.front();
}

const std::vector<double> kZ{0.0, 0.3, 1.1, 2.0, 9.0, 14.0};
constexpr double kA = 1.0, kB = 0.05;  // late side (x < z) weighted 20x less

TEST(SignedKernel, BatchSolverPassesTheSign) {
  const Key key = symbol('l', 0);
  for (bool is_signed : {true, false}) {
    auto kernel = std::make_shared<AsymmetricQuadratic>(kA, kB, is_signed);
    FactorGraph g;
    for (double z : kZ) g.push_back(std::make_shared<test::ScalarMeasurement>(key, z, 1.0, kernel));
    Values v;
    v.insertVector(key, Eigen::VectorXd::Constant(1, 5.0));
    BatchSolverOptions opt;
    opt.relative_cost_tolerance = 0;
    opt.step_tolerance = 1e-13;
    opt.max_iterations = 200;
    ASSERT_TRUE(solveBatch(g, v, opt).success);
    // Unsigned: every factor sees e = |r| ≥ 0, i.e. weight a: the plain mean.
    const double expected = is_signed ? expectile(kZ, kA, kB)
                                      : std::accumulate(kZ.begin(), kZ.end(), 0.0) / kZ.size();
    EXPECT_NEAR(v.at(key)[0], expected, 1e-9) << (is_signed ? "signed" : "unsigned");
  }
  // The closed form is not the mean: the test can tell the two apart.
  EXPECT_GT(std::abs(expectile(kZ, kA, kB) - std::accumulate(kZ.begin(), kZ.end(), 0.0) / kZ.size()), 1.0);
}

TEST(SignedKernel, LargerFactorsPassTheNorm) {
  // Two-dimensional position factors: the kernel must get |W r| ≥ 0 (weight a
  // everywhere), so the solution is the mean whatever the signs.
  const Key key = symbol('p', 0);
  auto kernel = std::make_shared<AsymmetricQuadratic>(kA, kB, true);
  FactorGraph g;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < kZ.size(); ++i) {
    const Eigen::Vector2d z(kZ[i], -kZ[kZ.size() - 1 - i]);
    mean += z / static_cast<double>(kZ.size());
    g.push_back(std::make_shared<Position2>(key, z, kernel));
  }
  Values v;
  v.insertVector(key, Eigen::VectorXd::Constant(2, 5.0));
  ASSERT_TRUE(solveBatch(g, v).success);
  EXPECT_NEAR((v.at(key) - mean).norm(), 0.0, 1e-9);
}

class SignedKernelSmoother : public ::testing::TestWithParam<test::SmootherFactory> {};

TEST_P(SignedKernelSmoother, ConvergesToTheExpectile) {
  SmootherOptions opt;
  opt.iterations = 60;  // IRLS on a fixed graph: one update converges
  opt.relinearize_threshold = 0.0;
  opt.reweight_threshold = 0.0;
  opt.wildfire_threshold = 0.0;
  auto smoother = GetParam().make(opt);
  ASSERT_TRUE(smoother);
  const Key key = symbol('l', 0);
  auto kernel = std::make_shared<AsymmetricQuadratic>(kA, kB, true);
  UpdateRequest req;
  req.addVector(key, Eigen::VectorXd::Constant(1, 5.0), 0.0);
  for (double z : kZ) req.addFactor(std::make_shared<test::ScalarMeasurement>(key, z, 1.0, kernel));
  const UpdateResult res = smoother->update(req);
  ASSERT_TRUE(res.ok()) << res.message;
  EXPECT_NEAR(res.newest_estimate[0], expectile(kZ, kA, kB), 1e-9);
  // The reported weight is the one of the signed residual's side.
  ASSERT_EQ(res.factor_ids.size(), kZ.size());
  for (std::size_t i = 0; i < kZ.size(); ++i) {
    const auto state = smoother->factorState(res.factor_ids[i]);
    ASSERT_TRUE(state);
    EXPECT_EQ(state->weight, res.newest_estimate[0] - kZ[i] >= 0 ? kA : kB) << "z = " << kZ[i];
    // And the signed residual itself (unit noise: x − z).
    EXPECT_NEAR(state->whitened_value, res.newest_estimate[0] - kZ[i], 1e-12);
    EXPECT_NEAR(state->whitened_norm, std::abs(state->whitened_value), 1e-12);
  }
}

TEST_P(SignedKernelSmoother, LargerFactorsReportNoSignedValue) {
  auto smoother = GetParam().make(SmootherOptions{});
  ASSERT_TRUE(smoother);
  const Key key = symbol('p', 0);
  UpdateRequest req;
  req.addVector(key, Eigen::VectorXd::Zero(2), 0.0);
  req.addFactor(std::make_shared<Position2>(key, Eigen::Vector2d(3.0, -4.0), nullptr));
  const UpdateResult res = smoother->update(req);
  ASSERT_TRUE(res.ok()) << res.message;
  const auto state = smoother->factorState(res.factor_ids[0]);
  ASSERT_TRUE(state);
  EXPECT_TRUE(std::isnan(state->whitened_value));
  EXPECT_NEAR(state->whitened_norm, 0.0, 1e-9);  // the only factor: solved exactly
}

INSTANTIATE_TEST_SUITE_P(Smoothers, SignedKernelSmoother,
                         ::testing::Values(test::incrementalFactory(), test::batchFactory()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace fixlag
