// A hand-written ABI descriptor (no convenience layer) for the bad plug-ins:
// an l2 kernel whose fields a test library then breaks.
#pragma once

#include "fixlag/plugins/kernel_abi.h"

namespace raw {
inline int create(const fixlag_kernel_value_v1*, size_t, void** state, char*, size_t) {
  static int token = 0;
  *state = &token;
  return FIXLAG_KERNEL_OK;
}
inline void destroy(void*) {}
inline int rho(const void*, double e, double* out) {
  *out = 0.5 * e * e;
  return FIXLAG_KERNEL_OK;
}
inline int derivative(const void*, double e, double* out) {
  *out = e;
  return FIXLAG_KERNEL_OK;
}
inline int weight(const void*, double, double* out) {
  *out = 1.0;
  return FIXLAG_KERNEL_OK;
}
inline fixlag_kernel_descriptor_v1 l2(const char* name) {
  fixlag_kernel_descriptor_v1 d{};
  d.abi_version = FIXLAG_KERNEL_ABI_VERSION;
  d.api_version = FIXLAG_KERNEL_API_VERSION;
  d.name = name;
  d.version = "0";
  d.licence = "MIT";
  d.description = "test";
  d.family = FIXLAG_KERNEL_FAMILY_M_ESTIMATOR;
  d.flags = FIXLAG_KERNEL_FLAG_SYMMETRIC;
  d.create = &create;
  d.destroy = &destroy;
  d.rho = &rho;
  d.derivative = &derivative;
  d.weight = &weight;
  return d;
}
}  // namespace raw
