#include "fixlag/gnss/auto_adaptation.hpp"

#include <chrono>
#include <cmath>

#include "fixlag/kernels/mixture_kernel.hpp"

namespace fixlag::gnss {

Status AutoAdaptationOptions::validate() const {
  if (window_epochs < 0) return Status::invalidArgument("auto adaptation window_epochs must be >= 0 (0: the whole window)");
  if (max_residuals < 2) return Status::invalidArgument("auto adaptation max_residuals must be >= 2");
  if (Status s = fit.validate(); !s.ok()) return Status::invalidArgument("auto adaptation: " + s.message());
  return Status::success();
}

AutoAdaptation::AutoAdaptation(const AutoAdaptationOptions& options, const KernelInstance& kernel)
    : options_(options) {
  const bool is_auto = kernel.kernel && kernel.descriptor && kernel.descriptor->name == "auto";
  if (!is_auto) return;
  Result<ErrorMixture> m = autoKernelMixture(kernel.params);
  if (!m.ok()) return;  // the registry made the kernel from these: cannot happen
  mixture_ = std::move(*m);
  kernel_ = kernel.kernel;
  active_ = true;
  every_ = options_.enabled ? static_cast<int>(kernel.params.scalar("every")) : 0;
  options_.fit.min_residuals = static_cast<std::size_t>(kernel.params.scalar("min"));
}

AutoFitEvent AutoAdaptation::fit(const std::vector<double>& residuals) {
  const auto start = std::chrono::steady_clock::now();
  AutoFitEvent ev;
  ev.due = true;
  ev.residuals = residuals.size();
  const MixtureFitResult r = fitErrorMixture(residuals, mixture_, options_.fit);
  ev.outcome = r.outcome;
  ++counts_.attempted;
  switch (r.outcome) {
    case MixtureFitOutcome::kFitted:
      ++counts_.fitted;
      mixture_ = r.mixture;
      kernel_ = std::make_shared<const MixtureKernel>(mixture_);
      break;
    case MixtureFitOutcome::kTooFew: ++counts_.too_few; break;
    case MixtureFitOutcome::kNoSpread: ++counts_.no_spread; break;
    case MixtureFitOutcome::kFailed: ++counts_.failed; break;
    case MixtureFitOutcome::kNotImproved: ++counts_.not_improved; break;
  }
  ev.microseconds = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  return ev;
}

void AutoAdaptation::accept(std::vector<FactorId> factors, const Smoother& smoother) {
  last_ = AutoFitEvent{};
  if (!active_ || every_ <= 0) return;
  epochs_.push_back(std::move(factors));
  if (options_.window_epochs > 0)
    while (static_cast<int>(epochs_.size()) > options_.window_epochs) epochs_.pop_front();
  if (++accepted_ % static_cast<std::uint64_t>(every_) != 0) return;
  const auto start = std::chrono::steady_clock::now();
  // Epochs whose pseudoranges have all left the window are dropped.
  std::vector<double> residuals;
  for (auto it = epochs_.rbegin(); it != epochs_.rend() && residuals.size() < options_.max_residuals; ++it)
    for (FactorId id : *it)
      if (const auto st = smoother.factorState(id)) residuals.push_back(st->whitened_value);
  // The oldest epochs whose pseudoranges have all left the window are dropped.
  while (!epochs_.empty()) {
    bool any = false;
    for (FactorId id : epochs_.front()) any = any || smoother.factorState(id).has_value();
    if (any || epochs_.size() == 1) break;
    epochs_.pop_front();
  }
  const double read_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  last_ = fit(residuals);
  last_.microseconds += read_us;
}

}  // namespace fixlag::gnss
