// Process-wide memory set-up for a real-time loop, done once at start-up
// before the first update (the usual practice on Linux: memory a real-time
// thread touches for the first time costs a page fault, several µs a page).
//
// While a smoother's window fills, every update takes new memory from the
// heap (factor and clique storage); first-touch page faults then dominate
// the worst updates of long windows. prepareRealTimeMemory() makes glibc's
// malloc serve every block from the main heap (no mmap per large block),
// never give freed memory back to the kernel, and touches `prefault_bytes`
// of heap once, so that later allocations up to that size reuse resident
// pages. With `lock` it also locks the process's memory (mlockall), so that
// nothing is paged out; that needs CAP_IPC_LOCK or a large enough
// RLIMIT_MEMLOCK.
//
// It changes malloc for the whole process and raises its resident memory by
// up to prefault_bytes: it is for programs, never called by the library.
#pragma once

#include <cstddef>

#include "fixlag/common/status.hpp"

namespace fixlag {

struct RealTimeMemoryOptions {
  std::size_t prefault_bytes = std::size_t(64) << 20;  ///< heap touched once up front
  bool lock = false;                                    ///< mlockall(MCL_CURRENT | MCL_FUTURE)
};

/// What was done; an error when malloc's settings or the lock were refused
/// (the settings that succeeded stay).
Status prepareRealTimeMemory(const RealTimeMemoryOptions& options = {});

}  // namespace fixlag
