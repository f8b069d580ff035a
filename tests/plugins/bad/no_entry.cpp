// A shared library that is not a kernel plug-in: no entry point.
#include "fixlag/plugins/kernel_abi.h"

extern "C" FIXLAG_PLUGIN_EXPORT int fixlag_not_a_plugin(void) { return 42; }
