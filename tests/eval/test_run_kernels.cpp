// A short run on the Berlin drive with every kernel of the default registry,
// on both problems and both solvers: every epoch solved with finite estimates
// that stay near the ground truth, and the incremental and batch solvers agree.
#include <algorithm>
#include <cmath>

#include "run_test_util.hpp"

namespace fixlag::eval {
namespace {

void expectSane(const RunResult& r, long epochs, const std::string& what) {
  ASSERT_TRUE(r.ok) << what << ": " << r.error;
  EXPECT_EQ(r.epochs_read, epochs) << what;
  EXPECT_EQ(r.epochs_failed, 0) << what;
  ASSERT_EQ(static_cast<long>(r.epochs.size()), epochs) << what;
  for (const auto& e : r.epochs) {
    ASSERT_TRUE(e.solved) << what << " t=" << e.time << ": " << e.failure;
    ASSERT_TRUE(e.filtered.allFinite() && e.smoothed.allFinite()) << what << " t=" << e.time;
    ASSERT_TRUE(std::isfinite(e.clock_filtered_m)) << what;
    EXPECT_GT(e.n_used, 0) << what;
    // Independent fact: the car is within a few hundred metres of the
    // NovAtel reference (the worst Berlin SPP errors are ~200 m).
    if (e.truth) {
      EXPECT_LT((e.filtered - *e.truth).norm(), 500.0) << what << " t=" << e.time;
      EXPECT_LT((e.smoothed - *e.truth).norm(), 500.0) << what << " t=" << e.time;
    }
  }
  ASSERT_TRUE(r.filtered_errors.spatial.has_value()) << what;
  EXPECT_GT(r.filtered_errors.spatial->count, static_cast<std::size_t>(epochs / 2)) << what;
  for (const auto& m : r.measurements) {
    EXPECT_TRUE(std::isfinite(m.whitened_residual)) << what;
    // The `auto` kernel's weight is 1 at its mode, not a maximum: above 1 on
    // the early side, where the density falls off with the narrower noise
    // part alone while the delay widens the peak at the mode (up to 2.5 seen
    // on this drive under gnss-odo with the delayed late component).
    const double most = r.kernel == "auto" ? 4.0 : 1.0 + 1e-12;
    EXPECT_TRUE(m.weight >= 0.0 && m.weight <= most) << what << " weight " << m.weight;
  }
}

TEST(RunKernels, EveryKernelBothProblemsIncremental) {
  const auto& reg = test::registry();
  ASSERT_GE(reg.size(), 8u);
  for (const std::string problem : {"gnss-cv", "gnss-odo"})
    for (const auto& kernel : reg.names()) {
      const RunResult r = run(test::berlinOptions(problem, kernel, 200), reg);
      expectSane(r, 200, problem + "/" + kernel);
      EXPECT_EQ(r.kernel, kernel);
      EXPECT_EQ(r.problem, problem);
    }
}

TEST(RunKernels, EveryKernelBothProblemsBatch) {
  const auto& reg = test::registry();
  for (const std::string problem : {"gnss-cv", "gnss-odo"})
    for (const auto& kernel : reg.names()) {
      RunOptions o = test::berlinOptions(problem, kernel, 60);
      o.solver = "batch";
      o.lag = 3.0;
      expectSane(run(o, reg), 60, problem + "/" + kernel + "/batch");
    }
}

TEST(RunKernels, IncrementalAndBatchAgree) {
  for (const std::string problem : {"gnss-cv", "gnss-odo"}) {
    RunOptions o = test::berlinOptions(problem, "l2", 120);
    o.lag = 5.0;
    const RunResult inc = run(o, test::registry());
    o.solver = "batch";
    const RunResult bat = run(o, test::registry());
    ASSERT_TRUE(inc.ok && bat.ok);
    ASSERT_EQ(inc.epochs.size(), bat.epochs.size());
    double worst = 0;
    for (std::size_t i = 0; i < inc.epochs.size(); ++i)
      worst = std::max(worst, (inc.epochs[i].filtered - bat.epochs[i].filtered).norm());
    // gnss-cv is linear up to 1e-6 m: one Gauss-Newton step per update
    // follows the batch solution to well under a decimetre. gnss-odo is
    // non-linear in the heading, which starts at 0 ± π: the incremental
    // solver (one step per update, heading relinearized beyond 0.01 rad)
    // trails the batch solver's converged iterations by up to ~1 m while the
    // heading settles.
    EXPECT_LT(worst, problem == "gnss-cv" ? 0.1 : 2.0) << problem;
  }
}

TEST(RunKernels, SppBaselineSolvesEachEpochAlone) {
  const RunResult r = run(test::berlinOptions("spp", "l2", 100), test::registry());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.epochs_solved + r.epochs_failed, 100);
  EXPECT_GT(r.epochs_solved, 90);
  // The fix is Cauchy-weighted whatever --kernel names; the summary says so.
  EXPECT_EQ(r.kernel, "cauchy");
  const RunResult skew = run(test::berlinOptions("spp", "skew", 100), test::registry());
  ASSERT_EQ(skew.epochs.size(), r.epochs.size());
  for (std::size_t k = 0; k < r.epochs.size(); ++k) EXPECT_EQ(skew.epochs[k].filtered, r.epochs[k].filtered);
}

TEST(RunKernels, AutoPicksOdometryProblemForBerlin) {
  RunOptions o;
  o.data_path = test::berlinInput();
  EXPECT_EQ(resolveProblem(o), "gnss-odo");
  ASSERT_TRUE(defaultTruthPath(o.data_path).has_value());
  EXPECT_EQ(*defaultTruthPath(o.data_path), test::berlinTruth());
}

// RunOptions::iterations unset: gnss-cv updates iterate up to
// defaultIterations("gnss-cv") times (the same run as asking for that many),
// gnss-odo updates once; an explicit count is what the smoother gets.
TEST(RunKernels, UnsetIterationsTakeTheProblemsDefault) {
  const long n = 150;
  const auto maxIterations = [](const RunResult& r) {
    int most = 0;
    for (const auto& e : r.epochs) most = std::max(most, e.stats.iterations);
    return most;
  };
  RunOptions cv = test::berlinOptions("gnss-cv", "cauchy", n);
  ASSERT_FALSE(cv.iterations.has_value());
  const RunResult unset = run(cv, test::registry());
  ASSERT_TRUE(unset.ok) << unset.error;
  EXPECT_EQ(defaultIterations("gnss-cv"), 5);
  EXPECT_GT(maxIterations(unset), 1);
  EXPECT_LE(maxIterations(unset), 5);
  cv.iterations = 5;
  const RunResult five = run(cv, test::registry());
  ASSERT_TRUE(five.ok) << five.error;
  ASSERT_EQ(unset.epochs.size(), five.epochs.size());
  for (std::size_t i = 0; i < five.epochs.size(); ++i)
    EXPECT_EQ(unset.epochs[i].filtered, five.epochs[i].filtered) << "epoch " << i;
  cv.iterations = 1;
  const RunResult one = run(cv, test::registry());
  ASSERT_TRUE(one.ok) << one.error;
  EXPECT_EQ(maxIterations(one), 1);

  const RunResult odo = run(test::berlinOptions("gnss-odo", "cauchy", n), test::registry());
  ASSERT_TRUE(odo.ok) << odo.error;
  EXPECT_EQ(defaultIterations("gnss-odo"), 1);
  EXPECT_EQ(maxIterations(odo), 1);
}

TEST(RunKernels, BadOptionsAreReportedNotThrown) {
  RunOptions o = test::berlinOptions("gnss-cv", "no-such-kernel", 10);
  RunResult r = run(o, test::registry());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("no-such-kernel"), std::string::npos);
  o.kernel = "l2";
  o.data_path = "/nonexistent/file.txt";
  r = run(o, test::registry());
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.error.empty());
}

}  // namespace
}  // namespace fixlag::eval
