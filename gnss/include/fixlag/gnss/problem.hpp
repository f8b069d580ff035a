// A reference problem of bench/PROBLEM.md, built epoch by epoch for a
// fixed-lag smoother the way a real-time user feeds one: plan() turns an
// epoch into an UpdateRequest (variables with their initial guess, factors),
// the caller runs Smoother::update(), then accept() or reject() tells the
// problem whether the epoch is now part of the window. On reject the problem
// is as before plan(), so the next epoch links to the last accepted one.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/core/smoother.hpp"
#include "fixlag/factors/pseudorange_factor.hpp"
#include "fixlag/common/records.hpp"
#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/gnss/early_outlier_monitor.hpp"

namespace fixlag::gnss {

/// One pseudorange as it went into the graph, to report its final state.
struct PlannedMeasurement {
  int satellite_id = 0;
  int system = 0;
  /// The Gaussian pseudorange factor (no kernel): evaluated at the final
  /// values to get the signed whitened residual.
  std::shared_ptr<const PseudorangeFactor> factor;
  /// Index in request.factors of the factor that carries the robustness (the
  /// pseudorange factor with its kernel, or its SwitchableFactor wrapper).
  std::size_t request_index = 0;
  Key switch_key = 0;  ///< the switch variable, 0 without one
};

/// What plan() made of one epoch.
struct EpochPlan {
  double time = 0;
  /// Non-empty: the epoch cannot be added (no initial fix yet, time not
  /// after the previous epoch, ...); `request` is then empty.
  std::string skip_reason;
  UpdateRequest request;
  Key state_key = 0;  ///< the epoch's state variable
  std::vector<PlannedMeasurement> measurements;
  /// Receiver clock jumps removed from this epoch's pseudoranges so far (m,
  /// a multiple of c·1 ms): the receiver's clock is the state's clock + this.
  double clock_correction_m = 0;
  bool clock_jump_detected = false;  ///< a new whole-ms jump was found at this epoch
  bool lock_in_recovery = false;     ///< pseudoranges added with the guard's convex kernel
  bool clean_regime = false;         ///< pseudoranges added with skew's clean-regime parameters
  bool start_window = false;         ///< pseudoranges added with the start window's skew kernel
  std::optional<Eigen::Vector3d> guard_fix;  ///< the epoch's own fix, when the guard sampled one
  bool clock_reset = false;          ///< a non-ms discontinuity: clock step weakened
};

/// Lock-in guard (for kernels not flagged convex: l2 and huber have one
/// minimum and are left alone). A redescending kernel that starts from a wrong estimate
/// down-weights the very measurements that would correct it, and the
/// smoother then follows its motion model for good. The guard watches the
/// share of an epoch's pseudoranges the kernel down-weights (weight or switch
/// below 0.5) once `delay_epochs` newer epochs have refined it (right after
/// its own update the newest state has bent towards them, which hides the
/// lock-in), as a moving average over epochs: above `enter_share`, new
/// pseudoranges get a convex kernel (no switch variable; Huber kHuberDefaultK on
/// early ranges, 0.5 on late ones, so its pull is not the NLOS-biased one of
/// a symmetric Huber) until the share falls below `leave_share`.
/// A second, independent check: every `fix_interval_epochs` epochs the epoch
/// is also solved alone (the NLOS-aware single-epoch fix); when the median
/// distance between the filtered position and the last `fix_samples` such
/// fixes exceeds the problem's distance, the guard steps in too, until that
/// median is below half of it. The distance is `fix_distance_m`, except for
/// a kernel that is not signed under `gnss-cv` (`cv_fix_distance_m`):
/// without odometry, such a kernel's filtered position is hardly better than
/// the fixes it is compared with (Berlin: 45-80 m 3D median against the
/// fixes' 30-80 m), so a smaller gap already means it has drifted off. With
/// odometry, or with the signed `skew` (which discounts NLOS delays and is
/// 10-40 m off), the estimate is well ahead of the fixes, the gap is mostly
/// the fixes' own error, and the smaller distance raises false alarms (on
/// Berlin it costs gnss-odo DCS and switch 5-15 m, skew on gnss-cv 2-11 m).
struct LockInGuardOptions {
  bool enabled = true;
  int delay_epochs = 10;
  double enter_share = 0.88;
  double leave_share = 0.70;
  double smoothing = 0.1;  ///< weight of the newest epoch in the moving average
  int fix_interval_epochs = 10;   ///< 0: no single-epoch check
  int fix_samples = 5;
  double fix_distance_m = 150.0;    ///< 3D; Berlin's single-epoch fixes are 30-80 m off (median)
  double cv_fix_distance_m = 90.0;  ///< 3D; gnss-cv, kernels that are not signed
};

/// Adaptation of the `skew` kernel to the error regime. While the
/// EarlyOutlierMonitor (early_outlier_monitor.hpp) sees almost no range
/// early by more than 3σ, the errors are NLOS delays only, and new
/// pseudoranges get `skew` with its early side widened (Φ × early_factor:
/// early ranges are then inliers, so DCS needs not guard against them) and
/// its late side scaled to the measured width of the LOS errors
/// (min(late, late_spread_factor × early spread), in steps of 0.05: where
/// the data's σ overstates the noise, as on the Berlin drive where early
/// inliers spread 0.3σ, more of each delay is discounted; where σ is right
/// the late side stays as given). The clean regime also needs that spread
/// below `max_early_spread`: where σ is right (the simulated drives: 0.8-1)
/// multipath makes early errors that DCS(Φ) should keep discounting.
/// When early outliers appear (symmetric faults), new
/// pseudoranges get the parameters as given. The residuals are read
/// `delay_epochs` epochs late, as the lock-in guard reads its weights, once
/// newer epochs have refined the estimate. Only the `skew` kernel adapts.
struct SkewAdaptationOptions {
  bool enabled = true;
  int delay_epochs = 10;
  EarlyOutlierMonitorOptions monitor;
  double early_factor = 3.0;
  double late_spread_factor = 1.2;
  double max_early_spread = 0.7;
};

/// Tunables shared by the problems.
struct ProblemOptions {
  ProblemOptions() = default;
  explicit ProblemOptions(KernelInstance k) : kernel(std::move(k)) {}

