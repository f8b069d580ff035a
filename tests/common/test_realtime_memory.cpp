// prepareRealTimeMemory: after it, allocating and touching memory within the
// prefaulted size takes no new pages from the kernel (counted by the
// process's minor page faults), where without it the same allocation faults
// once a page.
#include <sys/resource.h>

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

#include "fixlag/common/realtime_memory.hpp"

namespace fixlag {
namespace {

[[maybe_unused]] long minorFaults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

// Faults taken while allocating `bytes`, writing every page and freeing it.
[[maybe_unused]] long faultsToTouch(std::size_t bytes) {
  const long before = minorFaults();
  auto* p = static_cast<volatile char*>(std::malloc(bytes));
  EXPECT_NE(p, nullptr);
  for (std::size_t i = 0; i < bytes; i += 4096) p[i] = 1;
  std::free(const_cast<char*>(p));
  return minorFaults() - before;
}

TEST(RealTimeMemory, PrefaultedHeapServesLaterAllocationsWithoutPageFaults) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the sanitizer's allocator ignores mallopt";
#else
  constexpr std::size_t kBlock = std::size_t(8) << 20;  // 2048 pages
  // Without the set-up a large block is a fresh mapping: one fault a page.
  const long cold = faultsToTouch(kBlock);
  EXPECT_GT(cold, 1000) << "a fresh 8 MB block should fault about once a page";
  RealTimeMemoryOptions o;
  o.prefault_bytes = std::size_t(32) << 20;
  ASSERT_TRUE(prepareRealTimeMemory(o).ok());
  // Twice: the heap keeps the pages after a free too (no trimming).
  for (int round = 0; round < 2; ++round) {
    const long warm = faultsToTouch(kBlock);
    EXPECT_LT(warm, 20) << "round " << round << ": the prefaulted heap should serve 8 MB without new pages";
  }
#endif
}

TEST(RealTimeMemory, AnImpossiblePrefaultIsAClearError) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the sanitizer's allocator reports an impossible malloc as a fatal error";
#else
  RealTimeMemoryOptions o;
  o.prefault_bytes = std::size_t(1) << 62;
  const Status s = prepareRealTimeMemory(o);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("ask for less"), std::string::npos) << s.message();
#endif
}

}  // namespace
}  // namespace fixlag
