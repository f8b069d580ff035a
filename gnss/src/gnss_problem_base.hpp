// What gnss-cv and gnss-odo share: the clock reference and the ISB slots of
// the constellations in order of appearance, the initial robust fix, the
// clock-jump correction, the robustness policies (start window, lock-in
// guard, skew adaptation, composed here; chooseKernel() decides between
// them) and turning one pseudorange into its (robust or switchable) factor.
// Private to the gnss library.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "fixlag/factors/gnss_state.hpp"
#include "fixlag/gnss/clock_jump.hpp"
#include "fixlag/gnss/kernel_choice.hpp"
#include "fixlag/gnss/lock_in_guard.hpp"
#include "fixlag/gnss/problem.hpp"
#include "fixlag/gnss/single_epoch_fix.hpp"
#include "fixlag/gnss/skew_adaptation.hpp"
#include "fixlag/gnss/start_window.hpp"

namespace fixlag::gnss {

class GnssProblemBase : public Problem {
 public:
  /// planEpoch(), then every factor of the request checked: one that is
  /// invalid (Factor::status()) fails the plan as data the factors refuse.
  EpochPlan plan(const Epoch& epoch) noexcept final;
  const AutoAdaptation* autoAdaptation() const final { return auto_.active() ? &auto_ : nullptr; }

 protected:
  /// The problem's own plan(); may leave invalid factors for plan() to find.
  virtual EpochPlan planEpoch(const Epoch& epoch) noexcept = 0;
  /// Fails `plan` with `why`: request and measurements emptied.
  static EpochPlan& refuse(EpochPlan& plan, Status why);

  /// `guard_fix_distance_m`: the lock-in guard's distance for this problem.
  /// `options` must be valid (ProblemOptions::validate(); the factories check).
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

  /// Adds the factor of one pseudorange (ρ − correction) with the kernel
  /// chooseKernel() decides, or with a switch variable, to plan.request and
  /// records it in plan.measurements. `isb_key` 0: the constellation is the
  /// reference; else its ISB is component 0 of that variable. On refused data
  /// the plan is left as it was and the Status says why.
  /// `attitude_key` non-zero: the antenna is at p + R·lever_arm (gnss-imu).
  Status addPseudorange(EpochPlan& plan, const PseudorangeRecord& m, double correction, Key state,
                        Key isb_key, const GnssStateLayout& layout, Key attitude_key = 0,
                        const Eigen::Vector3d& lever_arm = Eigen::Vector3d::Zero(), double variance_scale = 1.0);

  /// The per-epoch ISB variables of gnss-cv and gnss-imu: one 1-D variable
  /// per epoch and non-reference constellation ('i', epoch · 64 + slot),
  /// chained by the random walk 1e-4 Δ m² from the constellation's newest
  /// accepted one (also through epochs without it); a constellation seen
  /// for the first time starts with the prior N(guess, 1000²).
  struct IsbChain {
    std::vector<Key> keys;      ///< per slot, the newest accepted ISB variable (0: none)
    std::vector<double> values;  ///< their estimates
    std::vector<double> times;   ///< their epochs' times
    std::vector<Key> pending;    ///< per slot, this plan's (0: none)
  };
  /// Epoch 0: an ISB for every constellation of the epoch, from the fix
  /// (or isbGuess() where the fix has none).
  void planFirstIsbs(const Epoch& epoch, EpochPlan& plan, const SingleEpochFix& fix, IsbChain& chain) const;
  /// A later epoch: the chain carried on, new constellations started from
  /// isbGuess() at the predicted position `p` and clock `b`.
  void planIsbs(const Epoch& epoch, EpochPlan& plan, const Eigen::Vector3d& p, double b, IsbChain& chain) const;
  /// After an accepted epoch: the pending ISBs become the newest, with their estimates.
  void acceptIsbs(const EpochPlan& plan, const Smoother& smoother, IsbChain& chain) const;
  /// The constellation of `slot` among the epoch's pseudoranges, -1 without one.
  int systemOfSlot(const Epoch& epoch, int slot) const;
  /// Every pseudorange of the epoch whose constellation has an ISB variable
  /// in this plan (or is the reference), on `plan.state_key` with
  /// `range_layout` (the ISB in a separate variable); stops at the first refused.
  Status addEpochPseudoranges(const Epoch& epoch, EpochPlan& plan, const IsbChain& chain,
                              const GnssStateLayout& range_layout, Key attitude_key = 0,
                              const Eigen::Vector3d& lever_arm = Eigen::Vector3d::Zero(),
                              const std::vector<double>* variance_scales = nullptr);

  /// Every fix_interval_epochs epochs: the epoch's own fix, for the guard.
  void sampleGuardFix(const Epoch& epoch, EpochPlan& plan);

  /// After an accepted epoch: commits the clock correction and lets each
  /// policy read what it needs (start window origin, guard weights and
  /// distance, skew adaptation residuals).
  void acceptPolicies(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother);

  ProblemOptions options_;
  double clock_correction_ = 0;  ///< m, whole-ms jumps removed so far
  std::uint64_t epoch_counter_ = 0;
  // Per-epoch ISB keys one after another (not epoch · slots + slot): the
  // smoother remembers marginalized keys as runs of consecutive ones.
  mutable std::uint64_t isb_key_counter_ = 0;
  Key nextIsbKey() const { return symbol('i', isb_key_counter_++); }
  std::uint64_t switch_counter_ = 0;

 private:
  /// With ProblemOptions::wet_delay: the epoch's wet-delay variable, with
  /// its prior (the first) or its random walk from the last accepted one.
  void planWetDelay(EpochPlan& plan);
  Key wet_key_ = 0;  ///< the last accepted epoch's wet-delay variable, 0 before any
  double wet_time_ = 0;
  double wet_value_ = 0;
  std::uint64_t wet_counter_ = 0;

  StartWindow start_window_;
  LockInGuard lock_in_;
  SkewAdaptation skew_;
  AutoAdaptation auto_;
  int reference_ = -1;
  std::vector<int> isb_systems_;
};

}  // namespace fixlag::gnss
