// What gnss-cv and gnss-odo share: the clock reference and the ISB slots of
// the constellations in order of appearance, the initial robust fix, the
// clock-jump correction, and turning one pseudorange into its (robust or
// switchable) factor. Private to the pipeline library.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <vector>

#include "fixlag/factors/gnss_state.hpp"
#include "fixlag/gnss/single_epoch_fix.hpp"
#include "fixlag/gnss/clock_jump.hpp"
#include "fixlag/gnss/problem.hpp"

namespace fixlag::gnss {

class GnssProblemBase : public Problem {
 protected:
  /// `guard_fix_distance_m`: the lock-in guard's distance for this problem.
  GnssProblemBase(const ProblemOptions& options, double guard_fix_distance_m);

  /// Sets the reference on the first pseudorange ever seen and gives every
  /// other new constellation the next ISB slot.
  void registerConstellations(const Epoch& epoch);
  /// -1 for the reference constellation, else the ISB slot.
  int slotOf(int system) const;
  int numSlots() const { return static_cast<int>(isb_systems_.size()); }
  int reference() const { return reference_; }

  /// Robust single-epoch fix of the epoch (clock-jump corrected pseudoranges).
  /// `quick`: a loose tolerance, for the lock-in guard's check.
  SingleEpochFix solveFix(const Epoch& epoch, bool quick = false) const;

  /// Checks the epoch against the prediction; `isb_pred[slot]` NaN where the
  /// constellation has no ISB estimate yet (those are left out). Sets
  /// plan.clock_correction_m / clock_jump_detected / clock_reset.
  ClockJumpCheck checkClock(const Epoch& epoch, const Eigen::Vector3d& p_pred, double b_pred,
                            const std::vector<double>& isb_pred, EpochPlan& plan) const;

  /// Per ISB slot, the value of `keys[slot]` from `values`, NaN where the
  /// constellation has no ISB variable yet: checkClock's `isb_pred`.
  std::vector<double> knownIsbs(const std::vector<Key>& keys, const std::vector<double>& values) const;

  /// Median of ρ − J − (range + clock) over the epoch's measurements of
  /// `system`: an ISB guess for a constellation seen for the first time.
  double isbGuess(const Epoch& epoch, int system, const Eigen::Vector3d& p, double b,
                  double correction) const;

  /// Adds the factor of one pseudorange (ρ − correction) with the kernel, or
  /// with a switch variable, to plan.request and records it in plan.measurements.
  /// `isb_key` 0: the ISB (if any) is inside the state (not used here) or the
  /// constellation is the reference.
  void addPseudorange(EpochPlan& plan, const PseudorangeRecord& m, double correction,
                      Key state, Key isb_key, const GnssStateLayout& layout);

  /// Lock-in guard, after each accepted epoch: tracks the share of the
  /// epoch's pseudoranges the kernel down-weighted (weight or switch < 0.5).
  /// When nearly all are, the estimate is more likely wrong than the data, so
  /// new pseudoranges get a convex kernel until the share drops again.
  void updateLockIn(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother);
  /// Every fix_interval_epochs epochs: the epoch's own fix, for the guard.
  void sampleGuardFix(const Epoch& epoch, EpochPlan& plan);
  void setRecovering();
  bool guarded() const;

  /// Skew adaptation, after each accepted epoch: feeds the signed residuals
  /// of the pseudoranges added delay_epochs ago to the early-outlier monitor.
  void updateSkewAdaptation(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother);
  bool adapts() const { return adapts_; }
  /// skew's clean-regime kernel for the monitor's current early spread.
  RobustKernelPtr cleanKernel();

  /// The start window (ProblemOptions::start_window_s) is open at `time`.
  bool inStartWindow(double time) const;
  RobustKernelPtr startKernel();

  /// Commits the clock correction of an accepted plan (and the start
  /// window's origin, at the first accepted epoch with pseudoranges).
  void acceptClock(const EpochPlan& plan) {
    clock_correction_ = plan.clock_correction_m;
    if (!start_time_ && !plan.measurements.empty()) start_time_ = plan.time;
  }

  ProblemOptions options_;
  double clock_correction_ = 0;  ///< m, whole-ms jumps removed so far
  std::uint64_t epoch_counter_ = 0;
  std::uint64_t switch_counter_ = 0;
  double downweighted_share_ = 0;  ///< moving average over epochs
  /// Per recent epoch, what to read the weights from: (factor id, switch key).
  std::deque<std::vector<std::pair<FactorId, Key>>> guard_epochs_;
  std::deque<double> fix_distances_;  ///< filtered vs single-epoch fix, m, newest last
  const double fix_distance_m_;        ///< the guard's distance (LockInGuardOptions), chosen by the problem
  bool share_alarm_ = false, distance_alarm_ = false;
  std::uint64_t guard_epoch_counter_ = 0;
  bool recovering_ = false;
  EarlyOutlierMonitor early_monitor_;
  std::deque<std::vector<FactorId>> monitor_epochs_;  ///< pseudoranges awaiting the monitor
  bool adapts_ = false;
  RobustKernelPtr clean_kernel_;  ///< cached for clean_late_
  double clean_late_ = 0;
  bool has_start_window_ = false;     ///< the kernel is one the start window replaces
  std::optional<double> start_time_;  ///< time of the first accepted epoch with pseudoranges
  RobustKernelPtr start_kernel_;

 private:
  int reference_ = -1;
  std::vector<int> isb_systems_;
};

}  // namespace fixlag::gnss
