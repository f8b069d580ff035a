#include "fixlag/core/noise_model.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

namespace fixlag {

namespace {
bool allPositiveFinite(const Eigen::VectorXd& v) {
  for (int i = 0; i < v.size(); ++i)
    if (!(v[i] > 0) || !std::isfinite(v[i])) return false;
  return true;
}
}  // namespace

std::shared_ptr<const NoiseModel> NoiseModel::isotropic(int dim, double sigma) {
  if (dim <= 0 || !(sigma > 0) || !std::isfinite(sigma))
    throw std::invalid_argument("NoiseModel::isotropic: dimension and sigma must be positive");
  auto m = std::shared_ptr<NoiseModel>(new NoiseModel(Kind::kIsotropic, dim));
  m->inv_sigma_ = 1.0 / sigma;
  return m;
}

std::shared_ptr<const NoiseModel> NoiseModel::diagonal(const Eigen::VectorXd& sigmas) {
  if (sigmas.size() == 0 || !allPositiveFinite(sigmas))
    throw std::invalid_argument("NoiseModel::diagonal: every sigma must be positive and finite");
  auto m = std::shared_ptr<NoiseModel>(new NoiseModel(Kind::kDiagonal, int(sigmas.size())));
  m->inv_sigmas_ = sigmas.cwiseInverse();
  return m;
}

std::shared_ptr<const NoiseModel> NoiseModel::fromVariances(const Eigen::VectorXd& variances) {
  if (variances.size() == 0 || !allPositiveFinite(variances))
    throw std::invalid_argument("NoiseModel::fromVariances: every variance must be positive and finite");
  return diagonal(variances.cwiseSqrt());
}

std::shared_ptr<const NoiseModel> NoiseModel::tryCovariance(const Eigen::MatrixXd& sigma,
                                                            std::string* why) {
  auto fail = [&](const char* reason) -> std::shared_ptr<const NoiseModel> {
    if (why) *why = reason;
    return nullptr;
  };
  if (sigma.rows() == 0 || sigma.rows() != sigma.cols()) return fail("covariance must be square and non-empty");
  if (!sigma.allFinite()) return fail("covariance has a non-finite entry");
  if ((sigma - sigma.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + sigma.cwiseAbs().maxCoeff()))
    return fail("covariance is not symmetric");
  // W = chol(Σ⁻¹)ᵀ: from Σ = LLᵀ, Σ⁻¹ = L⁻ᵀL⁻¹, so W = L⁻¹ (lower); use the
  // upper factor of Σ⁻¹ instead to keep W upper triangular.
  Eigen::LLT<Eigen::MatrixXd> llt(sigma);
  if (llt.info() != Eigen::Success) return fail("covariance is not positive definite");
  const Eigen::MatrixXd info = llt.solve(Eigen::MatrixXd::Identity(sigma.rows(), sigma.cols()));
  Eigen::LLT<Eigen::MatrixXd> llt_info(0.5 * (info + info.transpose()));
  if (llt_info.info() != Eigen::Success) return fail("covariance is too badly conditioned");
  auto m = std::shared_ptr<NoiseModel>(new NoiseModel(Kind::kFull, int(sigma.rows())));
  m->W_ = llt_info.matrixU();
  return m;
}

std::shared_ptr<const NoiseModel> NoiseModel::covariance(const Eigen::MatrixXd& sigma) {
  std::string why;
  auto m = tryCovariance(sigma, &why);
  if (!m) throw std::invalid_argument("NoiseModel::covariance: " + why);
  return m;
}

std::shared_ptr<const NoiseModel> NoiseModel::sqrtInformation(const Eigen::MatrixXd& W) {
  if (W.rows() == 0 || W.rows() != W.cols() || !W.allFinite())
    throw std::invalid_argument("NoiseModel::sqrtInformation: W must be square and finite");
  auto m = std::shared_ptr<NoiseModel>(new NoiseModel(Kind::kFull, int(W.rows())));
  m->W_ = W;
  return m;
}

void NoiseModel::whiten(Eigen::Ref<Eigen::VectorXd> r) const {
  switch (kind_) {
    case Kind::kIsotropic: r *= inv_sigma_; break;
    case Kind::kDiagonal: r.array() *= inv_sigmas_.array(); break;
    case Kind::kFull: r = W_ * r; break;
  }
}

void NoiseModel::whitenRows(Eigen::Ref<Eigen::MatrixXd> J) const {
  switch (kind_) {
    case Kind::kIsotropic: J *= inv_sigma_; break;
    case Kind::kDiagonal: J = inv_sigmas_.asDiagonal() * J; break;
    case Kind::kFull: J = W_ * J; break;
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
