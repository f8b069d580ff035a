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
#include "fixlag/common/status.hpp"
#include "fixlag/gnss/auto_adaptation.hpp"
#include "fixlag/gnss/imu_options.hpp"
#include "fixlag/gnss/lock_in_guard.hpp"
#include "fixlag/gnss/skew_adaptation.hpp"
#include "fixlag/gnss/start_window.hpp"
#include "fixlag/gnss/zenith_wet_delay.hpp"

namespace fixlag::gnss {

/// One pseudorange as it went into the graph, to report its final state.
struct PlannedMeasurement {
  int satellite_id = 0;
  int system = 0;
  /// The Gaussian pseudorange factor (no kernel): evaluated at the final
  /// values to get the signed whitened residual.
  FactorPtr factor;
  /// Index in request.factors of the factor that carries the robustness (the
  /// pseudorange factor with its kernel, or its SwitchableFactor wrapper).
  std::size_t request_index = 0;
  Key switch_key = 0;  ///< the switch variable, 0 without one
};

/// What plan() made of one epoch.
struct EpochPlan {
  double time = 0;
  /// Failed: the epoch cannot be added (no initial fix yet, time not after
  /// the previous epoch, data a factor refuses: "could not build the epoch:
  /// ..."); `request` and `measurements` are then empty, and the caller
  /// rejects the plan.
  Status status;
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
  Key wet_delay_key = 0;             ///< the epoch's residual zenith wet delay variable (ProblemOptions::wet_delay), 0 without

  // gnss-imu only.
  Key attitude_key = 0;         ///< the epoch's attitude variable (SO3), 0 without one
  bool imu_only = false;        ///< no pseudorange: an epoch made from the IMU alone (a GNSS gap)
  bool zero_velocity = false;   ///< the IMU said stationary: zero-velocity factors added
  bool imu_link = false;        ///< linked to the previous epoch by an ImuFactor
  /// IMU events of this epoch, by name (summary.json `imu.events`): refused
  /// samples (non_finite, saturated, time_not_increasing), gap, no_samples,
  /// held (signal held past the newest sample), before_gnss (samples before
  /// the first epoch), heading_initialized.
  std::vector<std::pair<std::string, int>> imu_events;
};

/// What gnss-imu estimates beside position and clock, for one epoch.
struct InertialEstimate {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< ECEF, m/s
  Eigen::Matrix3d attitude = Eigen::Matrix3d::Identity();  ///< body to ECEF
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();    ///< m/s²
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();     ///< rad/s
  bool heading_known = false;  ///< the heading was initialized (else the yaw is a guess)
};

/// Tunables shared by the problems.
struct ProblemOptions {
  ProblemOptions() = default;
  explicit ProblemOptions(KernelInstance k) : kernel(std::move(k)) {}

  KernelInstance kernel;  ///< applied to the pseudorange factors only (empty: least squares)
  LockInGuardOptions lock_in;             ///< lock_in_guard.hpp
  SkewAdaptationOptions skew_adaptation;  ///< skew_adaptation.hpp
  /// The `auto` kernel's online fit (auto_adaptation.hpp). With `auto` the
  /// start window, lock-in guard and skew adaptation do not apply.
  AutoAdaptationOptions auto_adaptation;
  /// The epoch-0 fix ends with an IRLS pass under the `skew` kernel (NLOS
  /// delays only lengthen ranges), so the prior does not start on the
  /// delayed solution; false: the robust Cauchy fix with outlier rejection.
  bool nlos_aware_initial_fix = true;
  /// For a kernel that can lock in (other than `skew`) with the NLOS-aware
  /// start: the first seconds get `skew` instead (start_window.hpp).
  StartWindowOptions start_window;
  ImuProblemOptions imu;  ///< gnss-imu only
  /// The residual zenith wet delay as a random-walk state (off by default).
  ZenithWetDelayOptions wet_delay;

  /// Ok, or what to change: each policy's options (their validate()).
  Status validate() const;
};

class Problem {
 public:
  virtual ~Problem() = default;
  /// "gnss-cv", "gnss-odo".
  virtual std::string name() const = 0;
  /// Builds the epoch's request. Never throws: an epoch that cannot be added
  /// comes back with a failed EpochPlan::status (the caller rejects it,
  /// counts the epoch as failed and goes on).
  virtual EpochPlan plan(const Epoch& epoch) noexcept = 0;
  /// The update that added `plan` succeeded; the problem reads the new
  /// estimates it needs to predict the next epoch.
  virtual void accept(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother) = 0;
  /// The update failed (the smoother is unchanged): forget the plan.
  virtual void reject(const EpochPlan& plan, const Epoch& epoch) = 0;

  /// ECEF position (m) and clock (m) inside an epoch state vector.
  virtual Eigen::Vector3d position(const Eigen::VectorXd& state) const = 0;
  virtual double clock(const Eigen::VectorXd& state) const = 0;
  /// Velocity, attitude and IMU biases of an accepted epoch (`state` its
  /// state vector), for problems that estimate them (gnss-imu); nullopt otherwise.
  /// The `auto` kernel's online fit, when the problem adapts one; nullptr otherwise.
  virtual const AutoAdaptation* autoAdaptation() const { return nullptr; }
  virtual std::optional<InertialEstimate> inertial(const EpochPlan& plan, const Eigen::VectorXd& state,
                                                   const Smoother& smoother) const {
    (void)plan, (void)state, (void)smoother;
    return std::nullopt;
  }
};

/// gnss-cv (constant velocity), gnss-odo (wheel odometry) or gnss-imu (IMU preintegration). Fails (not
/// found) for another name, and (invalid argument) for options that
/// ProblemOptions::validate() refuses; the message says what to change.
Result<std::unique_ptr<Problem>> makeProblem(const std::string& name, const ProblemOptions& options);

}  // namespace fixlag::gnss
