// Counts the C allocator's calls in a test binary: while
// fixlag::test::g_counting is true, every malloc, calloc, realloc and
// aligned allocation adds one to g_allocations. Eigen's dense matrices
// allocate with malloc, not operator new (which glibc's libstdc++ builds on
// malloc, so it is counted too): a count of operator new alone does not see
// a matrix resized in a smoother update. Include it in exactly one
// translation unit of the binary; tests are single-threaded.
//
// The replacement forwards to glibc's __libc_* entry points. Under
// AddressSanitizer, which replaces malloc itself, nothing is replaced and
// kCountingMalloc is false: a test then skips.
#pragma once

#include <cstddef>

namespace fixlag::test {

inline bool g_counting = false;
inline long g_allocations = 0;

#if defined(__SANITIZE_ADDRESS__) || !defined(__GLIBC__)
inline constexpr bool kCountingMalloc = false;
#else
inline constexpr bool kCountingMalloc = true;
#endif

}  // namespace fixlag::test

#if defined(__SANITIZE_ADDRESS__) || !defined(__GLIBC__)
#else
extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

inline void countAllocation() {
  if (fixlag::test::g_counting) ++fixlag::test::g_allocations;
}
void* malloc(std::size_t n) {
  countAllocation();
  return __libc_malloc(n);
}
void free(void* p) { __libc_free(p); }
void* calloc(std::size_t n, std::size_t size) {
  countAllocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  countAllocation();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  countAllocation();
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  countAllocation();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  countAllocation();
  void* p = __libc_memalign(alignment, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif
