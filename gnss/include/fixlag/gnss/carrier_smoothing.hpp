// Carrier smoothing of the code (Hatch filter): per satellite,
//   S_k = P_k / n + (n - 1) / n · (S_{k-1} + Φ_k − Φ_{k-1}),  n = min(k, window),
// the code P and carrier Φ in metres of the same signal or of the same
// combination (the ionosphere-free one has no code-carrier divergence;
// single-frequency smoothing carries twice the ionosphere's change over the
// window). Until the window fills, S_k is Φ_k plus the mean of P − Φ over
// the arc. The arc restarts (S = P) when the carrier is missing, the
// receiver flags loss of lock, after a gap, or when P − Φ jumps by more than
// a cycle slip's threshold from the arc's mean.
#pragma once

#include <map>
#include <optional>
#include <utility>

#include "fixlag/common/status.hpp"

namespace fixlag::gnss {

struct CarrierSmoothingOptions {
  /// Hatch window, epochs (the code's weight never falls below 1/window); 0: off.
  int window = 0;
  /// An arc restarts after a gap longer than this, s.
  double max_gap_s = 60;
  /// An arc restarts when P − Φ differs from the arc's mean by more, m
  /// (a cycle slip the receiver did not flag, or a code fault).
  double slip_threshold_m = 15;

  bool enabled() const { return window > 0; }
  /// Says which option is out of range.
  Status validate() const;
};

class CarrierSmoother {
 public:
  explicit CarrierSmoother(CarrierSmoothingOptions options = {}) : options_(options) {}

  /// The smoothed code of satellite (system, prn) at time t (s) from its
  /// code and, if tracked, its carrier (m); `lost_lock`: the receiver's
  /// loss-of-lock indicator on the carrier. Times must not decrease.
  double smooth(char system, int prn, double t, double code_m, std::optional<double> carrier_m, bool lost_lock);

  /// Arcs restarted by a slip (flagged or detected) or a gap, not counting first starts.
  long restarts() const { return restarts_; }
  /// Ranges returned smoothed over more than one epoch.
  long smoothed() const { return smoothed_; }

 private:
  struct Arc {
    double t = 0, smoothed = 0, carrier = 0;
    int n = 0;  ///< epochs in the arc (capped at the window)
  };
  CarrierSmoothingOptions options_;
  std::map<std::pair<char, int>, Arc> arcs_;
  long restarts_ = 0, smoothed_ = 0;
};

}  // namespace fixlag::gnss
