// The batch solver against closed forms and an independent dense solve.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "fixlag/core/batch_solver.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

using test::LinearMeasurement;
using test::RangeFactor;

// Stacked whitened residual and Jacobian of a vector-only graph, columns in `keys` order.
void stack(const FactorGraph& graph, const Values& values, const std::vector<Key>& keys,
           Eigen::VectorXd& e, Eigen::MatrixXd& J) {
  std::vector<int> off;
  int n = 0;
  for (Key k : keys) {
    off.push_back(n);
    n += values.type(k).dim;
  }
  int m = 0;
  for (const auto& f : graph) m += f->residualDim();
  e.setZero(m);
  J.setZero(m, n);
  int row = 0;
  for (const auto& f : graph) {
    std::vector<const double*> x;
    std::vector<Eigen::MatrixXd> Jf;
    for (Key k : f->keys()) {
      x.push_back(values.at(k).data());
      Jf.emplace_back(f->residualDim(), values.type(k).dim);
    }
    Eigen::VectorXd r(f->residualDim());
    ASSERT_TRUE(f->whitened(x, r, Jf));
    e.segment(row, r.size()) = r;
    for (std::size_t i = 0; i < f->keys().size(); ++i) {
      const auto col = std::find(keys.begin(), keys.end(), f->keys()[i]) - keys.begin();
      J.block(row, off[static_cast<std::size_t>(col)], r.size(), Jf[i].cols()) += Jf[i];
    }
    row += static_cast<int>(r.size());
  }
}

// Plain dense Gauss-Newton on vector variables, for reference.
Values denseGaussNewton(const FactorGraph& graph, Values values, const std::vector<Key>& keys) {
  for (int it = 0; it < 100; ++it) {
    Eigen::VectorXd e;
    Eigen::MatrixXd J;
    stack(graph, values, keys, e, J);
    const Eigen::VectorXd d = (J.transpose() * J).ldlt().solve(-J.transpose() * e);
    int off = 0;
    for (Key k : keys) {
      Values::Entry* v = values.find(k);
      v->value += d.segment(off, v->type.dim);
      off += v->type.dim;
    }
    if (d.cwiseAbs().maxCoeff() < 1e-13) break;
  }
  return values;
}

TEST(BatchSolver, LinearLeastSquaresEqualsNormalEquations) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  auto randm = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) M(i, j) = n01(rng);
    return M;
  };
  const std::vector<Key> keys{symbol('a', 0), symbol('a', 1), symbol('a', 2), symbol('a', 3)};
  const std::vector<int> dims{2, 3, 1, 2};
  FactorGraph graph;
  Values values;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    values.insertVector(keys[i], Eigen::VectorXd::Zero(dims[i]));
    graph.push_back(std::make_shared<LinearMeasurement>(
        std::vector<Key>{keys[i]}, std::vector<Eigen::MatrixXd>{randm(dims[i], dims[i])},
        randm(dims[i], 1), NoiseModel::isotropic(dims[i], 0.5)));
  }
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    Eigen::MatrixXd cov = randm(3, 3);
    cov = cov * cov.transpose() + Eigen::MatrixXd::Identity(3, 3);
    graph.push_back(std::make_shared<LinearMeasurement>(
        std::vector<Key>{keys[i], keys[i + 1]},
        std::vector<Eigen::MatrixXd>{randm(3, dims[i]), randm(3, dims[i + 1])}, randm(3, 1),
        NoiseModel::covariance(cov)));
  }
  // Closed form: x = (JᵀJ)⁻¹ Jᵀ(−e₀) with e₀ the whitened residual at 0.
  Eigen::VectorXd e0;
  Eigen::MatrixXd J;
  stack(graph, values, keys, e0, J);
  const Eigen::VectorXd x = (J.transpose() * J).inverse() * (-J.transpose() * e0);

  for (auto method : {BatchSolverOptions::Method::kGaussNewton,
                      BatchSolverOptions::Method::kLevenbergMarquardt}) {
    Values sol = values;
    BatchSolverOptions opt;
    opt.method = method;
    const auto summary = solveBatch(graph, sol, opt);
    EXPECT_TRUE(summary.success) << summary.message;
    int off = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      EXPECT_TRUE(test::nearRel(sol.at(keys[i]), x.segment(off, dims[i]), 1e-9));
      off += dims[i];
    }
    const double expected_cost = 0.5 * (J * x + e0).squaredNorm();
    EXPECT_NEAR(summary.final_cost, expected_cost, 1e-9 * (1 + expected_cost));
    EXPECT_NEAR(summary.initial_cost, 0.5 * e0.squaredNorm(), 1e-9 * e0.squaredNorm());
  }
}

