// Adaptation of the `skew` kernel to the error regime. While the
// EarlyOutlierMonitor sees almost no range early by more than its
// early_sigma, the errors are NLOS delays only (the clean regime), and new
// pseudoranges get `skew` with its early side widened (early × early_factor:
// early ranges are then inliers, so its DCS side needs not guard against
// them) and its late side scaled to the measured width of the LOS errors
// (min(late, late_spread_factor × early spread), in steps of 0.05, so that a
// few kernels are made, not one an epoch). Where the data's σ overstates the
// noise more of each delay is discounted; where σ is right the late side
// stays as given. The clean regime also needs the early spread below
// `max_early_spread`: where σ is right, multipath makes early errors that
// the DCS side should keep discounting. When early outliers appear
// (symmetric faults), new pseudoranges get the parameters as given. Only the
// `skew` kernel adapts. Rationale and figures: docs/robustness.md.
#pragma once

#include <deque>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/core/smoother.hpp"
#include "fixlag/gnss/early_outlier_monitor.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::gnss {

struct SkewAdaptationOptions {
  bool enabled = true;
  /// Epochs between adding a pseudorange and reading its residual (as the
  /// lock-in guard reads its weights: once newer epochs have refined it).
  int delay_epochs = 10;
  EarlyOutlierMonitorOptions monitor;
  double early_factor = 3.0;        ///< clean regime: early side × this
  double late_spread_factor = 1.2;  ///< clean regime: late side ≤ this × early spread
  double max_early_spread = 0.7;    ///< clean regime only below this early spread

  /// Ok, or what to change.
  Status validate() const;
};

class SkewAdaptation {
 public:
  /// Active only when enabled and `kernel` is `skew` (its parameters early,
  /// late and floor are what the clean-regime kernel starts from).
  SkewAdaptation(const SkewAdaptationOptions& options, const KernelInstance& kernel);

  bool active() const { return active_; }
  /// The clean regime holds: active, the monitor clean and the early spread
  /// below max_early_spread.
  bool clean() const;
  const EarlyOutlierMonitor& monitor() const { return monitor_; }

  /// After an accepted epoch: `factors` are its pseudoranges' robust
  /// factors; the signed whitened residuals of those added delay_epochs
  /// accepted epochs ago are read from `smoother` into the monitor. Does
  /// nothing when inactive.
  void accept(std::vector<FactorId> factors, const Smoother& smoother);
  /// Same with the residuals given (for the oldest epoch waiting): what
  /// accept() does once it has read them.
  void addResiduals(const std::vector<double>& whitened_residuals) { monitor_.addEpoch(whitened_residuals); }

  /// The clean-regime kernel for the monitor's current early spread (made
  /// when the late side changes, else the cached one).
  RobustKernelPtr cleanKernel();
  /// The kernel adaptation proposes: cleanKernel() in the clean regime,
  /// nullptr otherwise.
  RobustKernelPtr proposal();

 private:
  SkewAdaptationOptions options_;
  bool active_ = false;
  double early_ = 0, late_ = 0, floor_ = 0;  ///< the configured skew's parameters
  EarlyOutlierMonitor monitor_;
  std::deque<std::vector<FactorId>> epochs_;  ///< pseudoranges awaiting the monitor
  RobustKernelPtr clean_kernel_;  ///< cached for clean_late_
  double clean_late_ = 0;
};

}  // namespace fixlag::gnss
