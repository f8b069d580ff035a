#include "fixlag/kernels/mixture_kernel.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace fixlag {
namespace {

// g(x) = −(log p)'(x) and its derivative, for the mode search.
double score(const ErrorMixture& m, double x) { return -m.logDensityDerivative(x); }

bool allGaussian(const ErrorMixture& m) {
  for (const auto& c : m.components)
    if (c.delay > 0 || c.dof > 0) return false;
  return true;
}

double curvature(const ErrorMixture& m, double x) {
  if (!allGaussian(m)) {  // by central differences of the score
    const double h = 1e-5;
    return (score(m, x + h) - score(m, x - h)) / (2 * h);
  }
  // −(log p)'' = Σγ_j/σ_j² − Var_γ[(x − μ_j)/σ_j²]
  std::vector<double> l(m.components.size());
  double best = -INFINITY;
  for (std::size_t j = 0; j < l.size(); ++j) {
    const auto& c = m.components[j];
    const double z = (x - c.mean) / c.sigma;
    l[j] = std::log(c.weight / c.sigma) - 0.5 * z * z;
    best = std::max(best, l[j]);
  }
  double total = 0;
  for (double& v : l) total += (v = std::exp(v - best));
  double info = 0, a1 = 0, a2 = 0;
  for (std::size_t j = 0; j < l.size(); ++j) {
    const auto& c = m.components[j];
    const double g = l[j] / total, a = (x - c.mean) / (c.sigma * c.sigma);
    info += g / (c.sigma * c.sigma);
    a1 += g * a;
    a2 += g * a * a;
  }
  return info - (a2 - a1 * a1);
}

// Zero of f on [lo, hi] where f(lo) and f(hi) differ in sign.
template <class F>
double bisect(F f, double lo, double hi) {
  const bool lo_negative = f(lo) < 0;
  for (int i = 0; i < 200 && hi - lo > 1e-14 * (1 + std::abs(lo)); ++i) {
    const double mid = 0.5 * (lo + hi);
    if ((f(mid) < 0) == lo_negative) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

MixtureKernel::MixtureKernel(ErrorMixture mixture) : mixture_(std::move(mixture)) {
  assert(mixture_.validate().ok());
  double smallest = INFINITY, lowest_mean = 0;
  for (const auto& c : mixture_.components) {
    smallest = std::min(smallest, c.sigma);
    lowest_mean = std::min(lowest_mean, c.mean - 5 * c.delay);
  }
  const double step = smallest / 16;
  // Every mean is ≤ 0, so g > 0 for x > 0: the mode next to 0 is the first
  // sign change of g going left from 0 (at 0 itself when g(0) = 0).
  double x = 0;
  if (score(mixture_, 0) > 0) {
    double prev = 0;
    for (x = -step; score(mixture_, x) > 0; x -= step) prev = x;
    x = bisect([&](double t) { return score(mixture_, t); }, x, prev);
  }
  mode_ = x;
  log_p_mode_ = mixture_.logDensity(mode_);
  const double k = curvature(mixture_, mode_);
  scale_ = k > 0 && std::isfinite(k) ? 1 / k : 1;

  // Left of the mode ρ may fall again only above the lowest mean (below all
  // means g < 0, so ρ rises). Scan for local maxima and their re-entries.
  const double end = lowest_mean - mode_ - 1;  // in e
  double level = 0, prev = 0;
  for (double e = -step; e > end - step; e -= step) {
    const double r = rawRho(e);
    if (r >= level) {
      level = r;
      prev = e;
      continue;
    }
    // ρ started falling between prev - step and e: the local maximum is
    // where the raw derivative (in e) changes sign.
    const double a = bisect([&](double t) { return score(mixture_, t + mode_); }, e, std::min(0.0, prev + step));
    const double top = std::max(level, rawRho(a));
    // Re-entry: where ρ climbs back to `top`, beyond e (it must, below the lowest mean).
    double b = e;
    while (rawRho(b) < top) b -= step;
    const double re = bisect([&](double t) { return rawRho(t) - top; }, b, b + step);
    plateaus_.push_back({std::min(re, a), std::max(re, a)});
    levels_.push_back(top);
    level = top;
    prev = re;
    e = re;
  }
}

double MixtureKernel::rawRho(double e) const { return scale_ * (log_p_mode_ - mixture_.logDensity(mode_ + e)); }

const std::pair<double, double>* MixtureKernel::plateauOf(double e, double* level) const {
  for (std::size_t i = 0; i < plateaus_.size(); ++i)
    if (e >= plateaus_[i].first && e <= plateaus_[i].second) {
      *level = levels_[i];
      return &plateaus_[i];
    }
  return nullptr;
}

double MixtureKernel::rho(double e) const {
  double level = 0;
  if (e < 0 && plateauOf(e, &level)) return level;
  return std::max(0.0, rawRho(e));
}

double MixtureKernel::derivative(double e) const {
  double level = 0;
  if (e < 0 && plateauOf(e, &level)) return 0;
  return scale_ * score(mixture_, mode_ + e);
}

double MixtureKernel::weight(double e) const {
  if (std::abs(e) < 1e-6) return 1.0;
  return std::max(0.0, derivative(e) / e);
}

ErrorMixture autoDefaultMixture() {
  ErrorMixture m;
  for (std::size_t j = 0; j < kAutoDefaultWeights.size(); ++j)
    m.components.push_back(
        {kAutoDefaultWeights[j], kAutoDefaultMeans[j], kAutoDefaultSigmas[j], kAutoDefaultDelays[j], kAutoDefaultDofs[j]});
  return m;
}

}  // namespace fixlag
