// Carrier smoothing of the code (Hatch filter): per satellite,
//   S_k = P_k / n + (n - 1) / n · (S_{k-1} + Φ_k − Φ_{k-1}),
//   n = min(k, max(1, T / Δt_k)),
// k the epochs in the arc, T the window in seconds and Δt_k the time since
// the satellite's previous epoch: the same time constant at 30 s and 5 Hz,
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
#include <string>
#include <utility>

#include "fixlag/common/status.hpp"

namespace fixlag::gnss {

struct CarrierSmoothingOptions {
  /// Hatch window, s (the code's weight never falls below Δt / window_s,
  /// nor below 1/k in the arc's first k epochs); 0: off.
  double window_s = 0;
  /// Single-frequency codes smoothed with the divergence-free carrier
  /// Φ1 + 2 (Φ1 − Φ2) / (γ − 1) (γ = (f1/f2)², the second carrier of the
  /// system's ionosphere-free pair), which follows the code's ionosphere
  /// instead of its opposite, where the second carrier is tracked (used by
  /// RinexPseudoranges; the smoother takes whatever carrier it is given).
  bool divergence_free = false;
  /// An arc restarts after a gap longer than this, s.
  double max_gap_s = 60;
  /// An arc restarts when P − Φ differs from the arc's mean by more, m
  /// (a cycle slip the receiver did not flag, or a code fault).
  double slip_threshold_m = 15;

  bool enabled() const { return window_s > 0; }
  /// Says which option is out of range.
  Status validate() const;
};

/// A smoothing window as written on a command line: a number with its unit,
/// "600s", "10min" or "0" (off). A bare number other than 0 is refused (the
/// window used to be a count of epochs; a unit keeps old scripts from
/// silently meaning seconds).
Result<double> parseSmoothingWindow(const std::string& text);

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
    long n = 0;  ///< epochs in the arc
  };
  CarrierSmoothingOptions options_;
  std::map<std::pair<char, int>, Arc> arcs_;
  long restarts_ = 0, smoothed_ = 0;
};

}  // namespace fixlag::gnss
