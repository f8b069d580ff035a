// Built for an older kernel API than the loader's.
#include "raw_descriptor.hpp"

extern "C" FIXLAG_PLUGIN_EXPORT const fixlag_kernel_descriptor_v1* fixlag_kernel_plugin_v1(void) {
  static fixlag_kernel_descriptor_v1 d = [] {
    auto x = raw::l2("old-api");
    x.api_version = FIXLAG_KERNEL_API_VERSION - 1;
    return x;
  }();
  return &d;
}
