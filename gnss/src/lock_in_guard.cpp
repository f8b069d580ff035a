#include "fixlag/gnss/lock_in_guard.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "option_checks.hpp"

#include "fixlag/kernels/m_estimators.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"

namespace fixlag::gnss {
using detail::finitePositive;
using detail::number;

Status LockInGuardOptions::validate() const {
  if (Status s = detail::atLeast("lock-in guard delay_epochs", delay_epochs, 0); !s.ok()) return s;
  if (!(leave_share >= 0 && leave_share <= enter_share && enter_share <= 1))
    return Status::invalidArgument("lock-in guard shares must satisfy 0 <= leave_share <= enter_share <= 1; got "
                                   "leave_share " + number(leave_share) + ", enter_share " + number(enter_share));
  if (!(smoothing > 0 && smoothing <= 1))
    return Status::invalidArgument("lock-in guard smoothing must be in (0, 1]; got " + number(smoothing));
  if (fix_interval_epochs < 0)
    return Status::invalidArgument("lock-in guard fix_interval_epochs must be >= 0 (0: no single-epoch check); got " +
                                   std::to_string(fix_interval_epochs));
  if (Status s = detail::atLeast("lock-in guard fix_samples", fix_samples, 1); !s.ok()) return s;
  if (!finitePositive(fix_distance_m))
    return Status::invalidArgument("lock-in guard fix_distance_m must be positive and finite (m); got " +
                                   number(fix_distance_m));
  if (!finitePositive(cv_fix_distance_m))
    return Status::invalidArgument("lock-in guard cv_fix_distance_m must be positive and finite (m); got " +
                                   number(cv_fix_distance_m));
  return Status::success();
}

bool mayLockIn(const KernelInstance& kernel) {
  if (kernel.needsSwitchVariable()) return true;
  return kernel.kernel && !(kernel.descriptor && kernel.descriptor->flags.convex);
}

LockInGuard::LockInGuard(const LockInGuardOptions& options, const KernelInstance& kernel, double fix_distance_m)
    : options_(options), active_(options.enabled && mayLockIn(kernel)), fix_distance_m_(fix_distance_m) {}

bool LockInGuard::fixDue() {
  if (!active_ || options_.fix_interval_epochs <= 0) return false;
  return planned_++ % static_cast<std::uint64_t>(options_.fix_interval_epochs) == 0;
}

void LockInGuard::accept(std::vector<WatchedPseudorange> watched, std::optional<double> fix_distance,
                         const WeightReader& weight) {
  if (!active_) return;
  epochs_.push_back(std::move(watched));
  if (fix_distance) {
    const auto samples = static_cast<std::size_t>(std::max(1, options_.fix_samples));
    fix_distances_.push_back(*fix_distance);
    while (fix_distances_.size() > samples) fix_distances_.pop_front();
    if (fix_distances_.size() == samples) {
      std::vector<double> d(fix_distances_.begin(), fix_distances_.end());
      std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
      const double median = d[d.size() / 2];
      if (median > fix_distance_m_) distance_alarm_ = true;
      else if (median < 0.5 * fix_distance_m_) distance_alarm_ = false;
    }
  }
  if (static_cast<int>(epochs_.size()) > std::max(0, options_.delay_epochs)) {
    const std::vector<WatchedPseudorange> oldest = std::move(epochs_.front());
    epochs_.pop_front();
    int down = 0, n = 0;
    for (const WatchedPseudorange& w : oldest) {
      const std::optional<double> v = weight(w);
      if (!v) continue;
      ++n;
      down += *v < 0.5;
    }
    if (n > 0) {
      share_ += options_.smoothing * (static_cast<double>(down) / n - share_);
      if (share_ > options_.enter_share) share_alarm_ = true;
      else if (share_ < options_.leave_share) share_alarm_ = false;
    }
  }
  recovering_ = share_alarm_ || distance_alarm_;
}

RobustKernelPtr LockInGuard::proposal() const {
  // Convex, so IRLS cannot stay stuck, and skewed so that its pull does not
  // drag the estimate onto the NLOS-delayed solution the way a symmetric
  // Huber does.
  static const RobustKernelPtr kernel = std::make_shared<const SkewedKernel>(
      std::make_shared<const HuberKernel>(kHuberDefaultK), std::make_shared<const HuberKernel>(0.5),
      "lock-in-recovery");
  return recovering_ ? kernel : nullptr;
}

LockInGuard::WeightReader LockInGuard::smootherWeights(const Smoother& smoother) {
  return [&smoother](const WatchedPseudorange& w) -> std::optional<double> {
    if (w.switch_key != 0) {
      const auto s = smoother.estimate(w.switch_key);
      if (!s) return std::nullopt;
      return std::clamp((*s)[0], 0.0, 1.0);
    }
    const auto st = smoother.factorState(w.factor);
    if (!st) return std::nullopt;
    return st->weight;
  };
}

}  // namespace fixlag::gnss
