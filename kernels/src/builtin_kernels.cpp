// The kernels compiled into fixlag_kernels, registered through the same
// KernelRegistry::add() path (and conformance check) as plug-ins.
#include <cassert>
#include <cmath>

#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/m_estimators.hpp"
#include "fixlag/kernels/mixture_kernel.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"

namespace fixlag {
namespace {

KernelDescriptor scalarKernel(std::string name, std::string description, std::string parameter,
                              double default_value, std::string meaning, KernelFlags flags) {
  KernelDescriptor d;
  d.name = std::move(name);
  d.description = std::move(description);
  if (!parameter.empty()) d.parameters.push_back({std::move(parameter), {default_value}, std::move(meaning), false});
  d.flags = flags;
  return d;
}

// The check a factory makes before it calls a constructor with a precondition.
bool positiveFinite(double v) { return v > 0 && std::isfinite(v); }

template <class K>
KernelFactory scalarFactory(std::string parameter) {
  return [parameter](const KernelParams& p) -> Result<RobustKernelPtr> {
    const double value = p.scalar(parameter);
    if (!positiveFinite(value)) return Status::invalidArgument(parameter + " must be a positive finite number");
    return RobustKernelPtr(std::make_shared<const K>(value));
  };
}

constexpr KernelFlags kConvex{false, true, true};
constexpr KernelFlags kRedescending{true, false, true};

}  // namespace

Result<ErrorMixture> autoKernelMixture(const KernelParams& p) {
  const std::vector<double>& w = p.list("w");
  const std::vector<double>& s = p.list("s");
  const std::vector<double>& mu = p.list("mu");
  if (w.size() != s.size() || w.size() != mu.size())
    return Status::invalidArgument("w, s and mu need one value per component (got " + std::to_string(w.size()) +
                                   ", " + std::to_string(s.size()) + " and " + std::to_string(mu.size()) + ")");
  // tau left at its default with another number of components (w given,
  // tau not): no delayed component.
  const std::vector<double>& tau = p.list("tau");
  const bool no_delays = tau.size() != w.size() && ((tau.size() == 1 && tau[0] == 0) || tau == kAutoDefaultDelays);
  if (!no_delays && tau.size() != w.size())
    return Status::invalidArgument("tau needs one value per component (got " + std::to_string(tau.size()) + " for " +
                                   std::to_string(w.size()) + "), or 0 alone: no delayed component");
  // nu likewise: left at its default or 0 alone, every component is Gaussian.
  const std::vector<double>& nu = p.list("nu");
  const bool no_students = nu.size() != w.size() && ((nu.size() == 1 && nu[0] == 0) || nu == kAutoDefaultDofs);
  if (!no_students && nu.size() != w.size())
    return Status::invalidArgument("nu needs one value per component (got " + std::to_string(nu.size()) + " for " +
                                   std::to_string(w.size()) + "), or 0 alone: no Student-t component");
  ErrorMixture m;
  double total = 0;
  for (double v : w) total += v;
  for (std::size_t j = 0; j < w.size(); ++j)
    m.components.push_back({w[j], mu[j], s[j], no_delays ? 0.0 : tau[j], no_students ? 0.0 : nu[j]});
  // Weights as written to 4 digits need not sum to 1 exactly: normalize small slips.
  if (total > 0 && std::isfinite(total) && std::abs(total - 1) < 1e-3)
    for (auto& c : m.components) c.weight /= total;
  if (Status st = m.validate(); !st.ok()) return st;
  return m;
}

KernelRegistry KernelRegistry::withBuiltins() {
  KernelRegistry r;
  [[maybe_unused]] const Status added = r.addBuiltins();
  assert(added.ok() && "a built-in kernel failed its own checks");
  return r;
}

Status KernelRegistry::addBuiltins() {
  Status first;
  // A built-in that add() refuses is a bug of fixlag's, not a user error.
  auto add = [&](KernelDescriptor d, KernelFactory f) {
    if (Status s = this->add(std::move(d), std::move(f)); !s && first.ok())
      first = Status::internal("built-in " + s.message());
  };
  add(scalarKernel("l2", "quadratic cost e^2/2: no robustness (the Gaussian model)", "", 0, "", kConvex),
      [](const KernelParams&) -> Result<RobustKernelPtr> { return RobustKernelPtr(std::make_shared<const QuadraticKernel>()); });
  add(scalarKernel("huber", "quadratic up to k, linear beyond: bounded influence, convex", "k", kHuberDefaultK,
                   "threshold between the quadratic and the linear part (sigma units)", kConvex),
      scalarFactory<HuberKernel>("k"));
  add(scalarKernel("cauchy", "(k^2/2) log(1 + e^2/k^2): heavy-tailed, redescending", "k", kCauchyDefaultK,
                   "scale (sigma units)", kRedescending),
      scalarFactory<CauchyKernel>("k"));
  add(scalarKernel("dcs", "dynamic covariance scaling: IRLS weight s^2, s = min(1, 2phi/(phi + e^2))", "phi",
                   kDcsDefaultPhi, "squared residual up to which a factor keeps its full weight", kRedescending),
      scalarFactory<DcsKernel>("phi"));
  add(scalarKernel("tukey", "Tukey biweight: zero weight beyond c", "c", kTukeyDefaultC,
                   "residual beyond which the weight is zero (sigma units)", kRedescending),
      scalarFactory<TukeyKernel>("c"));
  add(scalarKernel("geman-mcclure", "(c^2/2) e^2/(c^2 + e^2): bounded cost, redescending", "c",
                   kGemanMcClureDefaultC, "scale (sigma units)", kRedescending),
      scalarFactory<GemanMcClureKernel>("c"));
  add(scalarKernel("welsch", "(c^2/2)(1 - exp(-e^2/c^2)): Gaussian-shaped weight, redescending", "c",
                   kWelschDefaultC, "scale (sigma units)", kRedescending),
      scalarFactory<WelschKernel>("c"));

  // Skewed: NLOS only ever delays a pseudorange, so late ranges (e < 0) are
  // discounted sooner (Cauchy, small scale) than early ones (DCS, which
  // still drops gross symmetric faults); an optional convex floor keeps some
  // pull on every measurement (floored_kernel.hpp).
  KernelDescriptor skew;
  skew.name = "skew";
  skew.description =
      "skewed for NLOS: DCS(early) for ranges shorter than predicted, Cauchy(late) for longer ones";
  skew.parameters = {
      {"early", {kSkewDefaultEarly}, "DCS phi for e >= 0: range shorter than predicted (squared sigma units)", false},
      {"late", {kSkewDefaultLate}, "Cauchy scale for e < 0: range longer than predicted, as NLOS makes it (sigma units)", false},
      {"floor", {kSkewDefaultFloor}, "weight of a Huber(1) term that keeps every measurement's pull above zero (0: none)",
       false}};
  skew.flags = {false, false, false};
  add(std::move(skew), [](const KernelParams& p) -> Result<RobustKernelPtr> {
    const double early = p.scalar("early"), late = p.scalar("late"), floor = p.scalar("floor");
    if (!positiveFinite(early)) return Status::invalidArgument("early must be a positive finite number");
    if (!positiveFinite(late)) return Status::invalidArgument("late must be a positive finite number");
    if (!(floor >= 0) || !std::isfinite(floor)) return Status::invalidArgument("floor must be a finite number >= 0");
    return makeSkewKernel(early, late, floor);
  });

  // The error mixture's kernel; the GNSS problems refit the mixture online
  // (gnss/auto_adaptation.hpp), these values are where it starts.
  KernelDescriptor au;
  au.name = "auto";
  au.description =
      "error mixture fitted online by maximum likelihood: inlier N(0,s0), late NLOS N(mu1,s1) minus an exponential "
      "delay of mean tau1, gross N(0,s2) (a Student-t of nu2 degrees of freedom with nu)";
  au.parameters = {
      {"w", kAutoDefaultWeights, "component weights, inlier first (they must sum to 1)", true},
      {"s", kAutoDefaultSigmas, "component standard deviations (sigma units), one per weight", true},
      {"mu", kAutoDefaultMeans, "component means (sigma units): inlier 0, outliers <= 0 (< 0: fitted, late)", true},
      {"tau", kAutoDefaultDelays,
       "per component: 0 Gaussian; > 0 a late component with an exponential delay of this mean (sigma units); "
       "0 alone, or left out with another number of components: none",
       true},
      {"nu", kAutoDefaultDofs,
       "per component: 0 Gaussian (or delayed); > 0 an outlier Student-t of this many degrees of freedom, scale s "
       "(its kernel weight falls like 1/e^2); 0 alone, or left out with another number of components: none",
       true},
      {"every", {kAutoDefaultEvery}, "accepted epochs between two fits to the window's residuals (0: never refit)", false},
      {"min", {kAutoDefaultMinResiduals}, "residuals a fit needs (fewer: keep the last parameters)", false},
      {"loo", {kAutoDefaultMaxLeverage},
       "the fit reads leave-one-out residuals e/(1-h), h the factor's leverage capped at this (0: plain residuals)",
       false},
      {"settle", {kAutoDefaultSettle},
       "a fit is due only when the window's residuals have settled: the median change of a range's whitened residual "
       "since the last fit due is at most this (sigma units; 0: always)",
       false},
      {"smin", {kAutoDefaultMinInlierSigma}, "lower bound of the fitted inlier sigma (sigma units)", false},
      {"prior", {kAutoDefaultPrior},
       "MAP fit: a prior at the start mixture (w, s, mu, tau) that weighs as much as this many residuals (0: ML)",
       false},
      {"wmax", {kAutoDefaultMaxWeightRatio},
       "each outlier component's weight is at most this times the inlier's (0: 1000)", false},
      {"fade", {kAutoDefaultPriorFade},
       "the prior's weight at the k-th fit is prior / k^fade (0: constant; 1: it fades as fits accumulate)", false}};
  au.family = KernelFamily::kMixture;
  au.flags = {false, false, false};
  add(std::move(au), [](const KernelParams& p) -> Result<RobustKernelPtr> {
    Result<ErrorMixture> m = autoKernelMixture(p);
    if (!m.ok()) return m.status();
    const double every = p.scalar("every"), min = p.scalar("min");
    if (!(every >= 0) || !std::isfinite(every) || every != std::floor(every))
      return Status::invalidArgument("every must be a whole number >= 0");
    if (!(min >= 2) || !std::isfinite(min) || min != std::floor(min))
      return Status::invalidArgument("min must be a whole number >= 2");
    const double loo = p.scalar("loo");
    if (!(loo >= 0 && loo <= 0.99)) return Status::invalidArgument("loo must be in [0, 0.99]");
    const double settle = p.scalar("settle"), smin = p.scalar("smin");
    if (!(settle >= 0) || !std::isfinite(settle)) return Status::invalidArgument("settle must be a finite number >= 0");
    const double prior = p.scalar("prior");
    if (!(prior >= 0) || !std::isfinite(prior)) return Status::invalidArgument("prior must be a finite number >= 0");
    const double wmax = p.scalar("wmax");
    if (!(wmax == 0 || (wmax >= 0.01 && wmax <= 1000))) return Status::invalidArgument("wmax must be 0 or in [0.01, 1000]");
    const double fade = p.scalar("fade");
    if (!(fade >= 0 && fade <= 4)) return Status::invalidArgument("fade must be in [0, 4]");
    if (!(smin > 0 && smin <= 5)) return Status::invalidArgument("smin must be in (0, 5] (the inlier sigma's upper bound is 5)");
    return RobustKernelPtr(std::make_shared<const MixtureKernel>(std::move(*m)));
  });

  KernelDescriptor sw;
  sw.name = "switch";
  sw.description = "switchable constraints: one switch variable s per factor, residual clamp(s,0,1)*e, prior (gamma-s)/sigma";
  sw.parameters = {{"gamma", {1.0}, "prior mean and initial value of each switch variable", false},
                   {"sigma", {1.0}, "standard deviation of the switch prior (sigma_Xi)", false}};
  sw.family = KernelFamily::kSwitchable;
  sw.flags = {true, false, true};
  add(std::move(sw), [](const KernelParams& p) -> Result<RobustKernelPtr> {
    if (!positiveFinite(p.scalar("sigma"))) return Status::invalidArgument("sigma must be a positive finite number");
    if (!std::isfinite(p.scalar("gamma"))) return Status::invalidArgument("gamma must be finite");
    return RobustKernelPtr();  // no kernel: the switch variable is the robustness
  });
  return first;
}

}  // namespace fixlag
