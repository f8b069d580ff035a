// SwitchableFactor and SwitchPriorFactor: residuals and analytic Jacobians
// against central finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "fixlag/kernels/switchable_factor.hpp"
#include "fixlag/kernels/m_estimators.hpp"

namespace fixlag {
namespace {

// r = [x0 * x1 − 2, sin(x0) + y] with two variables x (2-D) and y (1-D).
class TwoVariableFactor final : public Factor {
 public:
  TwoVariableFactor(Key x, Key y, RobustKernelPtr kernel = nullptr)
      : Factor({x, y}, NoiseModel::diagonal(Eigen::Vector2d(0.5, 2.0)), std::move(kernel)) {}
  bool evaluate(std::span<const double* const> v, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r[0] = v[0][0] * v[0][1] - 2;
    r[1] = std::sin(v[0][0]) + v[1][0];
    if (!J.empty()) {
      J[0] << v[0][1], v[0][0], std::cos(v[0][0]), 0;
      J[1] << 0, 1;
    }
    return true;
  }
};

Eigen::MatrixXd numericJacobian(const Factor& f, std::vector<Eigen::VectorXd> x, std::size_t which) {
  const int m = f.residualDim();
  Eigen::MatrixXd J(m, x[which].size());
  for (int j = 0; j < x[which].size(); ++j) {
    const double h = 1e-6;
    auto eval = [&](double delta) {
      auto xs = x;
      xs[which][j] += delta;
      std::vector<const double*> ptr;
      for (auto& v : xs) ptr.push_back(v.data());
      Eigen::VectorXd e(m);
      EXPECT_TRUE(f.whitened(ptr, e, {}));
      return e;
    };
    J.col(j) = (eval(h) - eval(-h)) / (2 * h);
  }
  return J;
}

void expectJacobiansMatch(const Factor& f, const std::vector<Eigen::VectorXd>& x) {
  std::vector<const double*> ptr;
  std::vector<Eigen::MatrixXd> J;
  for (const auto& v : x) {
    ptr.push_back(v.data());
    J.emplace_back(f.residualDim(), v.size());
  }
  Eigen::VectorXd e(f.residualDim());
  ASSERT_TRUE(f.whitened(ptr, e, J));
  for (std::size_t i = 0; i < x.size(); ++i)
    EXPECT_LT((J[i] - numericJacobian(f, x, i)).norm(), 1e-7) << "key " << i << "\n" << J[i];
}

TEST(SwitchableFactor, ResidualIsClampedSwitchTimesWhitenedInner) {
  const Key x = symbol('x', 0), y = symbol('y', 0), s = symbol('s', 0);
  auto inner = std::make_shared<TwoVariableFactor>(x, y);
  const SwitchableFactor f(inner, s);
  EXPECT_EQ(f.keys(), (std::vector<Key>{x, y, s}));
  EXPECT_EQ(f.switchKey(), s);
  EXPECT_EQ(f.residualDim(), 2);
  const Eigen::Vector2d xv(1.3, -0.4);
  const Eigen::VectorXd yv = Eigen::VectorXd::Constant(1, 0.7);
  for (double sv : {-0.5, 0.0, 0.3, 1.0, 1.8}) {
    const Eigen::VectorXd sw = Eigen::VectorXd::Constant(1, sv);
    const double* ptr[] = {xv.data(), yv.data(), sw.data()};
    Eigen::VectorXd e(2), ei(2);
    ASSERT_TRUE(f.whitened(ptr, e, {}));
    ASSERT_TRUE(inner->whitened(std::span<const double* const>(ptr, 2), ei, {}));
    EXPECT_LT((e - std::clamp(sv, 0.0, 1.0) * ei).norm(), 1e-15) << sv;
  }
}

TEST(SwitchableFactor, JacobiansMatchFiniteDifferences) {
  const Key x = symbol('x', 0), y = symbol('y', 0), s = symbol('s', 0);
  const SwitchableFactor f(std::make_shared<TwoVariableFactor>(x, y), s);
  for (double sv : {0.05, 0.42, 0.97}) {
    SCOPED_TRACE(sv);
    expectJacobiansMatch(f, {Eigen::Vector2d(1.3, -0.4), Eigen::VectorXd::Constant(1, 0.7),
                             Eigen::VectorXd::Constant(1, sv)});
  }
}

TEST(SwitchableFactor, SwitchCanLeaveGammaAndIsFlatOutsideTheClamp) {
  const Key x = symbol('x', 0), y = symbol('y', 0), s = symbol('s', 0);
  const SwitchableFactor f(std::make_shared<TwoVariableFactor>(x, y), s);
  const Eigen::Vector2d xv(1.3, -0.4);
  const Eigen::VectorXd yv = Eigen::VectorXd::Constant(1, 0.7);
  auto switchColumn = [&](double sv) {
    const Eigen::VectorXd sw = Eigen::VectorXd::Constant(1, sv);
    const double* ptr[] = {xv.data(), yv.data(), sw.data()};
    std::vector<Eigen::MatrixXd> J{Eigen::MatrixXd(2, 2), Eigen::MatrixXd(2, 1), Eigen::MatrixXd(2, 1)};
    Eigen::VectorXd e(2);
    EXPECT_TRUE(f.whitened(ptr, e, J));
    return Eigen::VectorXd(J[2].col(0));
  };
  EXPECT_GT(switchColumn(1.0).norm(), 0.1);  // at γ = 1 the gradient is not zero
  EXPECT_EQ(switchColumn(1.5).norm(), 0.0);
  EXPECT_EQ(switchColumn(-0.5).norm(), 0.0);
  EXPECT_EQ(switchScaleDerivative(0.0), 1.0);
}

TEST(SwitchableFactor, RefusesAnInnerKernelAndRepeatedKeys) {
  const Key x = symbol('x', 0), y = symbol('y', 0);
  // Each is made invalid with a reason, and refuses to evaluate.
  auto expectInvalid = [](const SwitchableFactor& f, const std::string& fragment) {
    EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument);
    const std::string& m = f.status().message();
    EXPECT_EQ(m.rfind("SwitchableFactor: ", 0), 0u) << m;
    EXPECT_NE(m.find(fragment), std::string::npos) << m;
    const double zero[2] = {0.0, 0.0};
    std::vector<const double*> xs(f.keys().size(), zero);
    Eigen::VectorXd e = Eigen::VectorXd::Zero(f.residualDim());
    EXPECT_FALSE(f.evaluate(xs, e, {}));
  };
  expectInvalid(SwitchableFactor(std::make_shared<TwoVariableFactor>(x, y, std::make_shared<HuberKernel>()),
                                 symbol('s', 0)),
                "robust kernel");
  expectInvalid(SwitchableFactor(std::make_shared<TwoVariableFactor>(x, y), y), "is one of the inner");
  expectInvalid(SwitchableFactor(nullptr, y), "null");
  EXPECT_TRUE(SwitchableFactor(std::make_shared<TwoVariableFactor>(x, y), symbol('s', 0)).status().ok());
  const SwitchPriorFactor bad_prior(symbol('s', 0), {1.0, -1.0});
  EXPECT_EQ(bad_prior.status().message().rfind("SwitchPriorFactor: the switch prior's sigma: ", 0), 0u)
      << bad_prior.status().message();
}

TEST(SwitchPriorFactor, IsGaussianAroundGamma) {
  const Key s = symbol('s', 3);
  const SwitchPriorFactor prior(s, {0.8, 0.25});
  const Eigen::VectorXd sv = Eigen::VectorXd::Constant(1, 0.3);
  const double* ptr[] = {sv.data()};
  std::vector<Eigen::MatrixXd> J{Eigen::MatrixXd(1, 1)};
  Eigen::VectorXd e(1);
  ASSERT_TRUE(prior.whitened(ptr, e, J));
  EXPECT_DOUBLE_EQ(e[0], (0.3 - 0.8) / 0.25);
  EXPECT_DOUBLE_EQ(J[0](0, 0), 1 / 0.25);
}

TEST(SwitchableFactor, AddSwitchableFactorFillsTheRequest) {
  UpdateRequest request;
  const Key x = symbol('x', 0), y = symbol('y', 0), s = symbol('s', 0);
  addSwitchableFactor(request, std::make_shared<TwoVariableFactor>(x, y), s, 12.5, {1.0, 2.0});
  ASSERT_EQ(request.variables.size(), 1u);
  EXPECT_EQ(request.variables[0].key, s);
  EXPECT_EQ(request.variables[0].time, 12.5);
  EXPECT_EQ(request.variables[0].initial[0], 1.0);
  EXPECT_FALSE(request.variables[0].is_static);
  ASSERT_EQ(request.factors.size(), 2u);
  EXPECT_NE(dynamic_cast<const SwitchableFactor*>(request.factors[0].get()), nullptr);
  EXPECT_NE(dynamic_cast<const SwitchPriorFactor*>(request.factors[1].get()), nullptr);
}

}  // namespace
}  // namespace fixlag
