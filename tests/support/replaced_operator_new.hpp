// Replaces the global operator new and delete of a test binary, to count
// allocations and to make one of them fail. Include it in exactly one
// translation unit of the binary (a replacement is per program). Tests are
// single-threaded.
//
// - counting: while fixlag::test::g_counting is true, every allocation (the
//   nothrow forms included: an allocation is one whatever its form) adds one
//   to g_allocations.
// - failing: while g_countdown > 0 each throwing-form allocation counts it
//   down, and the one that reaches 0 throws std::bad_alloc. The nothrow
//   forms are asked by code that copes with a null (std::stable_sort's
//   buffer) and are never failed, so every failure injected is one the code
//   under test has to handle.
#pragma once

#include <cstdlib>
#include <new>

namespace fixlag::test {

inline bool g_counting = false;
inline long g_allocations = 0;
inline long g_countdown = 0;

inline void* countedAllocation(std::size_t n, bool may_fail) {
  if (g_counting) ++g_allocations;
  if (may_fail && g_countdown > 0 && --g_countdown == 0) throw std::bad_alloc();
  return std::malloc(n ? n : 1);
}

inline void* allocateOrThrow(std::size_t n) {
  if (void* p = countedAllocation(n, true)) return p;
  throw std::bad_alloc();
}

}  // namespace fixlag::test

void* operator new(std::size_t n) { return fixlag::test::allocateOrThrow(n); }
void* operator new[](std::size_t n) { return fixlag::test::allocateOrThrow(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return fixlag::test::countedAllocation(n, false); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return fixlag::test::countedAllocation(n, false);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
