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

void AutoAdaptation::addFactor(FactorId id) {
  if (!active_ || every_ <= 0) return;
  ids_.push_back(id);
  ++open_;
}

void AutoAdaptation::dropOldestEpoch() {
  for (std::uint32_t i = 0; i < epoch_sizes_.front(); ++i) ids_.pop_front();
  epoch_sizes_.pop_front();
}

void AutoAdaptation::accept(const Smoother& smoother) {
  last_ = AutoFitEvent{};
  if (!active_ || every_ <= 0) return;
  epoch_sizes_.push_back(open_);
  open_ = 0;
  if (options_.window_epochs > 0)
    while (static_cast<int>(epoch_sizes_.size()) > options_.window_epochs) dropOldestEpoch();
  if (++accepted_ % static_cast<std::uint64_t>(every_) != 0) return;
  const auto start = std::chrono::steady_clock::now();
  // The newest epochs first, until max_residuals are read.
  residuals_.clear();
  std::size_t end = ids_.size();
  for (std::size_t k = epoch_sizes_.size(); k > 0 && residuals_.size() < options_.max_residuals; --k) {
    const std::size_t begin = end - epoch_sizes_[k - 1];
    for (std::size_t i = begin; i < end; ++i)
      if (const auto st = smoother.factorState(ids_[i])) residuals_.push_back(st->whitened_value);
    end = begin;
  }
  // The oldest epochs whose pseudoranges have all left the window are dropped.
  while (epoch_sizes_.size() > 1) {
    bool any = false;
    for (std::uint32_t i = 0; i < epoch_sizes_.front() && !any; ++i)
      any = smoother.factorState(ids_[i]).has_value();
    if (any) break;
    dropOldestEpoch();
  }
  const double read_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  last_ = fit(residuals_);
  last_.microseconds += read_us;
}

}  // namespace fixlag::gnss
