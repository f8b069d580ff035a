#include "fixlag/gnss/early_outlier_monitor.hpp"

#include <cmath>

namespace fixlag::gnss {

EarlyOutlierMonitor::EarlyOutlierMonitor(EarlyOutlierMonitorOptions options)
    : options_(options), share_(options.initial_share) {}

void EarlyOutlierMonitor::addEpoch(const std::vector<double>& whitened_residuals) {
  int n = 0, early = 0, inliers = 0;
  double sum_sq = 0;
  for (double e : whitened_residuals) {
    if (!std::isfinite(e)) continue;
    ++n;
    early += e > options_.early_sigma;
    if (e > 0 && e <= options_.early_sigma) {
      ++inliers;
      sum_sq += e * e;
    }
  }
  if (n == 0) return;
  ++epochs_;
  if (inliers > 0) {
    const double ms = sum_sq / inliers;
    early_ms_ = std::isfinite(early_ms_) ? early_ms_ + options_.smoothing * (ms - early_ms_) : ms;
  }
  share_ += options_.smoothing * (static_cast<double>(early) / n - share_);
  if (share_ < options_.enter_share) clean_ = true;
  else if (share_ > options_.leave_share) clean_ = false;
}

}  // namespace fixlag::gnss