// 2D points, each ranged to four beacons, chained by noisy relative measurements.
struct RangeProblem {
  FactorGraph graph;
  Values truth, initial;
  std::vector<Key> keys;
};

RangeProblem makeRangeProblem(double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<Eigen::Vector2d> beacons{{0, 0}, {50, 0}, {0, 40}, {60, 50}};
  RangeProblem p;
  for (int i = 0; i < 6; ++i) {
    const Key k = symbol('p', static_cast<std::uint64_t>(i));
    const Eigen::Vector2d t(10 + 5 * i, 15 + 2 * i * (i % 2 ? 1 : -1));
    p.keys.push_back(k);
    p.truth.insertVector(k, t);
    p.initial.insertVector(k, t + Eigen::Vector2d(3 * u(rng), 3 * u(rng)));
    for (const auto& b : beacons)
      p.graph.push_back(std::make_shared<RangeFactor>(k, b, (t - b).norm() + noise(rng), sigma > 0 ? sigma : 0.1));
    if (i > 0) {
      const Key prev = p.keys[static_cast<std::size_t>(i - 1)];
      const Eigen::Vector2d z = t - p.truth.at(prev) + Eigen::Vector2d(noise(rng), noise(rng));
      p.graph.push_back(std::make_shared<LinearMeasurement>(
          std::vector<Key>{prev, k},
          std::vector<Eigen::MatrixXd>{-Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(2, 2)},
          z, NoiseModel::isotropic(2, 0.5)));
    }
  }
  return p;
}

TEST(BatchSolver, RangeProblemNoiseFreeConvergesToTruth) {
  RangeProblem p = makeRangeProblem(0.0, 1);
  for (auto method : {BatchSolverOptions::Method::kGaussNewton,
                      BatchSolverOptions::Method::kLevenbergMarquardt}) {
    Values sol = p.initial;
    BatchSolverOptions opt;
    opt.method = method;
    const auto s = solveBatch(p.graph, sol, opt);
    EXPECT_TRUE(s.success) << s.message;
    EXPECT_GT(s.iterations, 1);
    EXPECT_LT(s.final_cost, 1e-16);
    for (Key k : p.keys) EXPECT_TRUE(test::nearRel(sol.at(k), p.truth.at(k), 1e-8)) << keyToString(k);
  }
}

TEST(BatchSolver, RangeProblemNoisyMatchesDenseGaussNewtonAndLM) {
  RangeProblem p = makeRangeProblem(0.3, 2);
  const Values ref = denseGaussNewton(p.graph, p.initial, p.keys);
  Values gn = p.initial, lm = p.initial;
  BatchSolverOptions opt;
  const auto sg = solveBatch(p.graph, gn, opt);
  opt.method = BatchSolverOptions::Method::kLevenbergMarquardt;
  const auto sl = solveBatch(p.graph, lm, opt);
  EXPECT_TRUE(sg.success) << sg.message;
  EXPECT_TRUE(sl.success) << sl.message;
  EXPECT_GT(sg.final_cost, 0.0);
  EXPECT_NEAR(sg.final_cost, graphCost(p.graph, ref), 1e-9 * sg.final_cost);
  EXPECT_LT(sg.final_cost, sg.initial_cost);
  for (Key k : p.keys) {
    EXPECT_TRUE(test::nearRel(gn.at(k), ref.at(k), 1e-8)) << keyToString(k);
    EXPECT_TRUE(test::nearRel(lm.at(k), ref.at(k), 1e-8)) << keyToString(k);
  }
}

