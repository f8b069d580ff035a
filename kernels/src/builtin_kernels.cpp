// The kernels compiled into fixlag_kernels, registered through the same
// KernelRegistry::add() path (and conformance check) as plug-ins.
#include <cmath>

#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/m_estimators.hpp"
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

template <class K>
KernelFactory scalarFactory(const char* parameter) {
  return [parameter](const KernelParams& p) {
    return KernelCreation{std::make_shared<const K>(p.scalar(parameter)), {}};
  };
}

constexpr KernelFlags kConvex{false, true, true};
constexpr KernelFlags kRedescending{true, false, true};

void addOrThrow(KernelRegistry& r, KernelDescriptor d, KernelFactory f) {
  // A built-in failing its own conformance check is a bug in fixlag, not a user error.
  if (KernelStatus s = r.add(std::move(d), std::move(f)); !s) throw std::logic_error(s.message);
}

}  // namespace

KernelRegistry KernelRegistry::withBuiltins() {
  KernelRegistry r;
  addOrThrow(r, scalarKernel("l2", "quadratic cost e^2/2: no robustness (the Gaussian model)", "", 0, "", kConvex),
             [](const KernelParams&) { return KernelCreation{std::make_shared<const QuadraticKernel>(), {}}; });
  addOrThrow(r, scalarKernel("huber", "quadratic up to k, linear beyond: bounded influence, convex", "k", 1.345,
                             "threshold between the quadratic and the linear part (sigma units)", kConvex),
             scalarFactory<HuberKernel>("k"));
  addOrThrow(r, scalarKernel("cauchy", "(k^2/2) log(1 + e^2/k^2): heavy-tailed, redescending", "k", 2.3849,
                             "scale (sigma units)", kRedescending),
             scalarFactory<CauchyKernel>("k"));
  addOrThrow(r, scalarKernel("dcs", "dynamic covariance scaling: IRLS weight s^2, s = min(1, 2phi/(phi + e^2))",
                             "phi", 1.0, "squared residual up to which a factor keeps its full weight",
                             kRedescending),
             scalarFactory<DcsKernel>("phi"));
  addOrThrow(r, scalarKernel("tukey", "Tukey biweight: zero weight beyond c", "c", 4.6851,
                             "residual beyond which the weight is zero (sigma units)", kRedescending),
             scalarFactory<TukeyKernel>("c"));
  addOrThrow(r, scalarKernel("geman-mcclure", "(c^2/2) e^2/(c^2 + e^2): bounded cost, redescending", "c", 1.0,
                             "scale (sigma units)", kRedescending),
             scalarFactory<GemanMcClureKernel>("c"));
  addOrThrow(r, scalarKernel("welsch", "(c^2/2)(1 - exp(-e^2/c^2)): Gaussian-shaped weight, redescending", "c",
                             2.9846, "scale (sigma units)", kRedescending),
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
      {"early", {1.0}, "DCS phi for e >= 0: range shorter than predicted (squared sigma units)", false},
      {"late", {0.5}, "Cauchy scale for e < 0: range longer than predicted, as NLOS makes it (sigma units)", false},
      {"floor", {0.0}, "weight of a Huber(1) term that keeps every measurement's pull above zero (0: none)",
       false}};
  skew.flags = {false, false, false};
  addOrThrow(r, std::move(skew), [](const KernelParams& p) {
    const double early = p.scalar("early"), late = p.scalar("late"), floor = p.scalar("floor");
    if (!(early > 0) || !std::isfinite(early)) return KernelCreation{nullptr, "skew: early must be a positive finite number"};
    if (!(late > 0) || !std::isfinite(late)) return KernelCreation{nullptr, "skew: late must be a positive finite number"};
    if (!(floor >= 0) || !std::isfinite(floor)) return KernelCreation{nullptr, "skew: floor must be a finite number >= 0"};
    return KernelCreation{makeSkewKernel(early, late, floor), {}};
  });

  KernelDescriptor sw;
  sw.name = "switch";
  sw.description = "switchable constraints: one switch variable s per factor, residual clamp(s,0,1)*e, prior (gamma-s)/sigma";
  sw.parameters = {{"gamma", {1.0}, "prior mean and initial value of each switch variable", false},
                   {"sigma", {1.0}, "standard deviation of the switch prior (sigma_Xi)", false}};
  sw.family = KernelFamily::kSwitchable;
  sw.flags = {true, false, true};
  addOrThrow(r, std::move(sw), [](const KernelParams& p) {
    if (!(p.scalar("sigma") > 0) || !std::isfinite(p.scalar("sigma")))
      return KernelCreation{nullptr, "switch: sigma must be a positive finite number"};
    if (!std::isfinite(p.scalar("gamma"))) return KernelCreation{nullptr, "switch: gamma must be finite"};
    return KernelCreation{};
  });
  return r;
}

}  // namespace fixlag
