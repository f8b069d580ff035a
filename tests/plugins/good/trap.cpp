// Passes the conformance check but fails for 2.05 < |e| < 2.1, between the
// sampled residuals: a plug-in failing only inside a running smoother.
#include <cmath>

#include "fixlag/plugins/kernel_plugin.hpp"

namespace {
class TrapKernel final : public fixlag::plugin::KernelPlugin {
 public:
  static fixlag::plugin::PluginInfo info() {
    fixlag::plugin::PluginInfo i;
    i.description = "l2 that fails for 2.05 < |e| < 2.1 (test)";
    i.flags = FIXLAG_KERNEL_FLAG_SYMMETRIC | FIXLAG_KERNEL_FLAG_CONVEX;
    return i;
  }
  explicit TrapKernel(const fixlag::plugin::Parameters&) {}
  double rho(double e) const override { return trapped(e) ? std::nan("") : 0.5 * e * e; }
  double derivative(double e) const override { return trapped(e) ? std::nan("") : e; }
  double weight(double e) const override { return trapped(e) ? std::nan("") : 1.0; }

 private:
  static bool trapped(double e) { return std::abs(e) > 2.05 && std::abs(e) < 2.1; }
};
}  // namespace

FIXLAG_KERNEL_PLUGIN(TrapKernel, "trap")
