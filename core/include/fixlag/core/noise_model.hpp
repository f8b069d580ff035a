// Gaussian noise models. A noise model whitens a residual r into e = W r with
// WᵀW = Σ⁻¹ (W upper triangular: the square-root information matrix), so that
// the factor's cost is ½|e|² before any robust kernel.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>

namespace fixlag {

class NoiseModel {
 public:
  /// Same σ on every axis.
  static std::shared_ptr<const NoiseModel> isotropic(int dim, double sigma);
  /// One σ per axis.
  static std::shared_ptr<const NoiseModel> diagonal(const Eigen::VectorXd& sigmas);
  /// From variances (σ²) per axis.
  static std::shared_ptr<const NoiseModel> fromVariances(const Eigen::VectorXd& variances);
  /// Full covariance Σ (must be symmetric positive definite).
  static std::shared_ptr<const NoiseModel> covariance(const Eigen::MatrixXd& sigma);
  /// Square-root information matrix W (upper triangular, WᵀW = Σ⁻¹).
  static std::shared_ptr<const NoiseModel> sqrtInformation(const Eigen::MatrixXd& W);

  /// Like covariance(), but returns nullptr with a reason in `why` (if not
  /// null) instead of throwing: Σ not square, not finite, not symmetric, not
  /// positive definite, or too badly conditioned to invert.
  static std::shared_ptr<const NoiseModel> tryCovariance(const Eigen::MatrixXd& sigma,
                                                         std::string* why);

  int dim() const { return dim_; }
  /// e = W r, in place.
  void whiten(Eigen::Ref<Eigen::VectorXd> r) const;
  /// J ← W J, in place (rows are residual components).
  void whitenRows(Eigen::Ref<Eigen::MatrixXd> J) const;
  /// W as a dense matrix.
  Eigen::MatrixXd sqrtInformationMatrix() const;

 private:
  enum class Kind { kIsotropic, kDiagonal, kFull };
  NoiseModel(Kind kind, int dim) : kind_(kind), dim_(dim) {}
  Kind kind_;
  int dim_;
  double inv_sigma_ = 1.0;      // isotropic
  Eigen::VectorXd inv_sigmas_;  // diagonal
  Eigen::MatrixXd W_;           // full
};

using NoiseModelPtr = std::shared_ptr<const NoiseModel>;

}  // namespace fixlag