TEST(BatchSolver, LevenbergMarquardtFromAFarStartDoesNotIncreaseCost) {
  RangeProblem p = makeRangeProblem(0.3, 3);
  const Values ref = denseGaussNewton(p.graph, p.initial, p.keys);
  Values far = p.initial;
  for (Key k : p.keys) far.find(k)->value += Eigen::Vector2d(20, -15);
  const double c0 = graphCost(p.graph, far);
  BatchSolverOptions opt;
  opt.method = BatchSolverOptions::Method::kLevenbergMarquardt;
  opt.max_iterations = 200;
  const auto s = solveBatch(p.graph, far, opt);
  EXPECT_NEAR(s.initial_cost, c0, 1e-12 * c0);
  EXPECT_LE(s.final_cost, c0);
  EXPECT_TRUE(s.success) << s.message;
  for (Key k : p.keys) EXPECT_TRUE(test::nearRel(far.at(k), ref.at(k), 1e-7)) << keyToString(k);
}

// Huber: quadratic below k, linear above.
class Huber final : public RobustKernel {
 public:
  explicit Huber(double k) : k_(k) {}
  double rho(double e) const override { return e <= k_ ? 0.5 * e * e : k_ * (e - 0.5 * k_); }
  double derivative(double e) const override { return e <= k_ ? e : k_; }
  double weight(double e) const override { return e <= k_ ? 1.0 : k_ / e; }
  std::string name() const override { return "huber"; }

 private:
  double k_;
};

TEST(BatchSolver, RobustKernelDownWeightsAnOutlier) {
  // A 1D location observed 9 times near 0 and once at 100.
  const std::vector<double> z{0.1, -0.2, 0.05, 0.3, -0.1, 0.0, 0.15, -0.25, 0.2, 100.0};
  const double sigma = 0.2, k = 1.345;
  const Key key = symbol('l', 0);
  auto graphWith = [&](RobustKernelPtr kernel) {
    FactorGraph g;
    for (double zi : z) {
      // RangeFactor to a beacon far to the left is a smooth 1D location measurement.
      Eigen::VectorXd b(1);
      b << -1000.0;
      g.push_back(std::make_shared<RangeFactor>(key, b, zi + 1000.0, sigma, kernel));
    }
    return g;
  };
  Values v0;
  v0.insertVector(key, Eigen::VectorXd::Constant(1, 5.0));

  Values l2 = v0, rob = v0;
  ASSERT_TRUE(solveBatch(graphWith(nullptr), l2).success);
  // IRLS converges linearly: stop on the step, not on the (quadratically small) cost change.
  BatchSolverOptions opt;
  opt.relative_cost_tolerance = 0;
  opt.step_tolerance = 1e-12;
  const auto s = solveBatch(graphWith(std::make_shared<Huber>(k)), rob, opt);
  ASSERT_TRUE(s.success) << s.message;

  double mean = 0;
  for (double zi : z) mean += zi / static_cast<double>(z.size());
  EXPECT_NEAR(l2.at(key)[0], mean, 1e-9);
  // Independent Huber M-estimate: the root of Σ ψ((x − zᵢ)/σ) by bisection.
  auto psi_sum = [&](double x) {
    double s_ = 0;
    for (double zi : z) s_ += std::clamp((x - zi) / sigma, -k, k);
    return s_;
  };
  double lo = -10, hi = 10;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (psi_sum(mid) > 0 ? hi : lo) = mid;
  }
  EXPECT_NEAR(rob.at(key)[0], 0.5 * (lo + hi), 1e-10);
  EXPECT_LT(std::abs(rob.at(key)[0]), 0.2);
  EXPECT_GT(std::abs(l2.at(key)[0]), 5.0);
  // Cost is Σ ρ(|e|).
  double cost = 0;
  for (double zi : z) cost += Huber(k).rho(std::abs(rob.at(key)[0] - zi) / sigma);
  EXPECT_NEAR(s.final_cost, cost, 1e-9 * cost);
}

