// fixlag run's default gnss::relinearization horizon (10 s): it changes nothing up
// to a 10 s lag and keeps a longer window's work per epoch near the 10 s one.
#include <gtest/gtest.h>

#include <cmath>

#include "run_test_util.hpp"

namespace fixlag::eval {
namespace {

RunResult runOdo(const std::string& kernel, double lag, std::optional<double> horizon = {}) {
  RunOptions o = test::berlinOptions("gnss-odo", kernel, 0);
  o.max_epochs.reset();
  o.lag = lag;
  if (horizon) o.relinearize_horizon = *horizon;
  RunResult r = run(o, test::registry());
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.epochs_solved, r.epochs_read);
  return r;
}

double meanCliquesReeliminated(const RunResult& r) {
  double sum = 0;
  for (const auto& e : r.epochs) sum += e.stats.cliques_reeliminated;
  return r.epochs.empty() ? 0 : sum / static_cast<double>(r.epochs.size());
}

TEST(RelinearizeHorizon, DefaultChangesNothingUpToTenSeconds) {
  const RunResult dflt = runOdo("skew", 10.0);
  const RunResult whole = runOdo("skew", 10.0, 0.0);
  ASSERT_EQ(dflt.epochs.size(), whole.epochs.size());
  for (std::size_t i = 0; i < dflt.epochs.size(); ++i) {
    ASSERT_EQ(dflt.epochs[i].filtered, whole.epochs[i].filtered) << "epoch " << i;
    ASSERT_EQ(dflt.epochs[i].stats.cliques_reeliminated, whole.epochs[i].stats.cliques_reeliminated);
  }
}

TEST(RelinearizeHorizon, DefaultKeepsALongWindowsWorkNearTheTenSecondOne) {
  // The odometry ties the headings of the whole window together, so with the
  // whole window relinearized every update re-eliminates most of it at 60 s
  // (measured 71 cliques an update against 18 at 10 s for l2).
  const double at10 = meanCliquesReeliminated(runOdo("l2", 10.0));
  const RunResult whole = runOdo("l2", 60.0, 0.0);
  const RunResult dflt = runOdo("l2", 60.0);
  EXPECT_GT(meanCliquesReeliminated(whole), 2.5 * at10);
  EXPECT_LT(meanCliquesReeliminated(dflt), 1.2 * at10);
  // ... and the filtered estimate hardly notices (measured 63.15 against 63.19 m).
  const double m_whole = whole.filtered_errors.spatial->median, m_dflt = dflt.filtered_errors.spatial->median;
  EXPECT_LT(std::abs(m_dflt - m_whole), 0.02 * m_whole);
}

}  // namespace
}  // namespace fixlag::eval
