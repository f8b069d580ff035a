// A line fit y = a x + b with 30 % gross outliers: switchable constraints,
// max-mixtures (loaded as a plug-in) and the redescending M-estimators
// recover the true line within a few σ, where l2 does not.
//
// Set-up: 50 points, x evenly spaced in [0, 10], y = 0.7 x + 2 + N(0, 0.1²),
// 15 of them (chosen at random) shifted by +U(3, 8) m, i.e. 30-80 σ: one-sided
// offsets, so that l2 is pulled far off. Solved with fixlag::solveBatch
// (Levenberg-Marquardt, IRLS weights per iteration).
//
// Initialization: redescending costs are not convex, and IRLS started from
// the l2 line (1.5 m off, 15 σ for the inliers) classifies every point as an
// outlier and stays there. So, as a pipeline would, every robust fit starts
// from the Huber fit (convex: unique minimum, reached from any start), and
// the Huber fit starts from (0, 0).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <numeric>
#include <random>

#include "fixlag/core/batch_solver.hpp"
#include "fixlag/kernels/switchable_factor.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

namespace fixlag {
namespace {

constexpr double kA = 0.7, kB = 2.0, kSigma = 0.1;
const Key kLine = symbol('l', 0);

// r = a x + b − y on the 2-D variable (a, b).
class PointOnLineFactor final : public Factor {
 public:
  PointOnLineFactor(double x, double y, RobustKernelPtr kernel)
      : Factor({kLine}, NoiseModel::isotropic(1, kSigma), std::move(kernel)), x_(x), y_(y) {}
  bool evaluate(std::span<const double* const> v, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r[0] = v[0][0] * x_ + v[0][1] - y_;
    if (!J.empty()) J[0] << x_, 1.0;
    return true;
  }

 private:
  double x_, y_;
};

struct LineData {
  std::vector<double> x, y;
  std::vector<bool> outlier;
};

LineData makeData(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, kSigma);
  std::uniform_real_distribution<double> offset(3.0, 8.0);
  LineData d;
  const int n = 50;
  for (int i = 0; i < n; ++i) {
    d.x.push_back(10.0 * i / (n - 1));
    d.y.push_back(kA * d.x.back() + kB + noise(rng));
  }
  std::vector<int> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::shuffle(idx.begin(), idx.end(), rng);
  d.outlier.assign(n, false);
  for (int i = 0; i < 15; ++i) {
    d.outlier[idx[i]] = true;
    d.y[idx[i]] += offset(rng);
  }
  return d;
}

// Standard deviations of (a, b) for a least-squares fit to the inliers alone.
Eigen::Vector2d inlierSigmas(const LineData& d) {
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    if (d.outlier[i]) continue;
    const Eigen::Vector2d j(d.x[i], 1.0);
    H += j * j.transpose() / (kSigma * kSigma);
  }
  return H.inverse().diagonal().cwiseSqrt();
}

BatchSolverOptions solverOptions() {
  BatchSolverOptions o;
  o.method = BatchSolverOptions::Method::kLevenbergMarquardt;
  o.max_iterations = 200;
  return o;
}

Eigen::Vector2d fitMEstimator(const LineData& d, const RobustKernelPtr& kernel, const Eigen::Vector2d& start) {
  FactorGraph graph;
  for (std::size_t i = 0; i < d.x.size(); ++i) graph.push_back(std::make_shared<PointOnLineFactor>(d.x[i], d.y[i], kernel));
  Values values;
  values.insertVector(kLine, start);
  const BatchSolverSummary s = solveBatch(graph, values, solverOptions());
  EXPECT_TRUE(s.success) << s.message;
  return values.at(kLine);
}

struct SwitchFit {
  Eigen::Vector2d line;
  std::vector<double> switches;
};

