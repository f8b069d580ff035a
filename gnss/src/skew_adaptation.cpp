#include "fixlag/gnss/skew_adaptation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "option_checks.hpp"

#include "fixlag/kernels/skewed_kernel.hpp"

namespace fixlag::gnss {
using detail::finitePositive;
using detail::number;

Status SkewAdaptationOptions::validate() const {
  if (Status s = detail::atLeast("skew adaptation delay_epochs", delay_epochs, 0); !s.ok()) return s;
  if (!finitePositive(early_factor))
    return Status::invalidArgument("skew adaptation early_factor must be positive and finite; got " + number(early_factor));
  if (!finitePositive(late_spread_factor))
    return Status::invalidArgument("skew adaptation late_spread_factor must be positive and finite; got " +
                                   number(late_spread_factor));
  if (!(max_early_spread > 0))
    return Status::invalidArgument("skew adaptation max_early_spread must be > 0 (inf: no limit); got " +
                                   number(max_early_spread));
  const EarlyOutlierMonitorOptions& m = monitor;
  if (!finitePositive(m.early_sigma))
    return Status::invalidArgument("skew adaptation monitor.early_sigma must be positive and finite; got " +
                                   number(m.early_sigma));
  if (!(m.smoothing > 0 && m.smoothing <= 1))
    return Status::invalidArgument("skew adaptation monitor.smoothing must be in (0, 1]; got " + number(m.smoothing));
  if (!(m.initial_share >= 0 && m.initial_share <= 1))
    return Status::invalidArgument("skew adaptation monitor.initial_share must be in [0, 1]; got " +
                                   number(m.initial_share));
  if (!(m.enter_share >= 0 && m.enter_share <= m.leave_share && m.leave_share <= 1))
    return Status::invalidArgument(
        "skew adaptation monitor shares must satisfy 0 <= enter_share <= leave_share <= 1; got enter_share " +
        number(m.enter_share) + ", leave_share " + number(m.leave_share));
  return Status::success();
}

SkewAdaptation::SkewAdaptation(const SkewAdaptationOptions& options, const KernelInstance& kernel)
    : options_(options), monitor_(options.monitor) {
  const bool skew = kernel.kernel && kernel.descriptor && kernel.descriptor->name == "skew";
  active_ = options_.enabled && skew;
  if (active_) {
    early_ = kernel.params.scalar("early");
    late_ = kernel.params.scalar("late");
    floor_ = kernel.params.scalar("floor");
  }
}

bool SkewAdaptation::clean() const {
  return active_ && monitor_.clean() && monitor_.earlySpread() < options_.max_early_spread;
}

void SkewAdaptation::accept(std::vector<FactorId> factors, const Smoother& smoother) {
  if (!active_) return;
  epochs_.push_back(std::move(factors));
  if (static_cast<int>(epochs_.size()) <= std::max(0, options_.delay_epochs)) return;
  std::vector<double> residuals;
  residuals.reserve(epochs_.front().size());
  for (FactorId id : epochs_.front())
    if (const auto st = smoother.factorState(id)) residuals.push_back(st->whitened_value);
  epochs_.pop_front();
  monitor_.addEpoch(residuals);
}

RobustKernelPtr SkewAdaptation::cleanKernel() {
  const double spread = monitor_.earlySpread();
  double wanted = std::isfinite(spread) ? std::min(late_, options_.late_spread_factor * spread) : late_;
  if (wanted < late_) wanted = std::max(0.05, 0.05 * std::round(wanted / 0.05));  // a few kernels, not one an epoch
  if (!clean_kernel_ || wanted != clean_late_) {
    clean_late_ = wanted;
    clean_kernel_ = makeSkewKernel(early_ * options_.early_factor, wanted, floor_);
  }
  return clean_kernel_;
}

RobustKernelPtr SkewAdaptation::proposal() { return clean() ? cleanKernel() : nullptr; }

}  // namespace fixlag::gnss
