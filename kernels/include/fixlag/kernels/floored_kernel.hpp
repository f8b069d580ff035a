// A kernel whose influence never vanishes: ρ(e) = (ρ_inner(e) + ε·huber₁(e)) / (1 + ε).
// A redescending kernel gives a measurement far from the estimate no pull at
// all; if the estimate itself is wrong (after a burst of faults, say) every
// measurement looks like an outlier and the smoother follows its motion model
// for good. The small convex Huber term keeps a pull of ε/(1 + ε) per
// measurement towards the consensus, which is enough to walk a locked-in
// estimate back while costing little bias when the estimate is right.
#pragma once

#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/kernels/m_estimators.hpp"

namespace fixlag {

class FlooredKernel final : public RobustKernel {
 public:
  /// `epsilon` is the weight of the Huber term (threshold 1 σ), relative to
  /// `inner`. Preconditions (asserted in debug builds): `inner` non-null,
  /// `epsilon` finite and ≥ 0.
  FlooredKernel(RobustKernelPtr inner, double epsilon, std::string name);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return name_; }
  bool isSigned() const override { return inner_->isSigned(); }

 private:
  RobustKernelPtr inner_;
  double epsilon_;
  HuberKernel floor_{1.0};
  std::string name_;
};

}  // namespace fixlag
