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

TEST(NoiseModel, Isotropic) {
  auto m = NoiseModel::isotropic(3, 0.5);
  expectWhitens(*m, 0.25 * Eigen::MatrixXd::Identity(3, 3));
}

TEST(NoiseModel, DiagonalAndVariances) {
  Eigen::VectorXd s(3);
  s << 0.1, 2.0, 30.0;
  expectWhitens(*NoiseModel::diagonal(s), Eigen::MatrixXd(s.array().square().matrix().asDiagonal()));
  expectWhitens(*NoiseModel::fromVariances(s), Eigen::MatrixXd(s.asDiagonal()));
}

TEST(NoiseModel, FullCovariance) {
  Eigen::MatrixXd A(3, 3);
  A << 2.0, 0.3, -0.1, 0.0, 1.0, 0.4, 0.2, -0.5, 0.7;
  const Eigen::MatrixXd Sigma = A * A.transpose() + 0.1 * Eigen::MatrixXd::Identity(3, 3);
  expectWhitens(*NoiseModel::covariance(Sigma), Sigma);
  std::string why;
  auto m = NoiseModel::tryCovariance(Sigma, &why);
  ASSERT_TRUE(m);
  expectWhitens(*m, Sigma);
}

TEST(NoiseModel, SqrtInformation) {
  Eigen::MatrixXd W(2, 2);
  W << 2.0, 0.5, 0.0, 3.0;
  const Eigen::MatrixXd Sigma = (W.transpose() * W).inverse();
  expectWhitens(*NoiseModel::sqrtInformation(W), Sigma);
}

TEST(NoiseModel, TryCovarianceRejectsWithAReason) {
  std::string why;
  Eigen::MatrixXd indefinite(2, 2);
  indefinite << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3 and −1
  EXPECT_FALSE(NoiseModel::tryCovariance(indefinite, &why));
  EXPECT_FALSE(why.empty());

  why.clear();
  Eigen::MatrixXd singular(2, 2);
  singular << 1.0, 1.0, 1.0, 1.0;
  EXPECT_FALSE(NoiseModel::tryCovariance(singular, &why));
  EXPECT_FALSE(why.empty());

  why.clear();
  Eigen::MatrixXd nan = Eigen::MatrixXd::Identity(2, 2);
  nan(0, 1) = nan(1, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(NoiseModel::tryCovariance(nan, &why));
  EXPECT_FALSE(why.empty());

  why.clear();
  Eigen::MatrixXd inf = Eigen::MatrixXd::Identity(2, 2);
  inf(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(NoiseModel::tryCovariance(inf, &why));
  EXPECT_FALSE(why.empty());

  why.clear();
  Eigen::MatrixXd asym(2, 2);
  asym << 1.0, 0.5, -0.5, 1.0;
  EXPECT_FALSE(NoiseModel::tryCovariance(asym, &why));
  EXPECT_FALSE(why.empty());

  why.clear();
  EXPECT_FALSE(NoiseModel::tryCovariance(Eigen::MatrixXd(2, 3), &why));
  EXPECT_FALSE(why.empty());
}

TEST(NoiseModel, FactoriesThrowOnBadSigmas) {
  EXPECT_THROW(NoiseModel::isotropic(2, 0.0), std::invalid_argument);
  EXPECT_THROW(NoiseModel::isotropic(2, -1.0), std::invalid_argument);
  Eigen::VectorXd s(2);
  s << 1.0, std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(NoiseModel::diagonal(s), std::invalid_argument);
  Eigen::MatrixXd bad(2, 2);
  bad << 1.0, 2.0, 2.0, 1.0;
  EXPECT_THROW(NoiseModel::covariance(bad), std::invalid_argument);
}

}  // namespace
}  // namespace fixlag
