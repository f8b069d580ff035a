// Overflows to NaN for large residuals (through the convenience layer).
#include <cmath>

#include "fixlag/plugins/kernel_plugin.hpp"

namespace {
class NanKernel final : public fixlag::plugin::KernelPlugin {
 public:
  static fixlag::plugin::PluginInfo info() {
    fixlag::plugin::PluginInfo i;
    i.description = "l2 that returns NaN beyond 1e3 (test)";
    return i;
  }
  explicit NanKernel(const fixlag::plugin::Parameters&) {}
  double rho(double e) const override { return std::abs(e) > 1e3 ? std::nan("") : 0.5 * e * e; }
  double derivative(double e) const override { return e; }
  double weight(double) const override { return 1.0; }
};
}  // namespace

FIXLAG_KERNEL_PLUGIN(NanKernel, "nan-kernel")
