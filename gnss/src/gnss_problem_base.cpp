#include "gnss_problem_base.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "fixlag/factors/pseudorange_model.hpp"
#include "fixlag/kernels/floored_kernel.hpp"
#include "fixlag/kernels/m_estimators.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"
#include "fixlag/kernels/switchable_factor.hpp"
#include "fixlag/gnss/backsubstitution.hpp"
#include "fixlag/gnss/relinearization.hpp"
#include "fixlag/gnss/robust_pseudorange.hpp"

namespace fixlag::gnss {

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

// The lock-in guard's kernel: convex, so IRLS cannot stay stuck, and skewed
// (Huber at its default k early, Huber 0.5 late) so that its pull does not drag the
// estimate onto the NLOS-delayed solution the way a symmetric Huber does.
RobustKernelPtr recoveryKernel() {
  static const RobustKernelPtr kernel = std::make_shared<const SkewedKernel>(
      std::make_shared<const HuberKernel>(kHuberDefaultK), std::make_shared<const HuberKernel>(0.5), "lock-in-recovery");
  return kernel;
}

}  // namespace

GnssProblemBase::GnssProblemBase(const ProblemOptions& options, double guard_fix_distance_m)
    : options_(options), fix_distance_m_(guard_fix_distance_m), early_monitor_(options.skew_adaptation.monitor) {
  const KernelInstance& k = options_.kernel;
  const SkewAdaptationOptions& a = options_.skew_adaptation;
  const bool skew = k.kernel && k.descriptor && k.descriptor->name == "skew";
  adapts_ = a.enabled && skew;
  // Decided once: plan() asks for every pseudorange of every epoch.
  has_start_window_ = options_.nlos_aware_initial_fix && options_.start_window_s > 0 && guarded() && !skew;
}

RobustKernelPtr GnssProblemBase::cleanKernel() {
  const KernelParams& p = options_.kernel.params;
  const SkewAdaptationOptions& a = options_.skew_adaptation;
  const double late = p.scalar("late");
  const double spread = early_monitor_.earlySpread();
  double wanted = std::isfinite(spread) ? std::min(late, a.late_spread_factor * spread) : late;
  if (wanted < late) wanted = std::max(0.05, 0.05 * std::round(wanted / 0.05));  // a few kernels, not one an epoch
  if (!clean_kernel_ || wanted != clean_late_) {
    clean_late_ = wanted;
    clean_kernel_ = makeSkewKernel(p.scalar("early") * a.early_factor, wanted, p.scalar("floor"));
  }
  return clean_kernel_;
}

