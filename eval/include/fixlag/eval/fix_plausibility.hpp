// The runner's check of the smoother's estimate against the epoch's own
// single-epoch fix: after a long outage (hours of dead reckoning, a clock
// left to drift) the smoother can go on solving every epoch far from where
// the pseudoranges put the receiver, with a covariance that says it is
// right. Such a state is judged failed, and after a few such checks in a
// row the run starts afresh from the fix (RunOptions::restart_after_failed_epochs).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "fixlag/common/records.hpp"
#include "fixlag/common/status.hpp"

namespace fixlag::eval {

struct FixPlausibilityOptions {
  bool enabled = true;
  /// A fix is solved at most once per interval (s): the check costs one robust fix.
  double interval_s = 1.0;
  /// Probability that a consistent state fails one check (χ²₃ of the
  /// position difference under the state's and the fix's covariance).
  double false_alarm_probability = 1e-9;
  /// ...and the position difference must exceed this (m): under NLOS one
  /// epoch's fix is tens of metres off with a covariance that says metres,
  /// and the smoother's covariance is optimistic there too (docs/imu.md).
  double min_distance_m = 500.0;
  /// Checks in a row that fail before the run restarts.
  int failures_to_restart = 3;
  /// A due check first screens the ranges' robust spread about the estimate
  /// (1.4826 × the median absolute deviation of ρ − |s − x|; the clock and
  /// inter-system biases shift all lines of a system alike): below this (m)
  /// the estimate is judged plausible without solving a fix. A position
  /// error d spreads the lines by about half of |d| (the lines of sight
  /// differ), so this is well below min_distance_m; 0 solves a fix at every check.
  double screen_spread_m = 50.0;
  Status validate() const;
};

/// x with P(χ²₃ ≤ x) = p (0 < p < 1), from the closed-form distribution
/// function erf(√(x/2)) − √(2x/π)·e^(−x/2), by bisection.
double chiSquare3Quantile(double p);

class FixPlausibilityCheck {
 public:
  enum class Verdict { kNotChecked, kPlausible, kImplausible };
  struct Outcome {
    Verdict verdict = Verdict::kNotChecked;
    double distance_m = 0;   ///< |estimate − fix|
    double chi_square = 0;   ///< of the difference under both covariances
  };
  explicit FixPlausibilityCheck(const FixPlausibilityOptions& options);

  /// Checks the estimate `position` (covariance `covariance`, m², ECEF) of
  /// the epoch at `time` against the fix of `pseudoranges` when a check is
  /// due (nothing when disabled, not due, or the fix fails).
  Outcome check(double time, const std::vector<PseudorangeRecord>& pseudoranges, const Eigen::Vector3d& position,
                const std::optional<Eigen::Matrix3d>& covariance);
  /// The last `failures_to_restart` checks all failed.
  bool restartDue() const { return failures_in_a_row_ >= options_.failures_to_restart; }

 private:
  double spreadAbout(const std::vector<PseudorangeRecord>& pseudoranges, const Eigen::Vector3d& position);
  FixPlausibilityOptions options_;
  double threshold_;
  std::optional<double> last_check_;
  std::vector<double> screen_;  // the screen's residuals, reused
  int failures_in_a_row_ = 0;
};

}  // namespace fixlag::eval
