// Whitening: WᵀW = Σ⁻¹ and e = W r for every kind of noise model.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <string>

#include "fixlag/core/noise_model.hpp"

namespace fixlag {
namespace {

// Checks the model against the covariance it should represent.
void expectWhitens(const NoiseModel& m, const Eigen::MatrixXd& Sigma) {
  const int n = static_cast<int>(Sigma.rows());
  ASSERT_EQ(m.dim(), n);
  const Eigen::MatrixXd W = m.sqrtInformationMatrix();
  const Eigen::MatrixXd info = Sigma.inverse();
  EXPECT_TRUE((W.transpose() * W).isApprox(info, 1e-10));
  // Upper triangular (square-root information form).
  EXPECT_TRUE(W.triangularView<Eigen::StrictlyLower>().toDenseMatrix().isZero(1e-14));
  const Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(n, -1.5, 2.0);
  Eigen::VectorXd e = r;
  m.whiten(e);
  EXPECT_TRUE(e.isApprox(W * r, 1e-12));
  // ½|e|² is the Gaussian's negative log-likelihood: ½ rᵀΣ⁻¹r.
  EXPECT_NEAR(e.squaredNorm(), r.dot(info * r), 1e-10 * r.dot(info * r));
  Eigen::MatrixXd J = Eigen::MatrixXd::Random(n, 3);
  Eigen::MatrixXd WJ = J;
  m.whitenRows(WJ);
  EXPECT_TRUE(WJ.isApprox(W * J, 1e-12));
}

// The model a factory returned; fails the test (and gives null) on a failure.
NoiseModelPtr made(const Result<NoiseModelPtr>& m) {
  EXPECT_TRUE(m.ok()) << m.status().message();
  return m.ok() ? m.value() : nullptr;
}

TEST(NoiseModel, Isotropic) {
  auto m = made(NoiseModel::isotropic(3, 0.5));
  ASSERT_TRUE(m);
  expectWhitens(*m, 0.25 * Eigen::MatrixXd::Identity(3, 3));
}

TEST(NoiseModel, DiagonalAndVariances) {
  Eigen::VectorXd s(3);
  s << 0.1, 2.0, 30.0;
  expectWhitens(*made(NoiseModel::diagonal(s)), Eigen::MatrixXd(s.array().square().matrix().asDiagonal()));
  expectWhitens(*made(NoiseModel::fromVariances(s)), Eigen::MatrixXd(s.asDiagonal()));
}

TEST(NoiseModel, FullCovariance) {
  Eigen::MatrixXd A(3, 3);
  A << 2.0, 0.3, -0.1, 0.0, 1.0, 0.4, 0.2, -0.5, 0.7;
  const Eigen::MatrixXd Sigma = A * A.transpose() + 0.1 * Eigen::MatrixXd::Identity(3, 3);
  auto m = made(NoiseModel::covariance(Sigma));
  ASSERT_TRUE(m);
  expectWhitens(*m, Sigma);
}

TEST(NoiseModel, SqrtInformation) {
  Eigen::MatrixXd W(2, 2);
  W << 2.0, 0.5, 0.0, 3.0;
  const Eigen::MatrixXd Sigma = (W.transpose() * W).inverse();
  expectWhitens(*made(NoiseModel::sqrtInformation(W)), Sigma);
}

// A failure is an invalid argument whose message names the factory, says what
// is wrong (`fragment`) and what to give.
void expectRefused(const Result<NoiseModelPtr>& m, const std::string& factory,
                   const std::string& fragment) {
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument);
  const std::string& why = m.status().message();
  EXPECT_EQ(why.rfind("NoiseModel::" + factory + ": ", 0), 0u) << why;
  EXPECT_NE(why.find(fragment), std::string::npos) << why;
  EXPECT_NE(why.find("; give"), std::string::npos) << why;
}

TEST(NoiseModel, CovarianceRefusesWithAReason) {
  Eigen::MatrixXd indefinite(2, 2);
  indefinite << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3 and −1
  expectRefused(NoiseModel::covariance(indefinite), "covariance", "not positive definite");
  Eigen::MatrixXd singular(2, 2);
  singular << 1.0, 1.0, 1.0, 1.0;
  expectRefused(NoiseModel::covariance(singular), "covariance", "not positive definite");
  Eigen::MatrixXd nan = Eigen::MatrixXd::Identity(2, 2);
  nan(0, 1) = nan(1, 0) = std::numeric_limits<double>::quiet_NaN();
  expectRefused(NoiseModel::covariance(nan), "covariance", "non-finite");
  Eigen::MatrixXd inf = Eigen::MatrixXd::Identity(2, 2);
  inf(1, 1) = std::numeric_limits<double>::infinity();
  expectRefused(NoiseModel::covariance(inf), "covariance", "non-finite");
  Eigen::MatrixXd asym(2, 2);
  asym << 1.0, 0.5, -0.5, 1.0;
  expectRefused(NoiseModel::covariance(asym), "covariance", "not symmetric");
  expectRefused(NoiseModel::covariance(Eigen::MatrixXd(2, 3)), "covariance", "not square");
}

TEST(NoiseModel, FactoriesRefuseBadSigmas) {
  expectRefused(NoiseModel::isotropic(2, 0.0), "isotropic", "sigma 0");
  expectRefused(NoiseModel::isotropic(2, -1.0), "isotropic", "sigma -1");
  expectRefused(NoiseModel::isotropic(0, 1.0), "isotropic", "dimension 0");
  Eigen::VectorXd s(2);
  s << 1.0, std::numeric_limits<double>::quiet_NaN();
  expectRefused(NoiseModel::diagonal(s), "diagonal", "not positive and finite");
  expectRefused(NoiseModel::fromVariances(Eigen::Vector2d(1.0, -2.0)), "fromVariances",
                "not positive and finite");
  expectRefused(NoiseModel::sqrtInformation(Eigen::MatrixXd(2, 3)), "sqrtInformation", "not square");
}

}  // namespace
}  // namespace fixlag
