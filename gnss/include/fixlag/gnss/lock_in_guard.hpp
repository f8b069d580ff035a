// Lock-in guard. A redescending kernel that starts from a wrong estimate
// down-weights the very measurements that would correct it, and the smoother
// then follows its motion model for good. The guard watches for that and,
// while it suspects it, proposes a convex kernel for new pseudoranges, so
// IRLS cannot stay stuck. Rationale and figures: docs/robustness.md.
//
// Two independent alarms, each with hysteresis; the guard recovers while
// either is raised:
//  - share: the moving average (weight `smoothing` for the newest epoch) of
//    the share of an epoch's pseudoranges the kernel down-weights (weight, or
//    switch, below 0.5), read `delay_epochs` epochs after the epoch was added
//    (right after its own update the newest state has bent towards its
//    measurements, which hides the lock-in). Raised above `enter_share`,
//    lowered below `leave_share`.
//  - distance: every `fix_interval_epochs` epochs the epoch is also solved
//    alone (the single-epoch fix); raised when the median distance between
//    the filtered position and the last `fix_samples` such fixes exceeds the
//    problem's distance, lowered when it is below half of it.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/core/smoother.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::gnss {

struct LockInGuardOptions {
  bool enabled = true;
  int delay_epochs = 10;      ///< epochs between adding a pseudorange and reading its weight
  double enter_share = 0.88;  ///< share alarm raised above this ...
  double leave_share = 0.70;  ///< ... and lowered below this
  double smoothing = 0.1;     ///< weight of the newest epoch in the moving average
  int fix_interval_epochs = 10;  ///< 0: no single-epoch check
  int fix_samples = 5;           ///< fixes in the median
  /// 3D distance (m) for the distance alarm, for odometry or a signed kernel
  /// (whose estimate is well ahead of the single-epoch fixes, so the gap is
  /// mostly the fixes' own error).
  double fix_distance_m = 150.0;
  /// 3D distance (m) under gnss-cv for a kernel that is not signed: without
  /// odometry such a kernel's estimate is hardly better than the fixes, so a
  /// smaller gap already means it has drifted off.
  double cv_fix_distance_m = 90.0;

  /// Ok, or what to change.
  Status validate() const;
};

/// True for a kernel that can lock in: one not flagged convex (more than one
/// minimum), or a switch variable. l2 and huber have one minimum to
/// converge to: nothing to guard, and no start window either.
bool mayLockIn(const KernelInstance& kernel);

/// A pseudorange the guard reads the weight of: its factor, and its switch
/// variable (0 without one).
struct WatchedPseudorange {
  FactorId factor = 0;
  Key switch_key = 0;
};

class LockInGuard {
 public:
  /// Reads a watched pseudorange's current weight in [0, 1]; nullopt when it
  /// is gone (marginalized, or never added).
  using WeightReader = std::function<std::optional<double>(const WatchedPseudorange&)>;

  /// `kernel`: the problem's; the guard is active only when enabled and
  /// mayLockIn(kernel). `fix_distance_m`: the distance alarm's threshold the
  /// problem chose (LockInGuardOptions::fix_distance_m or cv_fix_distance_m).
  LockInGuard(const LockInGuardOptions& options, const KernelInstance& kernel, double fix_distance_m);

  bool active() const { return active_; }
  /// New pseudoranges should get the guard's convex kernel.
  bool recovering() const { return recovering_; }
  bool shareAlarm() const { return share_alarm_; }
  bool distanceAlarm() const { return distance_alarm_; }
  /// The moving-average share of down-weighted pseudoranges.
  double downweightedShare() const { return share_; }
  double fixDistance() const { return fix_distance_m_; }

  /// Asked once per planned epoch: true when this epoch's single-epoch fix
  /// should be sampled (every fix_interval_epochs planned epochs, from the
  /// first; never when inactive or fix_interval_epochs is 0).
  bool fixDue();

  /// After an accepted epoch: `watched` are its pseudoranges (read
  /// delay_epochs accepted epochs later through `weight`); `fix_distance` the
  /// distance (m) between the filtered position and the epoch's own fix, when
  /// one was sampled. Does nothing when inactive.
  void accept(std::vector<WatchedPseudorange> watched, std::optional<double> fix_distance,
              const WeightReader& weight);

  /// The kernel the guard proposes: while recovering, convex and skewed
  /// (Huber at its default k on early ranges, 0.5 on late ones, so its pull
  /// is not the NLOS-biased one of a symmetric Huber); nullptr otherwise.
  RobustKernelPtr proposal() const;

  /// A WeightReader on a smoother: the switch variable's estimate clamped to
  /// [0, 1] when there is one, else the kernel weight of the factor.
  static WeightReader smootherWeights(const Smoother& smoother);

 private:
  LockInGuardOptions options_;
  bool active_ = false;
  double fix_distance_m_;
  std::deque<std::vector<WatchedPseudorange>> epochs_;  ///< awaiting their weights, oldest first
  std::deque<double> fix_distances_;                   ///< newest last
  double share_ = 0;
  bool share_alarm_ = false, distance_alarm_ = false;
  bool recovering_ = false;
  std::uint64_t planned_ = 0;  ///< epochs asked fixDue()
};

}  // namespace fixlag::gnss
