// Ring (ring.hpp) is a FIFO: checked against std::deque over random pushes
// and pops that wrap around and grow it; once it has held its largest
// count, its capacity stays.
#include <gtest/gtest.h>

#include <deque>
#include <random>

#include "fixlag/gnss/ring.hpp"

namespace fixlag::gnss {
namespace {

TEST(Ring, BehavesAsADequeAndStopsGrowing) {
  Ring<int> ring;
  std::deque<int> reference;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> op(0, 2);
  int next = 0;
  std::size_t capacity_at_half = 0;
  for (int step = 0; step < 20000; ++step) {
    // Up to 100 values, then between 0 and 100 again: the second half needs no more room.
    if ((op(rng) > 0 && reference.size() < 100) || reference.empty()) {
      ring.push_back(next);
      reference.push_back(next++);
    } else {
      ring.pop_front();
      reference.pop_front();
    }
    ASSERT_EQ(ring.size(), reference.size());
    if (!reference.empty()) {
      ASSERT_EQ(ring.front(), reference.front());
    }
    for (std::size_t i = 0; i < reference.size(); i += 7) ASSERT_EQ(ring[i], reference[i]);
    if (step == 10000) capacity_at_half = ring.capacity();
  }
  EXPECT_GE(capacity_at_half, 100u);
  EXPECT_EQ(ring.capacity(), capacity_at_half);
}

}  // namespace
}  // namespace fixlag::gnss
