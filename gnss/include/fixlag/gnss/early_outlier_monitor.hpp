// Tells apart two regimes of pseudorange errors from the sign of the
// residuals. NLOS reception only ever delays a range, so against a good
// estimate almost no range comes in early by several sigma; gross symmetric
// faults are early as often as late. The share of ranges early by more than
// `early_sigma` is therefore a cheap detector of the second kind: near zero
// when only NLOS is around. Figures: docs/robustness.md.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace fixlag::gnss {

struct EarlyOutlierMonitorOptions {
  double early_sigma = 3.0;    ///< a whitened residual above this is an early outlier
  double smoothing = 0.05;     ///< weight of the newest epoch in the moving average
  double initial_share = 0.05; ///< the share assumed before any epoch was seen
  double enter_share = 0.01;   ///< clean below this ...
  double leave_share = 0.02;   ///< ... until above this
};

class EarlyOutlierMonitor {
 public:
  explicit EarlyOutlierMonitor(EarlyOutlierMonitorOptions options = {});

  /// One epoch's signed whitened residuals (predicted − measured over σ, so
  /// early ranges are positive). Non-finite values are ignored; an epoch
  /// with none leaves the state as it was.
  void addEpoch(const std::vector<double>& whitened_residuals);

  /// The moving-average share of early outliers.
  double share() const { return share_; }
  /// The spread of the early inliers (0 < e ≤ early_sigma) as the root of
  /// the moving average of their mean square: the width of the error
  /// distribution's LOS side in units of the data's σ (1 where σ is right;
  /// NaN before any early inlier was seen).
  double earlySpread() const { return std::sqrt(early_ms_); }
  /// True while the share has stayed low (hysteresis between enter_share
  /// and leave_share); false at the start.
  bool clean() const { return clean_; }
  std::size_t epochs() const { return epochs_; }

 private:
  EarlyOutlierMonitorOptions options_;
  double share_;
  double early_ms_ = std::numeric_limits<double>::quiet_NaN();
  bool clean_ = false;
  std::size_t epochs_ = 0;
};

}  // namespace fixlag::gnss
