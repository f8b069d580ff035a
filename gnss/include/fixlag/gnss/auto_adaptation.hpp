// Online adaptation of the `auto` kernel: every `every` accepted epochs the
// error mixture (fixlag/kernels/error_mixture.hpp) is refitted by maximum
// likelihood to the signed whitened residuals of the pseudoranges still in
// the smoother's window, warm-started from the last fit, and new
// pseudoranges get the kernel of the fitted mixture. A fit that is
// degenerate (too few residuals, all equal), fails or does not improve the
// likelihood leaves the last good mixture in place. Epochs with no fit due
// only store their factor ids, in rings that, once warm, allocate nothing.
// With the kernel's `loo` > 0 the fit reads leave-one-out residuals (see
// residualOf()). With `settle` > 0 a fit is due only once the estimate has
// settled: while it still moves (a start far off, a jump), the window's
// residuals measure the estimate's error, not the ranges', and a mixture
// fitted to them makes a kernel that holds the wrong estimate. The hand-set policies (start window, lock-in guard, skew
// adaptation) do not apply to `auto`: the fit replaces them
// (docs/robustness.md).
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "fixlag/common/status.hpp"
#include "fixlag/core/factor.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/core/smoother.hpp"
#include "fixlag/gnss/ring.hpp"
#include "fixlag/kernels/error_mixture.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::gnss {

struct AutoAdaptationOptions {
  bool enabled = true;
  /// Residuals of at most this many of the newest accepted epochs go into a
  /// fit (0: every epoch whose pseudoranges are still in the window).
  int window_epochs = 0;
  /// At most this many residuals, the newest, go into a fit (its cost is
  /// linear in them).
  std::size_t max_residuals = 600;
  /// min_residuals is the kernel's `min`. Looser than the offline defaults:
  /// the fit is warm-started and repeated every few epochs.
  ErrorMixtureFitOptions fit = onlineFitOptions();

  static ErrorMixtureFitOptions onlineFitOptions() {
    ErrorMixtureFitOptions o;
    o.max_evaluations = 60;
    o.relative_tolerance = 1e-4;
    return o;
  }

  Status validate() const;
};

/// What the last accept() did.
struct AutoFitEvent {
  bool due = false;  ///< a fit was attempted at this epoch
  /// A fit was due but the window had not settled (the kernel's `settle`):
  /// none was attempted and the last good mixture stays.
  bool unsettled = false;
  /// The median |change| of a range's whitened residual since the last fit
  /// due (NaN: none read at both).
  double residual_change = 0;
  MixtureFitOutcome outcome = MixtureFitOutcome::kFailed;
  std::size_t residuals = 0;
  double microseconds = 0;  ///< reading the residuals, the fit and making the kernel
};

/// Counts over a run.
struct AutoFitCounts {
  long attempted = 0, fitted = 0, too_few = 0, no_spread = 0, failed = 0, not_improved = 0;
  long unsettled = 0;  ///< fits due but not attempted: the window had not settled
};

class AutoAdaptation {
 public:
  /// Active when enabled and `kernel` is `auto` (its parameters w, s, mu are
  /// the start, `every` the interval, `min` the residuals a fit needs).
  AutoAdaptation(const AutoAdaptationOptions& options, const KernelInstance& kernel);

  bool active() const { return active_; }
  /// The kernel for new pseudoranges: the last good mixture's (null when inactive).
  const RobustKernelPtr& kernel() const { return kernel_; }
  const ErrorMixture& mixture() const { return mixture_; }
  const AutoFitEvent& lastEvent() const { return last_; }
  const AutoFitCounts& counts() const { return counts_; }

  /// One of the pseudorange factors of the epoch being accepted (before
  /// accept()): `id` the robust factor in the smoother, `gaussian` the same
  /// measurement without a kernel (its Jacobian gives the leverage; null:
  /// the plain residual is read). Does nothing when inactive.
  void addFactor(FactorId id, std::shared_ptr<const Factor> gaussian = nullptr);
  /// After an accepted epoch whose pseudoranges' robust factors went in by
  /// addFactor(): fits when due (every `every` calls); does nothing when
  /// inactive.
  void accept(const Smoother& smoother);
  /// The residuals the last fit due in accept() read, newest epoch first.
  const std::vector<double>& lastFitResiduals() const { return residuals_; }
  /// The fit on given residuals, as accept() does it when due (tests).
  AutoFitEvent fit(const std::vector<double>& whitened_residuals);

 private:
  void dropOldestEpoch();

  AutoAdaptationOptions options_;
  bool active_ = false;
  int every_ = 0;
  ErrorMixture mixture_;
  RobustKernelPtr kernel_;

  struct Entry {
    FactorId id = 0;
    std::shared_ptr<const Factor> gaussian;
    double last = std::numeric_limits<double>::quiet_NaN();  ///< its residual at the last fit due
  };
  /// The residual of `e` as the fit reads it: leave-one-out when the
  /// kernel's `loo` is > 0 (see the .cpp); none when it left the window.
  std::optional<double> residualOf(const Entry& e, const Smoother& smoother);

  Ring<Entry> ids_;                     ///< the epochs' factors, oldest first
  Ring<std::uint32_t> epoch_sizes_;     ///< ids per epoch, oldest first
  std::uint32_t open_ = 0;              ///< ids of the epoch not yet accepted
  std::vector<double> residuals_;       ///< a fit's input, reused
  std::vector<double> changes_;         ///< |residual changes| since the last fit due, reused
  double settle_ = 0;                   ///< the kernel's `settle`
  double prior_strength_ = 0, prior_fade_ = 0;  ///< the kernel's `prior` and `fade`
  double max_leverage_ = 0;             ///< the kernel's `loo`
  Key cov_key_ = 0;                     ///< the variable whose covariance is cached in cov_
  Eigen::MatrixXd cov_;
  std::uint64_t accepted_ = 0;
  AutoFitEvent last_;
  AutoFitCounts counts_;
};

}  // namespace fixlag::gnss
