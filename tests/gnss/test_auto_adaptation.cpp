// The `auto` kernel's online adaptation (auto_adaptation.hpp): active only
// for `auto`, refits to the residuals it is given, keeps the last good
// mixture (and kernel) when a window is degenerate, and the hand-set
// policies stay off for it.
#include <gtest/gtest.h>

#include <random>

#include "fixlag/gnss/auto_adaptation.hpp"
#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/mixture_kernel.hpp"

namespace fixlag::gnss {
namespace {

std::vector<double> samples(std::size_t n, unsigned seed) {
  // 80 % N(0, 0.6²), 20 % late N(-5, 2²): narrower inliers than the default start.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> z(0, 1);
  std::vector<double> e;
  for (std::size_t i = 0; i < n; ++i) e.push_back(u(rng) < 0.8 ? 0.6 * z(rng) : -5 + 2 * z(rng));
  return e;
}

TEST(AutoAdaptation, ActiveOnlyForTheAutoKernel) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  EXPECT_FALSE(AutoAdaptation({}, *reg.create("cauchy")).active());
  EXPECT_FALSE(AutoAdaptation({}, *reg.create("skew")).active());
  AutoAdaptation a({}, *reg.create("auto"));
  ASSERT_TRUE(a.active());
  EXPECT_NE(a.kernel(), nullptr);
}

TEST(AutoAdaptation, RefitsAndKeepsTheLastGoodMixtureOnDegenerateWindows) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  AutoAdaptation a({}, *reg.create("auto:min=50"));
  const RobustKernelPtr before = a.kernel();
  AutoFitEvent ev = a.fit(samples(2000, 3));
  ASSERT_EQ(ev.outcome, MixtureFitOutcome::kFitted);
  EXPECT_NE(a.kernel(), before);
  EXPECT_NEAR(a.mixture().components[0].sigma, 0.6, 0.05);
  EXPECT_NEAR(a.mixture().components[0].weight, 0.8, 0.05);
  const auto* mk = dynamic_cast<const MixtureKernel*>(a.kernel().get());
  ASSERT_NE(mk, nullptr);
  EXPECT_NEAR(mk->mixture().components[0].sigma, a.mixture().components[0].sigma, 0);
  const RobustKernelPtr good = a.kernel();
  const ErrorMixture good_mixture = a.mixture();
  // Too few (below the kernel's min = 50), all equal: nothing changes.
  ev = a.fit(samples(49, 4));
  EXPECT_EQ(ev.outcome, MixtureFitOutcome::kTooFew);
  EXPECT_EQ(a.kernel(), good);
  ev = a.fit(std::vector<double>(200, -1.5));
  EXPECT_EQ(ev.outcome, MixtureFitOutcome::kNoSpread);
  EXPECT_EQ(a.kernel(), good);
  EXPECT_EQ(a.mixture().components[1].mean, good_mixture.components[1].mean);
  EXPECT_EQ(a.counts().attempted, 3);
  EXPECT_EQ(a.counts().fitted, 1);
  EXPECT_EQ(a.counts().too_few, 1);
  EXPECT_EQ(a.counts().no_spread, 1);
}

TEST(AutoAdaptation, OptionsAreChecked) {
  AutoAdaptationOptions o;
  EXPECT_TRUE(o.validate().ok());
  o.window_epochs = -1;
  EXPECT_FALSE(o.validate().ok());
  o = {};
  o.fit.bounds.min_inlier_sigma = 0;
  EXPECT_FALSE(o.validate().ok());
}

}  // namespace
}  // namespace fixlag::gnss
