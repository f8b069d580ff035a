// create() reports an error status with a message.
#include <cstring>

#include "raw_descriptor.hpp"

namespace {
int failingCreate(const fixlag_kernel_value_v1*, size_t, void**, char* error, size_t size) {
  std::strncpy(error, "failing-create: out of licences", size - 1);
  return FIXLAG_KERNEL_BAD_PARAMETER;
}
}  // namespace

extern "C" FIXLAG_PLUGIN_EXPORT const fixlag_kernel_descriptor_v1* fixlag_kernel_plugin_v1(void) {
  static fixlag_kernel_descriptor_v1 d = [] {
    auto x = raw::l2("failing-create");
    x.create = &failingCreate;
    return x;
  }();
  return &d;
}
