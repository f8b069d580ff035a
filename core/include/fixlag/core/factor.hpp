// A factor: a measurement that ties some variables together. It knows its
// keys, its residual and the residual's analytic Jacobians; nothing else.
// The smoother whitens with the factor's noise model and weights with its
// robust kernel (if any).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <vector>

#include "fixlag/core/key.hpp"
#include "fixlag/core/noise_model.hpp"
#include "fixlag/core/robust_kernel.hpp"

namespace fixlag {

class Factor {
 public:
  Factor(std::vector<Key> keys, NoiseModelPtr noise, RobustKernelPtr kernel = nullptr);
  virtual ~Factor() = default;
  Factor(const Factor&) = delete;
  Factor& operator=(const Factor&) = delete;

  const std::vector<Key>& keys() const { return keys_; }
  int residualDim() const { return noise_->dim(); }
  const NoiseModel& noise() const { return *noise_; }
  const NoiseModelPtr& noisePtr() const { return noise_; }
  /// The robust kernel, or nullptr for a plain Gaussian factor.
  const RobustKernel* kernel() const { return kernel_.get(); }
  const RobustKernelPtr& kernelPtr() const { return kernel_; }

  /// Computes the (unwhitened) residual at the values `x` of keys() (ambient
  /// numbers of each variable, in the order of keys()). If `jacobians` is not
  /// empty, also fills jacobians[i] (residualDim() x tangent dim of key i,
  /// already sized by the caller) with d residual / d tangent of key i.
  /// Returns false when the residual cannot be computed (the smoother then
  /// refuses the update with UpdateStatus::kNonFinite). Must not throw.
  virtual bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                        std::span<Eigen::MatrixXd> jacobians) const = 0;

  /// Whitened residual and Jacobians (noise model applied, no kernel).
  bool whitened(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> e,
                std::span<Eigen::MatrixXd> jacobians) const;

  /// True for factors that carry a fixed linearization (the marginal prior).
  virtual bool isLinear() const { return false; }

 private:
  std::vector<Key> keys_;
  NoiseModelPtr noise_;
  RobustKernelPtr kernel_;
};

using FactorPtr = std::shared_ptr<const Factor>;

}  // namespace fixlag
