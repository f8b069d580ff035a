// A Gaussian mixture model of signed whitened residuals e = (predicted −
// measured)/σ and its maximum-likelihood fit. Component 0 is the inlier
// (mean 0: a common offset is the receiver clock's); the others are outlier
// components. An outlier component whose mean is free (ErrorMixtureBounds)
// may move to e < 0 only: NLOS delays lengthen a range, which makes e
// negative. The fit minimizes the mean negative log-likelihood with a
// bounded gradient method (NLopt; a MAP fit with ErrorMixtureFitOptions::prior),
// warm-started from the given parameters,
// and keeps those parameters when the window is degenerate or the fit does
// not improve the likelihood.
#pragma once

#include <string>
#include <vector>

#include "fixlag/common/status.hpp"

namespace fixlag {

struct MixtureComponent {
  double weight = 1;  ///< in (0, 1]; the weights of a mixture sum to 1
  double mean = 0;    ///< σ units
  double sigma = 1;   ///< σ units, > 0
  /// 0: Gaussian N(mean, sigma²). > 0: a late component whose residual is
  /// e = mean + n − d, n ~ N(0, sigma²), d ≥ 0 an exponentially distributed
  /// delay of this mean (σ units): an exponentially modified Gaussian, whose
  /// log-density falls linearly, not quadratically, with the delay.
  double delay = 0;
  /// 0: the Gaussian (or delayed) form above. > 0 (outliers only, no
  /// delay): a Student-t of this many degrees of freedom, location `mean`,
  /// scale `sigma`. Its log-density falls only logarithmically, so the
  /// kernel's weight of a residual far in it falls like 1/e² (a Gaussian
  /// gross component keeps a weight ≥ inlier σ² / its σ² however far):
  /// a residual that no component explains loses its pull.
  double dof = 0;
  static constexpr double kMaxDof = 100;  ///< beyond, a Gaussian is as good
};

struct ErrorMixture {
  std::vector<MixtureComponent> components;  ///< inlier first

  /// Ok, or what is wrong ("component 2: sigma must be positive and finite"):
  /// at least two components, weights positive and summing to 1 (±1e-6),
  /// finite means, positive finite sigmas, inlier mean 0, no positive mean,
  /// dof in [0, kMaxDof], not on the inlier nor with a delay.
  Status validate() const;
  /// log p(e).
  double logDensity(double e) const;
  /// d log p(e) / de.
  double logDensityDerivative(double e) const;
  /// Mean of −log p(e) over `residuals` (+inf when empty).
  double meanNegativeLogLikelihood(const std::vector<double>& residuals) const;
  /// "w=0.8,0.15,0.05:s=1,3,30:mu=0,-3,0", the `auto` kernel's parameters.
  std::string toSpecParameters() const;
};

/// log of one component's density at e (no weight), and its derivative in e.
double componentLogDensity(const MixtureComponent& c, double e);
double componentLogDensityDerivative(const MixtureComponent& c, double e);

/// Bounds of the fit, in σ units. They give each component its role, so
/// that a fit cannot trade one for another: the inlier (component 0, mean
/// 0); late components, whose mean is fitted (those `fit_mean` names, never
/// the inlier), kept in [min_mean, max_late_mean] with max_late_mean < 0, so
/// that they stay one-sided; symmetric gross components (mean 0, not
/// fitted), at least min_gross_sigma wide.
struct ErrorMixtureBounds {
  double min_inlier_sigma = 0.3, max_inlier_sigma = 5.0;
  double min_late_sigma = 0.3, max_late_sigma = 100.0;
  double min_gross_sigma = 4.0, max_gross_sigma = 300.0;
  double min_mean = -200.0, max_late_mean = -1.0;
  double min_delay = 0.3, max_delay = 100.0;  ///< of delayed components (MixtureComponent::delay)
  /// Each outlier's weight relative to the inlier's stays in [min_weight, 1/min_weight].
  double min_weight = 1e-3;
  /// > 0: each outlier's weight is at most this times the inlier's (tighter
  /// than 1/min_weight), so that the inlier stays the body of the residuals
  /// and cannot hand that role to an outlier component. 0: 1/min_weight.
  double max_weight_ratio = 0;
  std::vector<bool> fit_mean;  ///< per component; empty: every outlier whose start mean is < 0