SwitchFit fitSwitchable(const LineData& d, const SwitchParameters& p, const Eigen::Vector2d& start) {
  FactorGraph graph;
  Values values;
  values.insertVector(kLine, start);
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    const Key s = symbol('s', i);
    values.insertVector(s, Eigen::VectorXd::Constant(1, p.gamma));
    graph.push_back(std::make_shared<SwitchableFactor>(std::make_shared<PointOnLineFactor>(d.x[i], d.y[i], nullptr), s));
    graph.push_back(std::make_shared<SwitchPriorFactor>(s, p));
  }
  const BatchSolverSummary summary = solveBatch(graph, values, solverOptions());
  EXPECT_TRUE(summary.success) << summary.message;
  SwitchFit fit{values.at(kLine), {}};
  for (std::size_t i = 0; i < d.x.size(); ++i) fit.switches.push_back(values.at(symbol('s', i))[0]);
  return fit;
}

class RobustLineFit : public ::testing::TestWithParam<unsigned> {
 protected:
  void SetUp() override {
    loaded_ = makeDefaultKernelRegistry();
    ASSERT_TRUE(loaded_.ok()) << loaded_.errors.front();
    data_ = makeData(GetParam());
    sigma_ = inlierSigmas(data_);
    huber_ = fitMEstimator(data_, registry().create("huber")->kernel, Eigen::Vector2d::Zero());
  }
  const KernelRegistry& registry() const { return loaded_.registry; }
  // Error in units of the inlier-only fit's σ, per parameter.
  Eigen::Vector2d errorInSigmas(const Eigen::Vector2d& line) const {
    return ((line - Eigen::Vector2d(kA, kB)).array().abs() / sigma_.array()).matrix();
  }

  DefaultKernelRegistry loaded_;
  LineData data_;
  Eigen::Vector2d sigma_;
  Eigen::Vector2d huber_;
};

TEST_P(RobustLineFit, L2IsPulledOff) {
  const Eigen::Vector2d l2 = fitMEstimator(data_, registry().create("l2")->kernel, Eigen::Vector2d::Zero());
  EXPECT_GT(errorInSigmas(l2).maxCoeff(), 10.0) << l2.transpose();
}

TEST_P(RobustLineFit, SwitchableConstraintsRecoverTheLine) {
  const SwitchFit fit = fitSwitchable(data_, registry().create("switch")->switch_parameters, huber_);
  EXPECT_LT(errorInSigmas(fit.line).maxCoeff(), 3.0) << fit.line.transpose();
  std::vector<double> inlier_switches;
  for (std::size_t i = 0; i < data_.x.size(); ++i) {
    if (data_.outlier[i]) {
      EXPECT_LT(std::abs(fit.switches[i]), 0.05) << "outlier " << i;
    } else {
      inlier_switches.push_back(fit.switches[i]);
    }
  }
  std::nth_element(inlier_switches.begin(), inlier_switches.begin() + inlier_switches.size() / 2,
                   inlier_switches.end());
  EXPECT_GT(inlier_switches[inlier_switches.size() / 2], 0.3);
}

TEST_P(RobustLineFit, MaxMixturesRecoverTheLine) {
  const KernelInstance maxmix = registry().create("maxmix:w=0.9,0.1:s=1,10").value();
  EXPECT_EQ(maxmix.descriptor->family, KernelFamily::kMixture);
  const Eigen::Vector2d line = fitMEstimator(data_, maxmix.kernel, huber_);
  EXPECT_LT(errorInSigmas(line).maxCoeff(), 3.0) << line.transpose();
}

TEST_P(RobustLineFit, RedescendingMEstimatorsRecoverTheLine) {
  for (const char* spec : {"cauchy", "dcs", "tukey", "geman-mcclure", "welsch", "adaptive:alpha=-2"}) {
    const Eigen::Vector2d line = fitMEstimator(data_, registry().create(spec)->kernel, huber_);
    EXPECT_LT(errorInSigmas(line).maxCoeff(), 3.0) << spec << ": " << line.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, RobustLineFit, ::testing::Values(1u, 2u, 3u));

}  // namespace
}  // namespace fixlag
