// The one place that says which robustness policy decides a pseudorange's
// kernel when several propose one. Each policy (start window, skew
// adaptation, lock-in guard) only proposes; chooseKernel() decides.
#pragma once

#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::gnss {

/// Who decided a pseudorange's kernel.
enum class KernelRegime {
  kConfigured,      ///< the problem's kernel (ProblemOptions::kernel), on the factor
  kSwitch,          ///< the problem's kernel needs a switch variable
  kStartWindow,     ///< StartWindow::proposal()
  kCleanRegime,     ///< SkewAdaptation::proposal()
  kLockInRecovery,  ///< LockInGuard::proposal()
};

/// What each policy proposes for the epoch's pseudoranges (nullptr: nothing).
struct KernelProposals {
  RobustKernelPtr start_window;
  RobustKernelPtr clean_regime;
  RobustKernelPtr lock_in_recovery;
};

struct KernelDecision {
  KernelRegime regime = KernelRegime::kConfigured;
  /// The kernel to put on the factor; nullptr for kSwitch (the switch is the
  /// robustness) or for a configured plain least squares.
  RobustKernelPtr kernel;
  bool switched() const { return regime == KernelRegime::kSwitch; }
};

/// The order, first that proposes wins:
///  1. lock-in recovery: the estimate is suspected wrong, nothing else is
///     trusted (a convex kernel, so IRLS cannot stay stuck);
///  2. clean regime: skew adapted to NLOS-only errors;
///  3. start window: skew until the estimate has left the first fix's basin;
///  4. the configured kernel: a switch variable when it needs one
///     (`configured.needsSwitchVariable()`), else its kernel.
/// A policy's kernel always goes on the factor: it is never combined with a
/// switch variable. (Clean regime and start window never both propose: one
/// needs `skew`, the other a kernel other than skew.)
KernelDecision chooseKernel(const KernelInstance& configured, const KernelProposals& proposals);

}  // namespace fixlag::gnss