TEST(BatchSolver, MarginalCovarianceEqualsDenseInverse) {
  RangeProblem p = makeRangeProblem(0.3, 4);
  Values sol = p.initial;
  ASSERT_TRUE(solveBatch(p.graph, sol).success);
  Eigen::VectorXd e;
  Eigen::MatrixXd J;
  stack(p.graph, sol, p.keys, e, J);
  const Eigen::MatrixXd cov = (J.transpose() * J).inverse();
  for (std::size_t i = 0; i < p.keys.size(); ++i) {
    const Eigen::MatrixXd c = batchMarginalCovariance(p.graph, sol, p.keys[i]);
    ASSERT_EQ(c.rows(), 2);
    EXPECT_TRUE(test::nearRel(c, cov.block(2 * static_cast<int>(i), 2 * static_cast<int>(i), 2, 2), 1e-9));
  }
  EXPECT_EQ(batchMarginalCovariance(p.graph, sol, symbol('z', 99)).size(), 0);
}

TEST(BatchSolver, ReportsFailuresWithoutThrowing) {
  RangeProblem p = makeRangeProblem(0.3, 5);
  // A missing variable.
  Values missing = p.initial;
  missing.erase(p.keys[2]);
  BatchSolverSummary s;
  EXPECT_NO_THROW(s = solveBatch(p.graph, missing));
  EXPECT_FALSE(s.success);
  EXPECT_NE(s.message.find(keyToString(p.keys[2])), std::string::npos) << s.message;

  // A variable seen by one range only: rank deficient (2D, one 1D measurement).
  const Key lone = symbol('q', 0);
  Values v = p.initial;
  v.insertVector(lone, Eigen::Vector2d(5, 5));
  FactorGraph g = p.graph;
  g.push_back(std::make_shared<RangeFactor>(lone, Eigen::Vector2d(0, 0), 7.0, 0.1));
  const Values before = v;
  EXPECT_NO_THROW(s = solveBatch(g, v));
  EXPECT_FALSE(s.success);
  EXPECT_NE(s.message.find(keyToString(lone)), std::string::npos) << s.message;
  EXPECT_TRUE(v.at(lone).isApprox(before.at(lone)));
  EXPECT_EQ(batchMarginalCovariance(g, v, lone).size(), 0);

  // An invalid factor (σ = 0): refused with its message, values untouched.
  Values u = p.initial;
  FactorGraph gi = p.graph;
  const auto invalid = std::make_shared<RangeFactor>(p.keys[0], Eigen::Vector2d(0, 0), 7.0, 0.0);
  ASSERT_FALSE(invalid->status().ok());
  gi.push_back(invalid);
  s = solveBatch(gi, u);
  EXPECT_FALSE(s.success);
  EXPECT_NE(s.message.find(invalid->status().message()), std::string::npos) << s.message;
  for (Key k : p.keys) EXPECT_EQ(u.at(k), p.initial.at(k)) << keyToString(k);

  // A non-finite factor.
  Values w = p.initial;
  FactorGraph gn = p.graph;
  gn.push_back(std::make_shared<test::NanFactor>(p.keys[0], 2));
  EXPECT_NO_THROW(s = solveBatch(gn, w));
  EXPECT_FALSE(s.success);
  EXPECT_FALSE(s.message.empty());
}

}  // namespace
}  // namespace fixlag
