#include "fixlag/gnss/auto_adaptation.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <span>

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
  max_leverage_ = kernel.params.scalar("loo");
  settle_ = kernel.params.scalar("settle");
  options_.fit.bounds.min_inlier_sigma = kernel.params.scalar("smin");
  options_.fit.bounds.max_weight_ratio = kernel.params.scalar("wmax");
  // MAP: the start mixture is the prior, held for every fit (not the last fit's).
  prior_strength_ = kernel.params.scalar("prior");
  prior_fade_ = kernel.params.scalar("fade");
  if (prior_strength_ > 0) options_.fit.prior = mixture_.components;
}

AutoFitEvent AutoAdaptation::fit(const std::vector<double>& residuals) {
  const auto start = std::chrono::steady_clock::now();
  AutoFitEvent ev;
  ev.due = true;
  ev.residuals = residuals.size();
  // The k-th fit's prior weighs prior / k^fade residuals.
  if (prior_strength_ > 0)
    options_.fit.prior_strength = prior_strength_ / std::pow(static_cast<double>(counts_.attempted + 1), prior_fade_);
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

void AutoAdaptation::addFactor(FactorId id, std::shared_ptr<const Factor> gaussian) {
  if (!active_ || every_ <= 0) return;
  ids_.push_back({id, std::move(gaussian)});
  ++open_;
}

void AutoAdaptation::dropOldestEpoch() {
  for (std::uint32_t i = 0; i < epoch_sizes_.front(); ++i) ids_.pop_front();
  epoch_sizes_.pop_front();
}

// A residual of the estimate the kernel itself shaped is shrunk by the
// factor's leverage h = w·J Σ Jᵀ (w its kernel weight, J its whitened
// Jacobian, Σ the marginal covariance of its state): e = (1 − h)·ε. Where
// the kernel discounts many ranges, the few it keeps carry the solution
// (h near 1), their residuals shrink, the fit narrows the inlier and the
// kernel discounts more. The leave-one-out residual e/(1 − h) is what the
// range would show against the estimate made without it. Only the
// factor's first variable (the epoch state) counts: the covariance of a
// separate ISB or attitude variable is left out.
std::optional<double> AutoAdaptation::residualOf(const Entry& entry, const Smoother& smoother) {
  const auto st = smoother.factorState(entry.id);
  if (!st) return std::nullopt;
  const double e = st->whitened_value;
  if (max_leverage_ <= 0 || !entry.gaussian || !std::isfinite(e) || st->weight <= 0) return e;
  const Factor& f = *entry.gaussian;
  const Key key = f.keys().front();
  if (key != cov_key_) {
    const auto cov = smoother.marginalCovariance(key);
    if (!cov) return e;
    cov_ = *cov;
    cov_key_ = key;
  }
  // The Jacobian at the current estimate of every variable of the factor.
  const std::size_t n = f.keys().size();
  std::array<Eigen::VectorXd, 4> values;
  std::array<const double*, 4> x{};
  std::array<Eigen::MatrixXd, 4> jacobians;
  if (n > values.size()) return e;
  for (std::size_t k = 0; k < n; ++k) {
    auto v = smoother.estimate(f.keys()[k]);
    if (!v) return e;
    values[k] = std::move(*v);
    x[k] = values[k].data();
    // Only the first block is used; the others get their ambient size (a
    // tangent of another size would be the factor's to size: none has one).
    jacobians[k].resize(1, k == 0 ? cov_.rows() : values[k].size());
  }
  Eigen::VectorXd r(1);
  if (!f.whitened(std::span<const double* const>(x.data(), n), r,
                  std::span<Eigen::MatrixXd>(jacobians.data(), n)))
    return e;
  const Eigen::MatrixXd& J = jacobians[0];
  const double h = std::min(max_leverage_, st->weight * (J * cov_ * J.transpose())(0, 0));
  return h > 0 ? e / (1 - h) : e;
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
  changes_.clear();
  cov_key_ = 0;  // covariances change with every update
  std::size_t end = ids_.size();
  for (std::size_t k = epoch_sizes_.size(); k > 0 && residuals_.size() < options_.max_residuals; --k) {
    const std::size_t begin = end - epoch_sizes_[k - 1];
    for (std::size_t i = begin; i < end; ++i) {
      Entry& entry = ids_[i];
      if (const auto e = residualOf(entry, smoother)) {
        residuals_.push_back(*e);
        if (std::isfinite(entry.last) && std::isfinite(*e)) changes_.push_back(std::abs(*e - entry.last));
        entry.last = *e;
      }
    }
    end = begin;
  }
  // The oldest epochs whose pseudoranges have all left the window are dropped.
  while (epoch_sizes_.size() > 1) {
    bool any = false;
    for (std::uint32_t i = 0; i < epoch_sizes_.front() && !any; ++i)
      any = smoother.factorState(ids_[i].id).has_value();
    if (any) break;
    dropOldestEpoch();
  }
  double change = std::numeric_limits<double>::quiet_NaN();
  if (!changes_.empty()) {
    const auto mid = changes_.begin() + static_cast<std::ptrdiff_t>(changes_.size() / 2);
    std::nth_element(changes_.begin(), mid, changes_.end());
    change = *mid;
  }
  const double read_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  // Not settled: no residual read twice yet, or the median one moved more than `settle`.
  if (settle_ > 0 && !(change <= settle_)) {
    ++counts_.unsettled;
    last_.unsettled = true;
    last_.residual_change = change;
    last_.microseconds = read_us;
    return;
  }
  last_ = fit(residuals_);
  last_.residual_change = change;
  last_.microseconds += read_us;
}

}  // namespace fixlag::gnss
