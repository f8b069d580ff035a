#include "gnss_problem_base.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fixlag/factors/prior_factor.hpp"
#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/factors/random_walk_factor.hpp"
#include "fixlag/gnss/backsubstitution.hpp"
#include "fixlag/gnss/relinearization.hpp"
#include "fixlag/kernels/floored_kernel.hpp"
#include "fixlag/kernels/m_estimators.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"
#include "fixlag/gnss/robust_pseudorange.hpp"

namespace fixlag::gnss {

EpochPlan GnssProblemBase::plan(const Epoch& epoch) noexcept {
  EpochPlan plan = planEpoch(epoch);
  if (!plan.status.ok()) return plan;
  for (const FactorPtr& f : plan.request.factors)
    if (f && !f->status().ok()) {
      refuse(plan, Status::invalidArgument("could not build the epoch: " + f->status().message()));
      break;
    }
  return plan;
}

EpochPlan& GnssProblemBase::refuse(EpochPlan& plan, Status why) {
  plan.status = std::move(why);
  plan.request = UpdateRequest();
  plan.measurements.clear();
  return plan;
}

void GnssProblemBase::registerConstellations(const Epoch& epoch) {
  for (const auto& m : epoch.pseudoranges) {
    const int sys = static_cast<int>(m.system);
    if (reference_ < 0) reference_ = sys;
    if (sys != reference_ && std::find(isb_systems_.begin(), isb_systems_.end(), sys) == isb_systems_.end())
      isb_systems_.push_back(sys);
  }
}

int GnssProblemBase::slotOf(int system) const {
  if (system == reference_) return -1;
  const auto it = std::find(isb_systems_.begin(), isb_systems_.end(), system);
  return it == isb_systems_.end() ? -2 : static_cast<int>(it - isb_systems_.begin());
}

namespace {

// Skewed like `skew` (late ranges discounted sooner), but with Cauchy's
// wide early side and a convex floor: one epoch alone starts from the
// NLOS-biased Cauchy fix, and a narrow early side would not move it.
RobustKernelPtr initialFixKernel() {
  static const RobustKernelPtr kernel = std::make_shared<const FlooredKernel>(
      std::make_shared<const SkewedKernel>(std::make_shared<const CauchyKernel>(kCauchyDefaultK),
                                           std::make_shared<const CauchyKernel>(0.5), "skew-fix"),
      0.05, "skew-fix");
  return kernel;
}

}  // namespace

namespace {

bool isAuto(const KernelInstance& k) { return k.descriptor && k.descriptor->name == "auto"; }

// `auto`'s fit replaces the hand-set policies: none of them applies to it.
StartWindowOptions startWindowFor(const ProblemOptions& o) {
  StartWindowOptions s = o.start_window;
  if (isAuto(o.kernel)) s.duration_s = 0;
  return s;
}
LockInGuardOptions lockInFor(const ProblemOptions& o) {
  LockInGuardOptions l = o.lock_in;
  if (isAuto(o.kernel)) l.enabled = false;
  return l;
}

}  // namespace

GnssProblemBase::GnssProblemBase(const ProblemOptions& options, double guard_fix_distance_m)
    : options_(options),
      start_window_(startWindowFor(options), options.kernel, options.nlos_aware_initial_fix),
      lock_in_(lockInFor(options), options.kernel, guard_fix_distance_m),
      skew_(options.skew_adaptation, options.kernel),
      auto_(options.auto_adaptation, options.kernel) {}

SingleEpochFix GnssProblemBase::solveFix(const Epoch& epoch, bool quick) const {
  SingleEpochFixOptions o = robustSingleEpochFixOptions();
  if (options_.nlos_aware_initial_fix) o.refine_kernel = initialFixKernel();
  o.reference_constellation = reference_;
  o.isb_constellations = isb_systems_;
  if (quick) {
    // The guard only needs the fix to tens of metres: IRLS converges linearly,
    // and its default millimetre tolerance made this check cost as much as
    // the epoch's whole smoother update.
    o.step_tolerance = 0.05;
    o.max_reweighting_iterations = 50;
    o.reject_outliers = false;  // the skewed refinement re-admits them anyway
  }
  return solveSingleEpochFix(epoch.pseudoranges, o, clock_correction_);
}

ClockJumpCheck GnssProblemBase::checkClock(const Epoch& epoch, const Eigen::Vector3d& p_pred,
                                           double b_pred, const std::vector<double>& isb_pred,
                                           EpochPlan& plan) const {
  std::vector<double> residuals;
  residuals.reserve(epoch.pseudoranges.size());
  for (const auto& m : epoch.pseudoranges) {
    const int slot = slotOf(static_cast<int>(m.system));
    double isb = 0;
    if (slot >= 0) {
      if (slot >= static_cast<int>(isb_pred.size()) || !std::isfinite(isb_pred[slot])) continue;
      isb = isb_pred[slot];
    } else if (slot < -1) {
      continue;
    }
    const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
    residuals.push_back(m.pseudorange - clock_correction_ - predictPseudorange(s, p_pred, b_pred, isb));
  }
  const ClockJumpCheck check = checkClockJump(residuals);
  plan.clock_correction_m = clock_correction_ + check.jump_ms * kClockJumpUnit;
  plan.clock_jump_detected = check.jump_ms != 0;
  plan.clock_reset = check.discontinuity;
  return check;
}

std::vector<double> GnssProblemBase::knownIsbs(const std::vector<Key>& keys,
                                               const std::vector<double>& values) const {
  std::vector<double> out(static_cast<std::size_t>(numSlots()), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t c = 0; c < out.size() && c < keys.size() && c < values.size(); ++c)
    if (keys[c] != 0) out[c] = values[c];
  return out;
}

double GnssProblemBase::isbGuess(const Epoch& epoch, int system, const Eigen::Vector3d& p, double b,
                                 double correction) const {
  std::vector<double> r;
  for (const auto& m : epoch.pseudoranges)
    if (static_cast<int>(m.system) == system) {
      const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
      r.push_back(m.pseudorange - correction - predictPseudorange(s, p, b));
    }
  r.erase(std::remove_if(r.begin(), r.end(), [](double v) { return !std::isfinite(v); }), r.end());
  if (r.empty()) return 0.0;
  std::sort(r.begin(), r.end());
  const std::size_t n = r.size();
  return n % 2 ? r[n / 2] : 0.5 * (r[n / 2 - 1] + r[n / 2]);
}

Status GnssProblemBase::addPseudorange(EpochPlan& plan, const PseudorangeRecord& m, double correction,
                                       Key state, Key isb_key, const GnssStateLayout& layout, Key attitude_key,
                                       const Eigen::Vector3d& lever_arm, double variance_scale) {
  const double variance = m.variance * variance_scale;
  const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
  const double rho = m.pseudorange - correction;
  KernelProposals proposals;
  proposals.lock_in_recovery = lock_in_.proposal();
  if (!proposals.lock_in_recovery) {  // only asked when they can win: what they cache stays as it was
    proposals.clean_regime = skew_.proposal();
    proposals.start_window = start_window_.proposal(plan.time);
  }
  KernelDecision decision = chooseKernel(options_.kernel, proposals);
  if (auto_.active() && decision.regime == KernelRegime::kConfigured) decision.kernel = auto_.kernel();

  PseudorangeTarget target;
  target.state = state;
  target.layout = layout;
  target.isb_index = isb_key != 0 ? 0 : -1;
  target.isb_key = isb_key;
  target.time = plan.time;
  target.attitude_key = attitude_key;
  target.lever_arm = lever_arm;
  if (plan.wet_delay_key != 0) {
    target.wet_delay_key = plan.wet_delay_key;
    target.wet_mapping = wetMapping(m.elevation_deg * M_PI / 180.0, options_.wet_delay.min_elevation_deg * M_PI / 180.0);
  }
  const Result<AddedPseudorange> added =
      decision.switched() ? gnss::addPseudorange(plan.request, target, s, rho, variance, options_.kernel,
                                                 symbol('s', switch_counter_))
                          : gnss::addPseudorange(plan.request, target, s, rho, variance, decision.kernel);
  if (!added.ok()) return Status::invalidArgument("could not build the epoch: " + added.status().message());
  if (added->switch_key != 0) ++switch_counter_;  // a refused pseudorange uses no key
  switch (decision.regime) {
    case KernelRegime::kStartWindow: plan.start_window = true; break;
    case KernelRegime::kCleanRegime: plan.clean_regime = true; break;
    case KernelRegime::kLockInRecovery: plan.lock_in_recovery = true; break;
    case KernelRegime::kConfigured:
    case KernelRegime::kSwitch: break;
  }
  PlannedMeasurement pm;
  pm.satellite_id = m.satellite_id;
  pm.system = static_cast<int>(m.system);
  pm.factor = added->factor;
  pm.request_index = added->request_index;
  pm.switch_key = added->switch_key;
  plan.measurements.push_back(std::move(pm));
  return Status::success();
}

void GnssProblemBase::planWetDelay(EpochPlan& plan) {
  const ZenithWetDelayOptions& o = options_.wet_delay;
  plan.wet_delay_key = symbol('w', wet_counter_++);
  plan.request.addVector(plan.wet_delay_key, Eigen::VectorXd::Constant(1, wet_value_), plan.time);
  plan.request.variables.back().relinearize_threshold = Eigen::VectorXd::Constant(1, relinearization::kLinear);
  plan.request.variables.back().wildfire_threshold = Eigen::VectorXd::Constant(1, backsubstitution::kWetDelay);
  if (wet_key_ == 0 || !(plan.time > wet_time_)) {
    plan.request.addFactor(std::make_shared<PriorFactor>(plan.wet_delay_key, Eigen::VectorXd::Zero(1),
                                                         NoiseModel::isotropic(1, o.initial_sigma_m)));
  } else {
    plan.request.addFactor(std::make_shared<RandomWalkFactor>(
        wet_key_, plan.wet_delay_key, 1, 0, Eigen::VectorXd::Constant(1, o.random_walk_m2_per_s),
        plan.time - wet_time_));
  }
}

void GnssProblemBase::acceptPolicies(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother) {
  clock_correction_ = plan.clock_correction_m;
  if (plan.wet_delay_key != 0) {
    wet_key_ = plan.wet_delay_key;
    wet_time_ = plan.time;
    if (const auto z = smoother.estimate(wet_key_)) wet_value_ = (*z)[0];
  }
  start_window_.accept(plan.time, !plan.measurements.empty());
  if (lock_in_.active()) {
    std::vector<WatchedPseudorange> watched;
    for (const auto& pm : plan.measurements)
      if (pm.request_index < result.factor_ids.size())
        watched.push_back({result.factor_ids[pm.request_index], pm.switch_key});
    std::optional<double> distance;
    if (plan.guard_fix && result.newest == plan.state_key)
      distance = (position(result.newest_estimate) - *plan.guard_fix).norm();
    lock_in_.accept(std::move(watched), distance, LockInGuard::smootherWeights(smoother));
  }
  if (skew_.active()) {
    std::vector<FactorId> ids;
    ids.reserve(plan.measurements.size());
    for (const auto& pm : plan.measurements)
      if (pm.request_index < result.factor_ids.size()) ids.push_back(result.factor_ids[pm.request_index]);
    skew_.accept(std::move(ids), smoother);
  }
  if (auto_.active()) {
    for (const auto& pm : plan.measurements)
      if (pm.request_index < result.factor_ids.size()) auto_.addFactor(result.factor_ids[pm.request_index], pm.factor);
    auto_.accept(smoother);
  }
}

void GnssProblemBase::sampleGuardFix(const Epoch& epoch, EpochPlan& plan) {
  if (!lock_in_.fixDue()) return;
  const SingleEpochFix fix = solveFix(epoch, true);
  if (fix.ok() || fix.status == SingleEpochFixStatus::kNotConverged) plan.guard_fix = fix.position;
}

namespace {

constexpr double kQIsb = 1e-4;  // m²/s, ISB random walk

void addIsbVariable(EpochPlan& plan, Key key, double value) {
  plan.request.addVector(key, Eigen::VectorXd::Constant(1, value), plan.time);
  plan.request.variables.back().relinearize_threshold = Eigen::VectorXd::Constant(1, relinearization::kLinear);
  plan.request.variables.back().wildfire_threshold = Eigen::VectorXd::Constant(1, backsubstitution::kClock);
}

void addIsbPrior(EpochPlan& plan, Key key, double value) {
  plan.request.addFactor(
      std::make_shared<PriorFactor>(key, Eigen::VectorXd::Constant(1, value), NoiseModel::isotropic(1, 1000.0)));
}

}  // namespace

int GnssProblemBase::systemOfSlot(const Epoch& epoch, int slot) const {
  for (const auto& m : epoch.pseudoranges)
    if (slotOf(static_cast<int>(m.system)) == slot) return static_cast<int>(m.system);
  return -1;
}

void GnssProblemBase::planFirstIsbs(const Epoch& epoch, EpochPlan& plan, const SingleEpochFix& fix,
                                    IsbChain& chain) const {
  chain.pending.assign(numSlots(), 0);
  for (int c = 0; c < numSlots(); ++c) {
    const int system = systemOfSlot(epoch, c);
    if (system < 0) continue;
    double isb = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t j = 0; j < fix.isb_constellations.size(); ++j)
      if (fix.isb_constellations[j] == system && fix.isb_observed[j]) isb = fix.isb[j];
    if (!std::isfinite(isb)) isb = isbGuess(epoch, system, fix.position, fix.clock, clock_correction_);
    const Key key = nextIsbKey();
    addIsbVariable(plan, key, isb);
    addIsbPrior(plan, key, isb);
    chain.pending[c] = key;
  }
}

