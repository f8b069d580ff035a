// The Fair kernel as a fixlag plug-in: ρ(e) = c² (|e|/c − log(1 + |e|/c)).
// Convex, quadratic near 0 and linear far out, with continuous derivatives
// of every order (unlike Huber).
#include <cmath>
#include <stdexcept>

#include "fixlag/plugins/kernel_plugin.hpp"

namespace {

class FairKernel final : public fixlag::plugin::KernelPlugin {
 public:
  // What `fixlag kernels` shows, and the parameters with their defaults.
  static fixlag::plugin::PluginInfo info() {
    fixlag::plugin::PluginInfo i;
    i.description = "Fair: c^2 (|e|/c - log(1 + |e|/c)), convex and smooth";
    i.parameters = {{"c", {1.3998}, "scale (sigma units)", false}};
    i.version = "1.0";
    i.licence = "MIT";
    i.flags = FIXLAG_KERNEL_FLAG_SYMMETRIC | FIXLAG_KERNEL_FLAG_CONVEX;
    return i;
  }

  // Parameters arrive with defaults filled in; throw std::invalid_argument to refuse a value.
  explicit FairKernel(const fixlag::plugin::Parameters& p) : c_(p.scalar("c")) {
    if (!(c_ > 0) || !std::isfinite(c_)) throw std::invalid_argument("fair: c must be a positive number");
  }

  double rho(double e) const override {
    const double x = std::abs(e) / c_;
    return c_ * c_ * (x - std::log1p(x));
  }
  double derivative(double e) const override { return e / (1.0 + std::abs(e) / c_); }
  double weight(double e) const override { return 1.0 / (1.0 + std::abs(e) / c_); }

 private:
  double c_;
};

}  // namespace

FIXLAG_KERNEL_PLUGIN(FairKernel, "fair")
