// A factor: a measurement that ties some variables together. It knows its
// keys, its residual and the residual's analytic Jacobians; nothing else.
// The smoother whitens with the factor's noise model and weights with its
// robust kernel (if any).
//
// Construction never throws. A factor that cannot be what it was asked to be
// (no key, a failed noise model, or what a derived constructor finds: a
// non-positive dt, a bad layout, ...) is still made, but invalid: status()
// holds the first reason, evaluate() returns false, and the smoothers refuse
// a request holding it (UpdateStatus::kInvalidRequest, the reason in the
// message) without changing anything.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fixlag/core/key.hpp"
#include "fixlag/core/noise_model.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/common/status.hpp"

namespace fixlag {

class Factor {
 public:
  /// `noise` is a NoiseModelPtr or the Result of a NoiseModel factory; a
  /// failed Result, a null model or no key makes the factor invalid (a unit
  /// 1-D noise model stands in, so that noise() and residualDim() stay safe).
  Factor(std::vector<Key> keys, Result<NoiseModelPtr> noise, RobustKernelPtr kernel = nullptr);
  virtual ~Factor() = default;
  Factor(const Factor&) = delete;
  Factor& operator=(const Factor&) = delete;

  /// Ok, or why this factor is invalid ("PseudorangeFactor: variance -1; give
  /// a positive, finite variance"). Only a valid factor may be evaluated.
  const Status& status() const { return status_; }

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

 protected:
  /// Marks the factor invalid with `why` ("<Class>: <what is wrong>; <what to
  /// give>"); the first reason is kept. For derived constructors.
  void invalidate(std::string why);
  /// For a derived factor that is re-filled in place by the one owner that
  /// holds it (LinearFactor::refill): new keys and noise model, reusing the
  /// key storage.
  void assignKeys(std::span<const Key> keys) { keys_.assign(keys.begin(), keys.end()); }
  void assignNoise(NoiseModelPtr noise) { noise_ = std::move(noise); }

 private:
  Status status_;
  std::vector<Key> keys_;
  NoiseModelPtr noise_;
  RobustKernelPtr kernel_;
};

using FactorPtr = std::shared_ptr<const Factor>;

}  // namespace fixlag
