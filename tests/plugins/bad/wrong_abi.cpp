// Built for a future ABI (layout version 999).
#include "raw_descriptor.hpp"

extern "C" FIXLAG_PLUGIN_EXPORT const fixlag_kernel_descriptor_v1* fixlag_kernel_plugin_v1(void) {
  static fixlag_kernel_descriptor_v1 d = [] {
    auto x = raw::l2("wrong-abi");
    x.abi_version = 999;
    return x;
  }();
  return &d;
}
