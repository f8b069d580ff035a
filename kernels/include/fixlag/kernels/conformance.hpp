// The conformance check every kernel passes before a registry accepts it
// (built-in or plug-in alike), run at the kernel's default parameters:
//   ρ(0) = 0 and weight(0) = 1 (quadratic with unit curvature at 0),
//   finite ρ, ρ', w for e in ±[0, 1e6] (log-spaced),
//   ρ ≥ 0, and ρ(−e) = ρ(e) when the kernel declares itself symmetric,
//   ρ' consistent with finite differences of ρ (one-sided differences
//   bracket ρ' at a kink, so max-mixture's branch switch is accepted),
//   weight = ρ'/e away from 0.
#pragma once

#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/kernels/kernel_descriptor.hpp"

namespace fixlag {

/// The residuals the checks sample: 0 and ±10^k for k in [-6, 6], log-spaced.
std::vector<double> conformanceResiduals();

/// Success when the kernel conforms; otherwise the first violation found
/// ("weight(0) = 0.25, expected 1"): numerical for a non-finite or negative
/// value or an exception, invalid argument for a shape the kernel does not have.
Status checkKernelConformance(const RobustKernel& kernel, const KernelFlags& flags);

/// The subset that holds for any parameter choice (a max-mixture whose
/// first component has σ ≠ 1 has weight(0) ≠ 1 by design): finite outputs
/// and ρ ≥ 0 over the same residuals, failing as numerical. Run on every
/// created instance.
Status checkKernelFinite(const RobustKernel& kernel);

}  // namespace fixlag
