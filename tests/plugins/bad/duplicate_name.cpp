// Claims the name of a built-in kernel.
#include "raw_descriptor.hpp"

extern "C" FIXLAG_PLUGIN_EXPORT const fixlag_kernel_descriptor_v1* fixlag_kernel_plugin_v1(void) {
  static fixlag_kernel_descriptor_v1 d = raw::l2("huber");
  return &d;
}