SingleEpochFix GnssProblemBase::solveFix(const Epoch& epoch, bool quick) const {
  std::vector<EpochPseudorange> meas;
  meas.reserve(epoch.pseudoranges.size());
  for (const auto& m : epoch.pseudoranges)
    meas.push_back({Eigen::Vector3d(m.satellite[0], m.satellite[1], m.satellite[2]),
                    m.pseudorange - clock_correction_, m.variance, static_cast<int>(m.system)});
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
  return solveSingleEpochFix(meas, o);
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

void GnssProblemBase::addPseudorange(EpochPlan& plan, const PseudorangeRecord& m, double correction,
                                     Key state, Key isb_key, const GnssStateLayout& layout) {
  const Eigen::Vector3d s(m.satellite[0], m.satellite[1], m.satellite[2]);
  const double rho = m.pseudorange - correction;
  const bool starting = inStartWindow(plan.time) && !recovering_;
  const bool switched = options_.kernel.needsSwitchVariable() && !recovering_ && !starting;
  RobustKernelPtr kernel = switched ? nullptr : options_.kernel.kernel;
  if (starting) {
    plan.start_window = true;
    kernel = startKernel();
  }
  if (adapts() && early_monitor_.clean() && early_monitor_.earlySpread() < options_.skew_adaptation.max_early_spread &&
      !recovering_) {
    plan.clean_regime = true;
    kernel = cleanKernel();
  }
  if (recovering_) {
    plan.lock_in_recovery = true;
    kernel = recoveryKernel();
  }
  PseudorangeTarget target;
  target.state = state;
  target.layout = layout;
  target.isb_index = isb_key != 0 ? 0 : -1;
  target.isb_key = isb_key;
  target.time = plan.time;
  const Result<AddedPseudorange> added =
      switched ? gnss::addPseudorange(plan.request, target, s, rho, m.variance, options_.kernel,
                                      symbol('s', switch_counter_))
               : gnss::addPseudorange(plan.request, target, s, rho, m.variance, kernel);
  if (!added.ok()) throw std::invalid_argument(added.status().message());
  if (added->switch_key != 0) ++switch_counter_;  // a refused pseudorange uses no key
  PlannedMeasurement pm;
  pm.satellite_id = m.satellite_id;
  pm.system = static_cast<int>(m.system);
  pm.factor = added->factor;
  pm.request_index = added->request_index;
  pm.switch_key = added->switch_key;
  plan.measurements.push_back(std::move(pm));
}

void GnssProblemBase::updateLockIn(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother) {
  const LockInGuardOptions& guard = options_.lock_in;
  if (!guard.enabled) return;
  if (!guarded()) return;
  std::vector<std::pair<FactorId, Key>> ids;
  for (const auto& pm : plan.measurements)
    if (pm.request_index < result.factor_ids.size()) ids.emplace_back(result.factor_ids[pm.request_index], pm.switch_key);
  guard_epochs_.push_back(std::move(ids));
  if (plan.guard_fix && result.newest == plan.state_key) {
    const auto samples = static_cast<std::size_t>(std::max(1, guard.fix_samples));
    fix_distances_.push_back((position(result.newest_estimate) - *plan.guard_fix).norm());
    while (fix_distances_.size() > samples) fix_distances_.pop_front();
    if (fix_distances_.size() == samples) {
      std::vector<double> d(fix_distances_.begin(), fix_distances_.end());
      std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
      const double median = d[d.size() / 2];
      if (median > fix_distance_m_) distance_alarm_ = true;
      else if (median < 0.5 * fix_distance_m_) distance_alarm_ = false;
    }
  }
  if (static_cast<int>(guard_epochs_.size()) <= std::max(0, guard.delay_epochs)) {
    setRecovering();
    return;
  }
  const auto watched = std::move(guard_epochs_.front());
  guard_epochs_.pop_front();
  int down = 0, n = 0;
  for (const auto& [id, switch_key] : watched) {
    double w = 1;
    if (switch_key != 0) {
      const auto s = smoother.estimate(switch_key);
      if (!s) continue;
      w = std::clamp((*s)[0], 0.0, 1.0);
    } else {
      const auto st = smoother.factorState(id);
      if (!st) continue;
      w = st->weight;
    }
    ++n;
    down += w < 0.5;
  }
  if (n > 0) {
    downweighted_share_ += guard.smoothing * (static_cast<double>(down) / n - downweighted_share_);
    if (downweighted_share_ > guard.enter_share) share_alarm_ = true;
    else if (downweighted_share_ < guard.leave_share) share_alarm_ = false;
  }
  setRecovering();
}

void GnssProblemBase::updateSkewAdaptation(const EpochPlan& plan, const UpdateResult& result,
                                           const Smoother& smoother) {
  if (!adapts()) return;
  std::vector<FactorId> ids;
  ids.reserve(plan.measurements.size());
  for (const auto& pm : plan.measurements)
    if (pm.request_index < result.factor_ids.size()) ids.push_back(result.factor_ids[pm.request_index]);
  monitor_epochs_.push_back(std::move(ids));
  if (static_cast<int>(monitor_epochs_.size()) <= std::max(0, options_.skew_adaptation.delay_epochs)) return;
  std::vector<double> residuals;
  residuals.reserve(monitor_epochs_.front().size());
  for (FactorId id : monitor_epochs_.front())
    if (const auto st = smoother.factorState(id)) residuals.push_back(st->whitened_value);
  monitor_epochs_.pop_front();
  early_monitor_.addEpoch(residuals);
}

bool GnssProblemBase::inStartWindow(double time) const {
  if (!has_start_window_) return false;
  // Until an epoch with pseudoranges is accepted, this one would be the first.
  return !start_time_ || time - *start_time_ < options_.start_window_s;
}

RobustKernelPtr GnssProblemBase::startKernel() {
  if (!start_kernel_) start_kernel_ = makeSkewKernel();
  return start_kernel_;
}

// A convex kernel (l2, huber) has a single minimum to converge to: nothing to guard.
bool GnssProblemBase::guarded() const {
  const KernelInstance& k = options_.kernel;
  if (k.needsSwitchVariable()) return true;
  return k.kernel && !(k.descriptor && k.descriptor->flags.convex);
}

void GnssProblemBase::setRecovering() {
  recovering_ = share_alarm_ || distance_alarm_;
}

void GnssProblemBase::sampleGuardFix(const Epoch& epoch, EpochPlan& plan) {
  const LockInGuardOptions& guard = options_.lock_in;
  if (!guard.enabled || !guarded() || guard.fix_interval_epochs <= 0) return;
  if (guard_epoch_counter_++ % static_cast<std::uint64_t>(guard.fix_interval_epochs) != 0) return;
  const SingleEpochFix fix = solveFix(epoch, true);
  if (fix.ok() || fix.status == SingleEpochFixStatus::kNotConverged) plan.guard_fix = fix.position;
}

}  // namespace fixlag::gnss