void GnssProblemBase::planIsbs(const Epoch& epoch, EpochPlan& plan, const Eigen::Vector3d& p, double b,
                               IsbChain& chain) const {
  chain.pending.assign(numSlots(), 0);
  for (int c = 0; c < numSlots(); ++c) {
    if (c < static_cast<int>(chain.keys.size()) && chain.keys[c] != 0) {
      const Key key = nextIsbKey();
      addIsbVariable(plan, key, chain.values[c]);
      plan.request.addFactor(std::make_shared<RandomWalkFactor>(chain.keys[c], key, 1, 0,
                                                                Eigen::VectorXd::Constant(1, kQIsb),
                                                                plan.time - chain.times[c]));
      chain.pending[c] = key;
    } else if (const int system = systemOfSlot(epoch, c); system >= 0) {
      const Key key = nextIsbKey();
      const double guess = isbGuess(epoch, system, p, b, plan.clock_correction_m);
      addIsbVariable(plan, key, guess);
      addIsbPrior(plan, key, guess);
      chain.pending[c] = key;
    }
  }
}

void GnssProblemBase::acceptIsbs(const EpochPlan& plan, const Smoother& smoother, IsbChain& chain) const {
  chain.keys.resize(numSlots(), 0);
  chain.values.resize(numSlots(), 0.0);
  chain.times.resize(numSlots(), 0.0);
  for (int c = 0; c < numSlots(); ++c) {
    if (c >= static_cast<int>(chain.pending.size()) || chain.pending[c] == 0) continue;
    chain.keys[c] = chain.pending[c];
    chain.times[c] = plan.time;
    if (auto v = smoother.estimate(chain.keys[c])) chain.values[c] = (*v)[0];
  }
}

