// Start window: for the first seconds of a drive, pseudoranges get the
// `skew` kernel (default parameters, no switch variables) instead of a
// redescending kernel. A redescending kernel settles in the basin it starts
// in, and the epoch-0 fix it starts from can be far off under faults; skew,
// whose late side discounts NLOS delays, pulls the estimate out within the
// window. Rationale and figures: docs/robustness.md.
#pragma once

#include <optional>

#include "fixlag/common/status.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::gnss {

struct StartWindowOptions {
  /// Length of the window (s), counted from the first accepted epoch with
  /// pseudoranges; 0: no window, the problem's kernel from the first epoch.
  double duration_s = 10.0;

  /// Ok, or what to change ("start window duration_s must be finite and >= 0").
  Status validate() const;
};

class StartWindow {
 public:
  /// Open only for `kernel`s it replaces: those that can lock in
  /// (mayLockIn(), lock_in_guard.hpp) other than `skew` itself, and only
  /// with the NLOS-aware initial fix (`nlos_aware_initial_fix`), whose
  /// estimate skew continues from.
  StartWindow(const StartWindowOptions& options, const KernelInstance& kernel, bool nlos_aware_initial_fix);

  /// True when the window replaces this problem's kernel at all.
  bool applies() const { return applies_; }
  /// The window is open at `time`: until an epoch with pseudoranges is
  /// accepted every epoch would be the first, so it is open then too.
  bool open(double time) const;
  /// An epoch at `time` was accepted; the first one with pseudoranges
  /// (`had_pseudoranges`) starts the window.
  void accept(double time, bool had_pseudoranges);
  /// Time of the first accepted epoch with pseudoranges, if any.
  const std::optional<double>& startTime() const { return start_time_; }

  /// The kernel the window proposes at `time`: skew with its defaults while
  /// open, nullptr otherwise.
  RobustKernelPtr proposal(double time);

 private:
  StartWindowOptions options_;
  bool applies_ = false;
  std::optional<double> start_time_;
  RobustKernelPtr kernel_;  ///< made on first use
};

}  // namespace fixlag::gnss