  Status validate() const;
};

struct ErrorMixtureFitOptions {
  ErrorMixtureBounds bounds;
  std::size_t min_residuals = 30;  ///< fewer: degenerate, keep the start
  double min_spread = 1e-6;        ///< residuals' standard deviation below this: degenerate
  int max_evaluations = 300;
  double relative_tolerance = 1e-7;  ///< on the parameters (NLopt xtol_rel)
  /// Residuals beyond this |e| are clamped to it, so that one absurd value
  /// cannot stretch a component beyond its bound.
  double max_abs_residual = 1e4;
  /// MAP instead of ML when > 0 and `prior` is set: the objective adds
  /// (prior_strength / n)·½‖x − x_prior‖² to the mean NLL of the n
  /// residuals, x the fit's parameters (log weight ratios, log sigmas, free
  /// means, log delays; MixtureLikelihood) and x_prior those of `prior` (of
  /// the same structure as the start). A window of few residuals then moves
  /// the mixture little from the prior; prior_strength residuals weigh as
  /// much as the prior does.
  double prior_strength = 0;
  std::vector<MixtureComponent> prior;  ///< empty: no prior (ML)

  Status validate() const;
};

enum class MixtureFitOutcome {
  kFitted,          ///< the fit improved the likelihood: `mixture` is new
  kTooFew,          ///< fewer than min_residuals finite residuals
  kNoSpread,        ///< all (nearly) equal
  kFailed,          ///< the optimizer failed or returned non-finite values
  kNotImproved,     ///< no better than the start on this window
};
const char* toString(MixtureFitOutcome outcome);

struct MixtureFitResult {
  MixtureFitOutcome outcome = MixtureFitOutcome::kFailed;
  ErrorMixture mixture;          ///< the fitted mixture, or the start unchanged
  double start_nll = 0;          ///< mean NLL of the start on the residuals (when computed)
  double nll = 0;                ///< mean NLL of `mixture`
  /// The objective the fit minimized at the start and at `mixture`: the
  /// mean NLL plus the prior's term (ErrorMixtureFitOptions::prior_strength).
  double start_objective = 0, objective = 0;
  int evaluations = 0;
  bool fitted() const { return outcome == MixtureFitOutcome::kFitted; }
};

/// The ML fit of `start`'s structure to `residuals`, starting from `start`
/// (clamped into the bounds). Preconditions: start.validate() and
/// options.validate() ok (checked: a failure comes back as kFailed with the
/// start). Never throws.
MixtureFitResult fitErrorMixture(const std::vector<double>& residuals, const ErrorMixture& start,
                                 const ErrorMixtureFitOptions& options = {}) noexcept;

/// The fit's objective and its gradient, exposed for tests: mean NLL of
/// `residuals` at parameter vector `x` for the structure of `start` and
/// `bounds` (x = logits of components 1.., log sigmas, free means, in that
/// order), gradient written to `gradient` (resized).
class MixtureLikelihood {
 public:
  MixtureLikelihood(const ErrorMixture& structure, const ErrorMixtureBounds& bounds);
  std::size_t dimension() const { return dimension_; }
  std::vector<double> pack(const ErrorMixture& mixture) const;
  ErrorMixture unpack(const std::vector<double>& x) const;
  void bounds(std::vector<double>& lower, std::vector<double>& upper) const;
  double value(const std::vector<double>& x, const std::vector<double>& residuals,
               std::vector<double>* gradient) const;

 private:
  std::size_t k_ = 0;
  std::vector<bool> fit_mean_;
  std::vector<int> mean_index_;  ///< index in x of a component's free mean, -1 when fixed
  std::vector<int> delay_index_;  ///< index in x of a delayed component's log delay, -1 for a Gaussian
  std::vector<double> fixed_mean_;
  std::vector<double> dof_;  ///< per component, fixed (not fitted)
  ErrorMixtureBounds bounds_;
  std::size_t dimension_ = 0;
};

}  // namespace fixlag
