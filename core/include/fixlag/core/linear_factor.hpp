// A Gaussian factor frozen at a linearization point: what marginalization
// leaves behind. In information form it is ½ δᵀHδ − gᵀδ with
// δ = local(θ_lin, θ) stacked over its keys, so its Jacobian never changes
// (first-estimate Jacobians keep the window consistent).
#pragma once

#include <Eigen/Core>
#include <mutex>
#include <vector>

#include "fixlag/core/factor.hpp"
#include "fixlag/core/manifold.hpp"

namespace fixlag {

class LinearFactor final : public Factor {
 public:
  /// `H` (symmetric, positive semi-definite) and `g` over the stacked tangent
  /// spaces of `keys`, around the ambient values `linearization_point`. One
  /// type and one value per key, H and g of the stacked tangent dimension;
  /// otherwise the factor is invalid (status()).
  LinearFactor(std::vector<Key> keys, std::vector<VariableType> types,
               std::vector<Eigen::VectorXd> linearization_point, Eigen::MatrixXd H,
               Eigen::VectorXd g);

  /// Re-fills this factor in place with new keys, linearization point
  /// (ambient values, one pointer per key) and information, reusing its
  /// storage: no allocation when the sizes are those it had. For an owner
  /// that holds the only reference (the smoother's pool of marginal priors);
  /// not safe while anything else reads the factor. Same checks as the
  /// constructor (invalid on a mismatch).
  void refill(std::span<const Key> keys, std::span<const VariableType> types,
              std::span<const double* const> linearization_point, const Eigen::Ref<const Eigen::MatrixXd>& H,
              const Eigen::Ref<const Eigen::VectorXd>& g);

  const Eigen::MatrixXd& information() const { return H_; }
  const Eigen::VectorXd& informationVector() const { return g_; }
  const std::vector<Eigen::VectorXd>& linearizationPoint() const { return lin_; }
  const std::vector<VariableType>& types() const { return types_; }
  /// Offsets of each key's block in H.
  const std::vector<int>& offsets() const { return offsets_; }
  int totalDim() const { return static_cast<int>(H_.rows()); }

  /// Residual A δ − b with AᵀA = H and Aᵀb = g (A from an eigendecomposition,
  /// so singular H is fine).
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;
  bool isLinear() const override { return true; }

  /// Stacked δ = local(θ_lin, x) for the given ambient values.
  Eigen::VectorXd delta(std::span<const double* const> x) const;
  /// The same into `out`, of the stacked tangent dimension (no allocation).
  void deltaInto(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> out) const;

 private:
  static Result<NoiseModelPtr> unitNoise(const Eigen::MatrixXd& H);
  void computeOffsets();
  void computeSquareRoot() const;
  std::vector<VariableType> types_;
  std::vector<Eigen::VectorXd> lin_;
  std::vector<int> offsets_;
  Eigen::MatrixXd H_;
  Eigen::VectorXd g_;
  // A and b are needed only when the factor is evaluated as a residual (a
  // batch solve of the window); the smoother uses H and g. Made on first use.
  mutable std::mutex sqrt_mutex_;
  mutable bool sqrt_ready_ = false;
  mutable Eigen::MatrixXd A_;
  mutable Eigen::VectorXd b_;
};

}  // namespace fixlag