  KernelInstance kernel;  ///< applied to the pseudorange factors only
  LockInGuardOptions lock_in;
  SkewAdaptationOptions skew_adaptation;
  /// The epoch-0 fix ends with an IRLS pass under the `skew` kernel (NLOS
  /// delays only lengthen ranges), so the prior does not start on the
  /// delayed solution; false: the robust Cauchy fix with outlier rejection.
  bool nlos_aware_initial_fix = true;
  /// With the NLOS-aware start, and for a kernel that is neither convex nor
  /// `skew`: pseudoranges of the first start_window_s seconds get `skew`
  /// (defaults, no switch variables). A redescending kernel settles in the
  /// basin it starts in; one epoch's fix can be 100 m off under faults
  /// (three 50 m faults out of 17 ranges move it that far on Berlin), and
  /// skew, whose late side discounts NLOS delays, pulls it out within the
  /// window. 0: the kernel from the first epoch.
  double start_window_s = 10.0;
};

class Problem {
 public:
  virtual ~Problem() = default;
  /// "gnss-cv", "gnss-odo".
  virtual std::string name() const = 0;
  /// Builds the epoch's request. May throw std::invalid_argument on data the
  /// factors refuse (the caller counts the epoch as failed and goes on).
  virtual EpochPlan plan(const Epoch& epoch) = 0;
  /// The update that added `plan` succeeded; the problem reads the new
  /// estimates it needs to predict the next epoch.
  virtual void accept(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother) = 0;
  /// The update failed (the smoother is unchanged): forget the plan.
  virtual void reject(const EpochPlan& plan, const Epoch& epoch) = 0;

  /// ECEF position (m) and clock (m) inside an epoch state vector.
  virtual Eigen::Vector3d position(const Eigen::VectorXd& state) const = 0;
  virtual double clock(const Eigen::VectorXd& state) const = 0;
};

/// gnss-cv (constant velocity) or gnss-odo (wheel odometry); nullptr for
/// another name.
std::unique_ptr<Problem> makeProblem(const std::string& name, const ProblemOptions& options);

}  // namespace fixlag::gnss
