#include "fixlag/kernels/error_mixture.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>

namespace fixlag {
namespace {

constexpr double kHalfLog2Pi = 0.91893853320467274178;

bool finite(double v) { return std::isfinite(v); }

std::string number(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

// log Φ̄(z) = log P(N(0,1) > z), stable for large z.
double logUpperTail(double z) {
  if (z < 25) return std::log(0.5 * std::erfc(z / std::sqrt(2.0)));
  const double iz2 = 1 / (z * z);
  return -0.5 * z * z - std::log(z) - kHalfLog2Pi + std::log1p(-iz2 + 3 * iz2 * iz2 - 15 * iz2 * iz2 * iz2);
}

// φ(z)/Φ̄(z), the inverse Mills ratio.
double millsRatio(double z) {
  if (z < 25) return std::exp(-0.5 * z * z - kHalfLog2Pi - logUpperTail(z));
  const double iz2 = 1 / (z * z);
  return z / (1 - iz2 + 3 * iz2 * iz2 - 15 * iz2 * iz2 * iz2);
}

// log of the Student-t normalizer Γ((ν+1)/2) / (Γ(ν/2) √(νπ)); tgamma, not
// lgamma (which writes the global signgam: runs share a process); ν ≤
// MixtureComponent::kMaxDof keeps Γ finite.
double studentLogNormalizer(double nu) {
  return std::log(std::tgamma(0.5 * (nu + 1)) / std::tgamma(0.5 * nu)) - 0.5 * std::log(nu * std::numbers::pi);
}

}  // namespace

double componentLogDensity(const MixtureComponent& c, double e) {
  const double x = e - c.mean;
  if (c.dof > 0) {
    const double z = x / c.sigma;
    return studentLogNormalizer(c.dof) - std::log(c.sigma) - 0.5 * (c.dof + 1) * std::log1p(z * z / c.dof);
  }
  if (c.delay <= 0) {
    const double z = x / c.sigma;
    return -std::log(c.sigma) - kHalfLog2Pi - 0.5 * z * z;
  }
  // p(x) = (1/τ) exp(x/τ + s²/(2τ²)) Φ̄(x/s + s/τ), x = e − mean.
  const double tau = c.delay, sg = c.sigma;
  return -std::log(tau) + x / tau + sg * sg / (2 * tau * tau) + logUpperTail(x / sg + sg / tau);
}

double componentLogDensityDerivative(const MixtureComponent& c, double e) {
  const double x = e - c.mean;
  if (c.dof > 0) {
    const double z = x / c.sigma;
    return -(c.dof + 1) * z / (c.sigma * (c.dof + z * z));
  }
  if (c.delay <= 0) return -x / (c.sigma * c.sigma);
  return 1 / c.delay - millsRatio(x / c.sigma + c.sigma / c.delay) / c.sigma;
}

namespace {

// log N(e; mean, sigma²) + log weight for every component, and their log-sum-exp.
double componentLogs(const ErrorMixture& m, double e, double* logs) {
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < m.components.size(); ++j) {
    const MixtureComponent& c = m.components[j];
    logs[j] = std::log(c.weight) + componentLogDensity(c, e);
    best = std::max(best, logs[j]);
  }
  double sum = 0;
  for (std::size_t j = 0; j < m.components.size(); ++j) sum += std::exp(logs[j] - best);
  return best + std::log(sum);
}

}  // namespace

const char* toString(MixtureFitOutcome outcome) {
  switch (outcome) {
    case MixtureFitOutcome::kFitted: return "fitted";
    case MixtureFitOutcome::kTooFew: return "too few residuals";
    case MixtureFitOutcome::kNoSpread: return "residuals all equal";
    case MixtureFitOutcome::kFailed: return "optimizer failed";
    case MixtureFitOutcome::kNotImproved: return "likelihood not improved";
  }
  return "?";
}

Status ErrorMixture::validate() const {
  if (components.size() < 2)
    return Status::invalidArgument("an error mixture needs an inlier and at least one outlier component; got " +
                                   std::to_string(components.size()) + " component(s)");
  double total = 0;
  for (std::size_t j = 0; j < components.size(); ++j) {
    const MixtureComponent& c = components[j];
    const std::string which = "component " + std::to_string(j) + ": ";
    if (!(c.weight > 0) || !finite(c.weight)) return Status::invalidArgument(which + "weight must be positive and finite; got " + number(c.weight));
    if (!(c.sigma > 0) || !finite(c.sigma)) return Status::invalidArgument(which + "sigma must be positive and finite; got " + number(c.sigma));
    if (!finite(c.mean)) return Status::invalidArgument(which + "mean must be finite");
    if (!(c.delay >= 0) || !finite(c.delay)) return Status::invalidArgument(which + "delay must be >= 0 and finite; got " + number(c.delay));
    if (!(c.dof >= 0 && c.dof <= MixtureComponent::kMaxDof))
      return Status::invalidArgument(which + "dof must be in [0, " + number(MixtureComponent::kMaxDof) + "]; got " + number(c.dof));
    if (c.dof > 0 && c.delay > 0) return Status::invalidArgument(which + "a Student-t component (dof > 0) cannot have a delay");
    if (c.mean > 0)
      return Status::invalidArgument(which + "mean must be <= 0 (an outlier component is symmetric or late, e < 0); got " +
                                     number(c.mean));
    total += c.weight;
  }
  if (components[0].dof != 0) return Status::invalidArgument("component 0 (the inlier) must be Gaussian (dof 0)");
  if (components[0].delay != 0) return Status::invalidArgument("component 0 (the inlier) cannot have a delay");
  if (components[0].mean != 0) return Status::invalidArgument("component 0 (the inlier) must have mean 0; got " + number(components[0].mean));
  if (std::abs(total - 1) > 1e-6) return Status::invalidArgument("the weights must sum to 1; they sum to " + number(total));
  return Status::success();
}

namespace {

// Scratch for the per-component logs: on the stack for the usual few
// components (the kernel evaluates these for every factor, every update).
class LogScratch {
 public:
  explicit LogScratch(std::size_t n) : heap_(n > kStack ? n : 0) {}
  double* data() { return heap_.empty() ? stack_ : heap_.data(); }

