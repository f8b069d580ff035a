#include "fixlag/core/noise_model.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <string>

namespace fixlag {

namespace {

// x = W x for a column x. W x cannot be written over x without a
// temporary; one of a measurement's size lives on the stack, so that
// whitening allocates nothing in the smoother's warm update.
constexpr int kStackDim = 32;
template <class Column>
void multiplyInPlace(const Eigen::MatrixXd& W, Column&& x) {
  if (W.rows() > kStackDim) {
    x = W * x;
    return;
  }
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kStackDim, 1> tmp(W.rows());
  tmp.noalias() = W * x;
  x = tmp;
}

}  // namespace

namespace {
bool allPositiveFinite(const Eigen::VectorXd& v) {
  for (int i = 0; i < v.size(); ++i)
    if (!(v[i] > 0) || !std::isfinite(v[i])) return false;
  return true;
}

std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

Status invalid(const char* factory, const std::string& what) {
  return Status::invalidArgument(std::string("NoiseModel::") + factory + ": " + what);
}
}  // namespace

Result<NoiseModelPtr> NoiseModel::isotropic(int dim, double sigma) {
  if (dim <= 0)
    return invalid("isotropic", "dimension " + std::to_string(dim) + "; give at least 1");
  if (!(sigma > 0) || !std::isfinite(sigma))
    return invalid("isotropic", "sigma " + shown(sigma) + "; give a positive, finite sigma");
  auto m = std::shared_ptr<NoiseModel>(new NoiseModel(Kind::kIsotropic, dim));
  m->inv_sigma_ = 1.0 / sigma;
  return NoiseModelPtr(std::move(m));
}

Result<NoiseModelPtr> NoiseModel::diagonal(const Eigen::VectorXd& sigmas) {
  if (sigmas.size() == 0 || !allPositiveFinite(sigmas))
    return invalid("diagonal", "a sigma is not positive and finite (or none is given); give one "
                               "positive, finite sigma per axis");
  auto m = std::shared_ptr<NoiseModel>(new NoiseModel(Kind::kDiagonal, int(sigmas.size())));
  m->inv_sigmas_ = sigmas.cwiseInverse();
  return NoiseModelPtr(std::move(m));
}

Result<NoiseModelPtr> NoiseModel::fromVariances(const Eigen::VectorXd& variances) {
  if (variances.size() == 0 || !allPositiveFinite(variances))
    return invalid("fromVariances", "a variance is not positive and finite (or none is given); "
                                    "give one positive, finite variance per axis");
  return diagonal(variances.cwiseSqrt());
}

Result<NoiseModelPtr> NoiseModel::covariance(const Eigen::MatrixXd& sigma) {
  auto fail = [](const char* what) { return invalid("covariance", what); };
  if (sigma.rows() == 0 || sigma.rows() != sigma.cols())
    return fail("covariance is empty or not square; give an n x n matrix, n >= 1");
  if (!sigma.allFinite()) return fail("covariance has a non-finite entry; give finite entries");
  if ((sigma - sigma.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + sigma.cwiseAbs().maxCoeff()))
    return fail("covariance is not symmetric; give a symmetric matrix");
  // W = chol(Σ⁻¹)ᵀ: from Σ = LLᵀ, Σ⁻¹ = L⁻ᵀL⁻¹, so W = L⁻¹ (lower); use the
  // upper factor of Σ⁻¹ instead to keep W upper triangular.
  Eigen::LLT<Eigen::MatrixXd> llt(sigma);
  if (llt.info() != Eigen::Success)
    return fail("covariance is not positive definite; give a positive definite matrix");
  const Eigen::MatrixXd info = llt.solve(Eigen::MatrixXd::Identity(sigma.rows(), sigma.cols()));
  Eigen::LLT<Eigen::MatrixXd> llt_info(0.5 * (info + info.transpose()));
  if (llt_info.info() != Eigen::Success)
    return fail("covariance is too badly conditioned to invert; give a better conditioned matrix");
  auto m = std::shared_ptr<NoiseModel>(new NoiseModel(Kind::kFull, int(sigma.rows())));
  m->W_ = llt_info.matrixU();
  return NoiseModelPtr(std::move(m));
}

Result<NoiseModelPtr> NoiseModel::sqrtInformation(const Eigen::MatrixXd& W) {
  if (W.rows() == 0 || W.rows() != W.cols() || !W.allFinite())
    return invalid("sqrtInformation", "W is empty, not square or not finite; give a finite n x n "
                                      "matrix, n >= 1");
  auto m = std::shared_ptr<NoiseModel>(new NoiseModel(Kind::kFull, int(W.rows())));
  m->W_ = W;
  return NoiseModelPtr(std::move(m));
}

void NoiseModel::whiten(Eigen::Ref<Eigen::VectorXd> r) const {
  switch (kind_) {
    case Kind::kIsotropic: r *= inv_sigma_; break;
    case Kind::kDiagonal: r.array() *= inv_sigmas_.array(); break;
    case Kind::kFull: multiplyInPlace(W_, r); break;
  }
}

void NoiseModel::whitenRows(Eigen::Ref<Eigen::MatrixXd> J) const {
  switch (kind_) {
    case Kind::kIsotropic: J *= inv_sigma_; break;
    case Kind::kDiagonal: J.array().colwise() *= inv_sigmas_.array(); break;
    case Kind::kFull:
      for (Eigen::Index j = 0; j < J.cols(); ++j) multiplyInPlace(W_, J.col(j));
      break;
  }
}

Eigen::MatrixXd NoiseModel::sqrtInformationMatrix() const {
  switch (kind_) {
    case Kind::kIsotropic: return inv_sigma_ * Eigen::MatrixXd::Identity(dim_, dim_);
    case Kind::kDiagonal: return inv_sigmas_.asDiagonal();
    case Kind::kFull: break;
  }
  return W_;
}

}  // namespace fixlag
