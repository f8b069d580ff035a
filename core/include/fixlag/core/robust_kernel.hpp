// The robust-kernel hook. A kernel acts on the norm e = |W r| of a factor's
// whitened residual. fixlag applies it by iteratively re-weighted least
// squares: at each linearization the whitened residual and Jacobian are scaled
// by sqrt(w(e)) with w(e) = ρ'(e)/e. It does not apply the Triggs second-order
// correction: for redescending kernels (Cauchy, Tukey, Geman-McClure, DCS,
// max-mixtures) that correction makes the factor's Hessian indefinite once
// e is past the kernel's inflection point, which breaks the Cholesky
// elimination the Bayes tree relies on; IRLS has the same fixed points and
// keeps every clique positive definite. The smoother re-evaluates weights as
// the estimate moves (see SmootherOptions::reweight_threshold).
//
// The named kernels (huber, cauchy, dcs, ...) live in the kernels module
// (fixlag/kernels/); core knows only this interface and the quadratic one.
#pragma once

#include <memory>
#include <string>

namespace fixlag {

class RobustKernel {
 public:
  virtual ~RobustKernel() = default;
  /// ρ(e) ≥ 0 with ρ(0) = 0; the quadratic kernel is e²/2.
  virtual double rho(double e) const = 0;
  /// ρ'(e).
  virtual double derivative(double e) const = 0;
  /// IRLS weight ρ'(e)/e, with weight(0) = 1 for kernels quadratic at 0.
  virtual double weight(double e) const = 0;
  /// A short name for messages ("cauchy").
  virtual std::string name() const = 0;
  /// False (the default): e is the norm |W r| ≥ 0 and ρ is read as symmetric.
  /// True: for a one-dimensional factor e is the signed whitened residual, so
  /// ρ may treat the two signs differently (a pseudorange's NLOS delays only
  /// ever lengthen it); larger factors still pass the norm. ρ'(e)·e ≥ 0 must
  /// hold on both sides so that the IRLS weight stays non-negative.
  virtual bool isSigned() const { return false; }
  /// True when weight() is the same for every e (the quadratic kernel): the
  /// smoother then never re-evaluates it as the estimate moves.
  virtual bool hasConstantWeight() const { return false; }
};

/// The argument the kernel takes for a whitened residual `e` (see isSigned()).
template <class Vector>
double kernelArgument(const RobustKernel& kernel, const Vector& e) {
  return kernel.isSigned() && e.size() == 1 ? e[0] : e.norm();
}

using RobustKernelPtr = std::shared_ptr<const RobustKernel>;

/// ρ(e) = e²/2: what a factor without a kernel has.
class QuadraticKernel final : public RobustKernel {
 public:
  double rho(double e) const override { return 0.5 * e * e; }
  double derivative(double e) const override { return e; }
  double weight(double) const override { return 1.0; }
  std::string name() const override { return "l2"; }
  bool hasConstantWeight() const override { return true; }
};

}  // namespace fixlag
