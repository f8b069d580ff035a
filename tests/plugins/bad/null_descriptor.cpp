// An entry point that returns nothing.
#include "fixlag/plugins/kernel_abi.h"

extern "C" FIXLAG_PLUGIN_EXPORT const fixlag_kernel_descriptor_v1* fixlag_kernel_plugin_v1(void) { return nullptr; }
