// StreamingQuantiles against sorting every value (io::computeErrorStats and
// io::quantileSorted): exact while the values fit its exact buffer, within
// the histogram's relative resolution after; count, mean, RMS, min and max
// exact throughout; no allocation after the first value (this binary counts
// them with a replaced operator new).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "../support/replaced_operator_new.hpp"
#include "fixlag/eval/streaming_quantiles.hpp"
#include "fixlag/io/summary_writer.hpp"

namespace fixlag::eval {
namespace {

std::vector<double> lognormalSamples(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::lognormal_distribution<double> d(0.5, 1.2);  // errors of a few m with a long tail
  std::vector<double> v(n);
  for (double& x : v) x = d(rng);
  return v;
}

TEST(StreamingQuantiles, ExactWhileTheValuesFit) {
  const std::vector<double> v = lognormalSamples(1000, 1);
  StreamingQuantilesOptions o;
  o.exact_capacity = 1000;  // exactly full: the histogram is not needed yet
  StreamingQuantiles s(o);
  for (double x : v) s.add(x);
  s.add(std::nan(""));  // ignored, as computeErrorStats ignores it
  const auto ref = io::computeErrorStats(v);
  ASSERT_TRUE(ref);
  EXPECT_FALSE(s.approximate());
  EXPECT_EQ(s.count(), ref->count);
  EXPECT_EQ(s.quantile(0.5), ref->median);
  EXPECT_EQ(s.quantile(0.95), ref->p95);
  EXPECT_EQ(s.max(), ref->max);
  EXPECT_NEAR(s.mean(), ref->mean, 1e-12 * ref->mean);
  EXPECT_NEAR(s.rms(), ref->rmse, 1e-12 * ref->rmse);
}

TEST(StreamingQuantiles, WithinTheResolutionPastTheExactBuffer) {
  std::vector<double> v = lognormalSamples(200000, 2);
  v.push_back(0.0);     // below `smallest`
  v.push_back(3e9);     // above `largest`
  StreamingQuantilesOptions o;
  o.exact_capacity = 512;
  o.relative_resolution = 1e-3;
  StreamingQuantiles s(o);
  for (double x : v) s.add(x);
  EXPECT_TRUE(s.approximate());
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  for (double q : {0.0, 0.01, 0.25, 0.5, 0.9, 0.95, 0.99, 0.999, 1.0}) {
    const double exact = io::quantileSorted(sorted, q);
    EXPECT_NEAR(s.quantile(q), exact, 0.5e-3 * exact + 1e-12) << "q=" << q;
  }
  const auto ref = io::computeErrorStats(v);
  EXPECT_EQ(s.count(), ref->count);
  EXPECT_EQ(s.max(), ref->max);
  EXPECT_EQ(s.min(), 0.0);
  EXPECT_NEAR(s.mean(), ref->mean, 1e-9 * ref->mean);
  EXPECT_NEAR(s.rms(), ref->rmse, 1e-9 * ref->rmse);
}

TEST(StreamingQuantiles, NoAllocationAfterTheFirstValue) {
  const std::vector<double> v = lognormalSamples(100000, 3);
  StreamingQuantiles s;  // defaults: exact buffer 4096, then the histogram
  s.add(v[0]);
  test::g_allocations = 0;
  test::g_counting = true;
  for (std::size_t i = 1; i < v.size(); ++i) s.add(v[i]);
  test::g_counting = false;
  EXPECT_EQ(test::g_allocations, 0);
  EXPECT_TRUE(s.approximate());
  // The counter counts: a vector allocates.
  test::g_counting = true;
  std::vector<double> probe(10);
  test::g_counting = false;
  EXPECT_GT(test::g_allocations, 0);
}

TEST(StreamingQuantiles, EmptyAndInvalidOptions) {
  StreamingQuantiles s;
  EXPECT_TRUE(s.empty());
  EXPECT_TRUE(std::isnan(s.quantile(0.5)));
  EXPECT_TRUE(std::isnan(s.mean()));
  StreamingQuantilesOptions bad;
  bad.relative_resolution = 0;
  EXPECT_FALSE(bad.validate().ok());
  bad = {};
  bad.smallest = 10, bad.largest = 1;
  EXPECT_FALSE(bad.validate().ok());
  EXPECT_TRUE(StreamingQuantilesOptions{}.validate().ok());
}

}  // namespace
}  // namespace fixlag::eval