Status GnssProblemBase::addEpochPseudoranges(const Epoch& epoch, EpochPlan& plan, const IsbChain& chain,
                                             const GnssStateLayout& range_layout, Key attitude_key,
                                             const Eigen::Vector3d& lever_arm,
                                             const std::vector<double>* variance_scales) {
  if (options_.wet_delay.enabled && !epoch.pseudoranges.empty()) planWetDelay(plan);
  for (std::size_t i = 0; i < epoch.pseudoranges.size(); ++i) {
    const PseudorangeRecord& m = epoch.pseudoranges[i];
    const double scale = variance_scales && i < variance_scales->size() ? (*variance_scales)[i] : 1.0;
    const int slot = slotOf(static_cast<int>(m.system));
    Status added;
    if (slot == -1) {
      added = addPseudorange(plan, m, plan.clock_correction_m, plan.state_key, 0, range_layout, attitude_key,
                             lever_arm, scale);
    } else if (slot >= 0 && slot < static_cast<int>(chain.pending.size()) && chain.pending[slot] != 0) {
      added = addPseudorange(plan, m, plan.clock_correction_m, plan.state_key, chain.pending[slot], range_layout,
                             attitude_key, lever_arm, scale);
    }
    if (!added.ok()) return added;
  }
  return Status::success();
}

}  // namespace fixlag::gnss
