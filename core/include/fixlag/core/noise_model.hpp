// Gaussian noise models. A noise model whitens a residual r into e = W r with
// WᵀW = Σ⁻¹ (W upper triangular: the square-root information matrix), so that
// the factor's cost is ½|e|² before any robust kernel.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "fixlag/common/status.hpp"

namespace fixlag {

class NoiseModel;
using NoiseModelPtr = std::shared_ptr<const NoiseModel>;

/// The factories never throw: a σ, variance or matrix they cannot use gives a
/// failed Result (StatusCode::kInvalidArgument) whose message names the
/// factory, what is wrong and what to give. A Factor takes the Result as it
/// is, so a failed noise model makes an invalid factor (Factor::status()).
class NoiseModel {
 public:
  /// Same σ on every axis (dim > 0, σ positive and finite).
  static Result<NoiseModelPtr> isotropic(int dim, double sigma);
  /// One σ per axis (each positive and finite).
  static Result<NoiseModelPtr> diagonal(const Eigen::VectorXd& sigmas);
  /// From variances (σ²) per axis (each positive and finite).
  static Result<NoiseModelPtr> fromVariances(const Eigen::VectorXd& variances);
  /// Full covariance Σ: fails when Σ is not square, not finite, not
  /// symmetric, not positive definite, or too badly conditioned to invert.
  static Result<NoiseModelPtr> covariance(const Eigen::MatrixXd& sigma);
  /// Square-root information matrix W (upper triangular, WᵀW = Σ⁻¹; square
  /// and finite).
  static Result<NoiseModelPtr> sqrtInformation(const Eigen::MatrixXd& W);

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

}  // namespace fixlag
