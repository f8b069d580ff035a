// A kernel that treats the two signs of a scalar whitened residual
// differently: one kernel for e ≥ 0, another for e < 0 (each evaluated at |e|).
// For a pseudorange, e = (predicted − measured)/σ, so e < 0 is a measured
// range longer than predicted: the sign of every NLOS delay. A kernel that
// is quick to discount late ranges but slow to discount early ones pulls the
// clock down to the earliest consistent ranges instead of splitting the
// difference with the delayed ones. The early side must still drop gross
// faults (they come with either sign): with a convex or slowly redescending
// early side, a few early faults out-pull many late-side inliers.
#pragma once

#include "fixlag/core/robust_kernel.hpp"

namespace fixlag {

class SkewedKernel final : public RobustKernel {
 public:
  /// `early` acts on e ≥ 0, `late` on e < 0. Precondition (asserted in
  /// debug builds): both non-null.
  SkewedKernel(RobustKernelPtr early, RobustKernelPtr late, std::string name);
  double rho(double e) const override;
  double derivative(double e) const override;
  double weight(double e) const override;
  std::string name() const override { return name_; }
  bool isSigned() const override { return true; }

 private:
  RobustKernelPtr early_;
  RobustKernelPtr late_;
  std::string name_;
};

/// The `skew` kernel's default parameters (the registry's defaults too).
inline constexpr double kSkewDefaultEarly = 1.0;
inline constexpr double kSkewDefaultLate = 0.5;
inline constexpr double kSkewDefaultFloor = 0.0;

/// The built-in `skew` kernel: DCS(Φ = early) for e ≥ 0, Cauchy(late) for
/// e < 0, floored with weight `floor` (floored_kernel.hpp; 0 = no floor).
/// Preconditions (asserted in debug builds): `early` and `late` positive and
/// finite, `floor` finite and ≥ 0. The registry's `skew` factory checks
/// values a user gives ("skew:late=0") and says which one is wrong.
RobustKernelPtr makeSkewKernel(double early = kSkewDefaultEarly, double late = kSkewDefaultLate,
                               double floor = kSkewDefaultFloor);

}  // namespace fixlag