 private:
  static constexpr std::size_t kStack = 8;
  double stack_[kStack];
  std::vector<double> heap_;
};

}  // namespace

double ErrorMixture::logDensity(double e) const {
  LogScratch logs(components.size());
  return componentLogs(*this, e, logs.data());
}

double ErrorMixture::logDensityDerivative(double e) const {
  LogScratch scratch(components.size());
  double* logs = scratch.data();
  const double lp = componentLogs(*this, e, logs);
  double d = 0;
  for (std::size_t j = 0; j < components.size(); ++j) {
    const MixtureComponent& c = components[j];
    d += std::exp(logs[j] - lp) * componentLogDensityDerivative(c, e);
  }
  return d;
}

double ErrorMixture::meanNegativeLogLikelihood(const std::vector<double>& residuals) const {
  if (residuals.empty()) return std::numeric_limits<double>::infinity();
  std::vector<double> logs(components.size());
  double sum = 0;
  for (double e : residuals) sum -= componentLogs(*this, e, logs.data());
  return sum / static_cast<double>(residuals.size());
}

std::string ErrorMixture::toSpecParameters() const {
  std::ostringstream w, s, mu, tau, nu;
  nu.precision(4);
  w.precision(4);
  s.precision(4);
  mu.precision(4);
  tau.precision(4);
  bool delays = false, students = false;
  for (std::size_t j = 0; j < components.size(); ++j) {
    const char* sep = j ? "," : "";
    w << sep << components[j].weight;
    s << sep << components[j].sigma;
    mu << sep << components[j].mean;
    tau << sep << components[j].delay;
    nu << sep << components[j].dof;
    delays = delays || components[j].delay > 0;
    students = students || components[j].dof > 0;
  }
  return "w=" + w.str() + ":s=" + s.str() + ":mu=" + mu.str() + (delays ? ":tau=" + tau.str() : "") +
         (students ? ":nu=" + nu.str() : "");
}

Status ErrorMixtureBounds::validate() const {
  auto bad = [](const std::string& what) { return Status::invalidArgument("error mixture bounds: " + what); };
  if (!(min_inlier_sigma > 0 && min_inlier_sigma <= max_inlier_sigma && finite(max_inlier_sigma)))
    return bad("need 0 < min_inlier_sigma <= max_inlier_sigma < inf");
  if (!(min_late_sigma > 0 && min_late_sigma <= max_late_sigma && finite(max_late_sigma)))
    return bad("need 0 < min_late_sigma <= max_late_sigma < inf");
  if (!(min_gross_sigma > 0 && min_gross_sigma <= max_gross_sigma && finite(max_gross_sigma)))
    return bad("need 0 < min_gross_sigma <= max_gross_sigma < inf");
  if (!(min_mean < max_late_mean && max_late_mean <= 0) || !finite(min_mean))
    return bad("need min_mean < max_late_mean <= 0, both finite");
  if (!(min_weight > 0 && min_weight < 1)) return bad("min_weight must be in (0, 1)");
  if (!(max_weight_ratio == 0 || (max_weight_ratio > min_weight && finite(max_weight_ratio))))
    return bad("max_weight_ratio must be 0 (1/min_weight) or finite and > min_weight");
  return Status::success();
}

Status ErrorMixtureFitOptions::validate() const {
  if (Status s = bounds.validate(); !s.ok()) return s;
  if (min_residuals < 2) return Status::invalidArgument("error mixture fit: min_residuals must be >= 2");
  if (!(min_spread >= 0) || !finite(min_spread)) return Status::invalidArgument("error mixture fit: min_spread must be finite and >= 0");
  if (max_evaluations < 1) return Status::invalidArgument("error mixture fit: max_evaluations must be >= 1");
  if (!(relative_tolerance > 0)) return Status::invalidArgument("error mixture fit: relative_tolerance must be > 0");
  if (!(max_abs_residual > 0)) return Status::invalidArgument("error mixture fit: max_abs_residual must be > 0");
  if (!(prior_strength >= 0) || !finite(prior_strength))
    return Status::invalidArgument("error mixture fit: prior_strength must be finite and >= 0");
  return Status::success();
}

MixtureLikelihood::MixtureLikelihood(const ErrorMixture& structure, const ErrorMixtureBounds& bounds)
    : k_(structure.components.size()), bounds_(bounds) {
  fit_mean_.assign(k_, false);
  for (std::size_t j = 1; j < k_; ++j)
    fit_mean_[j] = j < bounds.fit_mean.size() ? bool(bounds.fit_mean[j]) : structure.components[j].mean < 0;
  mean_index_.assign(k_, -1);
  fixed_mean_.assign(k_, 0.0);
  std::size_t n = (k_ - 1) + k_;
  for (std::size_t j = 0; j < k_; ++j) {
    fixed_mean_[j] = structure.components[j].mean;
    if (fit_mean_[j]) mean_index_[j] = static_cast<int>(n++);
  }
  dof_.assign(k_, 0.0);
  for (std::size_t j = 0; j < k_; ++j) dof_[j] = structure.components[j].dof;
  delay_index_.assign(k_, -1);
  for (std::size_t j = 1; j < k_; ++j)
    if (structure.components[j].delay > 0) delay_index_[j] = static_cast<int>(n++);
  dimension_ = n;
}

std::vector<double> MixtureLikelihood::pack(const ErrorMixture& m) const {
  std::vector<double> x(dimension_);
  const double w0 = m.components[0].weight;
  for (std::size_t j = 1; j < k_; ++j) x[j - 1] = std::log(m.components[j].weight / w0);
  for (std::size_t j = 0; j < k_; ++j) x[k_ - 1 + j] = std::log(m.components[j].sigma);
  for (std::size_t j = 0; j < k_; ++j)
    if (mean_index_[j] >= 0) x[mean_index_[j]] = m.components[j].mean;
  for (std::size_t j = 0; j < k_; ++j)
    if (delay_index_[j] >= 0) x[delay_index_[j]] = std::log(m.components[j].delay);
  return x;
}

ErrorMixture MixtureLikelihood::unpack(const std::vector<double>& x) const {
  ErrorMixture m;
  m.components.resize(k_);
  double total = 1;
  for (std::size_t j = 1; j < k_; ++j) total += std::exp(x[j - 1]);
  for (std::size_t j = 0; j < k_; ++j) {
    MixtureComponent& c = m.components[j];
    c.weight = (j == 0 ? 1.0 : std::exp(x[j - 1])) / total;
    c.sigma = std::exp(x[k_ - 1 + j]);
    c.mean = mean_index_[j] >= 0 ? x[mean_index_[j]] : fixed_mean_[j];
    c.delay = delay_index_[j] >= 0 ? std::exp(x[delay_index_[j]]) : 0.0;
    c.dof = dof_[j];
  }
  return m;
}

void MixtureLikelihood::bounds(std::vector<double>& lower, std::vector<double>& upper) const {
  lower.assign(dimension_, 0);
  upper.assign(dimension_, 0);
  const double logit = std::log(1 / bounds_.min_weight);
  const double max_logit = bounds_.max_weight_ratio > 0 ? std::min(logit, std::log(bounds_.max_weight_ratio)) : logit;
  for (std::size_t j = 1; j < k_; ++j) {
    lower[j - 1] = -logit;
    upper[j - 1] = max_logit;
  }
  for (std::size_t j = 0; j < k_; ++j) {
    const bool late = mean_index_[j] >= 0;
    lower[k_ - 1 + j] = std::log(j == 0 ? bounds_.min_inlier_sigma : late ? bounds_.min_late_sigma : bounds_.min_gross_sigma);
    upper[k_ - 1 + j] = std::log(j == 0 ? bounds_.max_inlier_sigma : late ? bounds_.max_late_sigma : bounds_.max_gross_sigma);
    if (late) {
      lower[mean_index_[j]] = bounds_.min_mean;
      upper[mean_index_[j]] = bounds_.max_late_mean;
    }
    if (delay_index_[j] >= 0) {
      // A delayed component is late: its noise part has the late bounds.
      lower[k_ - 1 + j] = std::log(bounds_.min_late_sigma);
      upper[k_ - 1 + j] = std::log(bounds_.max_late_sigma);
      lower[delay_index_[j]] = std::log(bounds_.min_delay);
      upper[delay_index_[j]] = std::log(bounds_.max_delay);
    }
  }
}

double MixtureLikelihood::value(const std::vector<double>& x, const std::vector<double>& residuals,
                                std::vector<double>* gradient) const {
  const ErrorMixture m = unpack(x);
  if (gradient) gradient->assign(dimension_, 0.0);
  std::vector<double> logs(k_);
  double sum = 0;
  for (double e : residuals) {
    const double lp = componentLogs(m, e, logs.data());
    sum -= lp;
    if (!gradient) continue;
    std::vector<double>& g = *gradient;
    for (std::size_t j = 0; j < k_; ++j) {
      const MixtureComponent& c = m.components[j];
      const double gamma = std::exp(logs[j] - lp);
      if (j > 0) g[j - 1] -= gamma - c.weight;
      if (delay_index_[j] >= 0) {
        // d log p_j / d log s and d log τ by central differences (exact
        // forms of the exponentially modified Gaussian's are long).
        constexpr double h = 1e-6;
        MixtureComponent a = c, b = c;
        a.sigma = c.sigma * std::exp(h);
        b.sigma = c.sigma * std::exp(-h);
        g[k_ - 1 + j] -= gamma * (componentLogDensity(a, e) - componentLogDensity(b, e)) / (2 * h);
        a = c;
        b = c;
        a.delay = c.delay * std::exp(h);
        b.delay = c.delay * std::exp(-h);
        g[delay_index_[j]] -= gamma * (componentLogDensity(a, e) - componentLogDensity(b, e)) / (2 * h);
        if (mean_index_[j] >= 0) g[mean_index_[j]] += gamma * componentLogDensityDerivative(c, e);
        continue;
      }
      const double d = (e - c.mean) / c.sigma;
      if (c.dof > 0) {
        // d log p / d log s = −1 + (ν+1) z²/(ν + z²); d log p / d mean = (ν+1) z/(s (ν + z²)).
        const double q = (c.dof + 1) / (c.dof + d * d);
        g[k_ - 1 + j] -= gamma * (q * d * d - 1);
        if (mean_index_[j] >= 0) g[mean_index_[j]] -= gamma * q * d / c.sigma;
        continue;
      }
      g[k_ - 1 + j] -= gamma * (d * d - 1);
      if (mean_index_[j] >= 0) g[mean_index_[j]] -= gamma * d / c.sigma;
    }
  }
  const double n = static_cast<double>(residuals.size());
  if (gradient)
    for (double& v : *gradient) v /= n;
  return sum / n;
}

MixtureFitResult fitErrorMixture(const std::vector<double>& residuals, const ErrorMixture& start,
                                 const ErrorMixtureFitOptions& options) noexcept {
  MixtureFitResult r;
  r.mixture = start;
  if (!start.validate().ok() || !options.validate().ok()) return r;
  try {
    std::vector<double> e;
    e.reserve(residuals.size());
    for (double v : residuals)
      if (finite(v)) e.push_back(std::clamp(v, -options.max_abs_residual, options.max_abs_residual));
    if (e.size() < options.min_residuals) {
      r.outcome = MixtureFitOutcome::kTooFew;
      return r;
    }
    const double mean = std::accumulate(e.begin(), e.end(), 0.0) / static_cast<double>(e.size());
    double var = 0;
    for (double v : e) var += (v - mean) * (v - mean);
    if (std::sqrt(var / static_cast<double>(e.size())) <= options.min_spread) {
      r.outcome = MixtureFitOutcome::kNoSpread;
      return r;
    }

    const MixtureLikelihood likelihood(start, options.bounds);
    std::vector<double> lower, upper;
    likelihood.bounds(lower, upper);
    std::vector<double> x = likelihood.pack(start);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::clamp(x[i], lower[i], upper[i]);
    r.start_nll = start.meanNegativeLogLikelihood(e);
    // The prior's parameters (clamped like the start's) and its weight per residual.
    std::vector<double> x_prior;
    double lambda = 0;
    if (options.prior_strength > 0 && !options.prior.empty()) {
      ErrorMixture prior{options.prior};
      if (prior.components.size() != start.components.size() || !prior.validate().ok()) return r;  // kFailed
      x_prior = likelihood.pack(prior);
      for (std::size_t i = 0; i < x_prior.size(); ++i) x_prior[i] = std::clamp(x_prior[i], lower[i], upper[i]);
      lambda = options.prior_strength / static_cast<double>(e.size());
    }
    auto penalty = [&](const std::vector<double>& xv, std::vector<double>* grad) {
      double p = 0;
      for (std::size_t i = 0; i < x_prior.size(); ++i) {
        const double d = xv[i] - x_prior[i];
        p += 0.5 * lambda * d * d;
        if (grad) (*grad)[i] += lambda * d;
      }
      return p;
    };
    r.start_objective = r.start_nll + penalty(x, nullptr);

    // The best point evaluated: NLopt may stop with an exception (round-off)
    // after it has already found a better one.
    struct Context {
      const MixtureLikelihood* likelihood;
      const std::vector<double>* residuals;
      const std::function<double(const std::vector<double>&, std::vector<double>*)>* penalty;
      std::vector<double> best_x;
      double best = std::numeric_limits<double>::infinity();
      int evaluations = 0;
    };
    const std::function<double(const std::vector<double>&, std::vector<double>*)> penalty_fn = penalty;
    Context context{&likelihood, &e, &penalty_fn, x, std::numeric_limits<double>::infinity(), 0};
    nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(x.size()));
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    opt.set_maxeval(options.max_evaluations);
    opt.set_xtol_rel(options.relative_tolerance);
    opt.set_ftol_rel(1e-10);
    opt.set_min_objective(
        [](const std::vector<double>& xv, std::vector<double>& grad, void* data) -> double {
          auto* c = static_cast<Context*>(data);
          ++c->evaluations;
          std::vector<double> g;
          double f = c->likelihood->value(xv, *c->residuals, grad.empty() ? nullptr : &g);
          f += (*c->penalty)(xv, grad.empty() ? nullptr : &g);
          if (!grad.empty()) grad = g;
          if (finite(f) && f < c->best) {
            c->best = f;
            c->best_x = xv;
          }
          return f;
        },
        &context);
    double f = 0;
    try {
      opt.optimize(x, f);
    } catch (const nlopt::roundoff_limited&) {
      // keep the best point seen
    } catch (const nlopt::forced_stop&) {
    } catch (const std::exception&) {
      r.evaluations = context.evaluations;
      r.nll = r.start_nll;
      return r;  // kFailed
    }
    r.evaluations = context.evaluations;
    if (!finite(context.best)) {
      r.nll = r.start_nll;
      return r;
    }
    const ErrorMixture fitted = likelihood.unpack(context.best_x);
    const double nll = fitted.meanNegativeLogLikelihood(e);
    if (!finite(nll) || !fitted.validate().ok()) {
      r.nll = r.start_nll;
      r.objective = r.start_objective;
      return r;
    }
    const double objective = nll + penalty(context.best_x, nullptr);
    if (!(objective < r.start_objective - 1e-12)) {
      r.outcome = MixtureFitOutcome::kNotImproved;
      r.nll = r.start_nll;
      r.objective = r.start_objective;
      return r;
    }
    r.outcome = MixtureFitOutcome::kFitted;
    r.mixture = fitted;
    r.nll = nll;
    r.objective = objective;
    return r;
  } catch (...) {
    r.outcome = MixtureFitOutcome::kFailed;
    r.mixture = start;
    return r;
  }
}

}  // namespace fixlag
