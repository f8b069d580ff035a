// A well-behaved test plug-in with a parameter: ρ(e) = c² log cosh(e/c).
#include <cmath>
#include <stdexcept>

#include "fixlag/plugins/kernel_plugin.hpp"

namespace {
class LogisticKernel final : public fixlag::plugin::KernelPlugin {
 public:
  static fixlag::plugin::PluginInfo info() {
    fixlag::plugin::PluginInfo i;
    i.description = "logistic: c^2 log cosh(e/c)";
    i.parameters = {{"c", {1.205}, "scale (sigma units)", false}};
    i.flags = FIXLAG_KERNEL_FLAG_SYMMETRIC | FIXLAG_KERNEL_FLAG_CONVEX;
    i.version = "2.1";
    i.licence = "BSD-3-Clause";
    return i;
  }
  explicit LogisticKernel(const fixlag::plugin::Parameters& p) : c_(p.scalar("c")) {
    if (!(c_ > 0)) throw std::invalid_argument("logistic: c must be positive");
  }
  // log cosh(x) = |x| + log1p(exp(−2|x|)) − log 2, which does not overflow.
  double rho(double e) const override {
    const double x = std::abs(e / c_);
    return c_ * c_ * (x + std::log1p(std::exp(-2 * x)) - std::log(2.0));
  }
  double derivative(double e) const override { return c_ * std::tanh(e / c_); }
  double weight(double e) const override {
    const double x = e / c_;
    return std::abs(x) < 1e-8 ? 1.0 : std::tanh(x) / x;
  }

 private:
  double c_;
};
}  // namespace

FIXLAG_KERNEL_PLUGIN(LogisticKernel, "logistic")
