// Lets a C++ exception escape through the raw C table (what a careless
// plug-in written without the convenience layer does); the loader's
// trampolines must catch it at the boundary.
#include <stdexcept>

#include "raw_descriptor.hpp"

namespace {
int throwingRho(const void*, double e, double* out) {
  if (e > 10) throw std::runtime_error("throwing-kernel: residual too large");
  *out = 0.5 * e * e;
  return FIXLAG_KERNEL_OK;
}
}  // namespace

extern "C" FIXLAG_PLUGIN_EXPORT const fixlag_kernel_descriptor_v1* fixlag_kernel_plugin_v1(void) {
  static fixlag_kernel_descriptor_v1 d = [] {
    auto x = raw::l2("throwing-kernel");
    x.rho = &throwingRho;
    return x;
  }();
  return &d;
}
