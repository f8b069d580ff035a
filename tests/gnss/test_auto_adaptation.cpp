// The `auto` kernel's online adaptation (auto_adaptation.hpp): active only
// for `auto`, refits to the residuals it is given, keeps the last good
// mixture (and kernel) when a window is degenerate, and the hand-set
// policies stay off for it.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "fixlag/core/smoother.hpp"
#include "fixlag/factors/prior_factor.hpp"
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
  // A Gaussian late component, the structure the samples are drawn from.
  AutoAdaptation a({}, *reg.create("auto:min=50:w=0.75,0.2,0.05:s=1,3,30:mu=0,-3,0"));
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

// One scalar x measured 6 times (z_i, σ_i), no kernel (weight 1): the fit
// reads (x̂ − z_i)/σ_i with `loo=0` and, with `loo`, what measurement i
// shows against the weighted mean of the other five, each computed here by
// that refit, not by the leverage formula.
TEST(AutoAdaptation, LeaveOneOutResidualsAreThoseOfTheRefitWithoutTheMeasurement) {
  const std::vector<double> z{1.0, -0.5, 2.5, 0.3, 7.0, -1.2}, sigma{1.0, 0.5, 2.0, 0.8, 3.0, 1.5};
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  for (const double loo : {0.0, 0.9}) {
    AutoAdaptation a({}, *reg.create("auto:every=1:min=2:loo=" + std::to_string(loo)));
    SmootherOptions options;
    options.lag = 100;
    auto smoother = makeIncrementalSmoother(options).value();
    UpdateRequest req;
    const Key x = symbol('x', 0);
    req.addVector(x, Eigen::VectorXd::Constant(1, 0.0), 0.0);
    std::vector<std::shared_ptr<const Factor>> factors;
    for (std::size_t i = 0; i < z.size(); ++i) {
      factors.push_back(std::make_shared<PriorFactor>(x, Eigen::VectorXd::Constant(1, z[i]),
                                                      NoiseModel::isotropic(1, sigma[i])));
      req.addFactor(factors.back());
    }
    const UpdateResult r = smoother->update(req);
    ASSERT_TRUE(r.ok()) << r.message;
    for (std::size_t i = 0; i < z.size(); ++i) a.addFactor(r.factor_ids[i], factors[i]);
    a.accept(*smoother);
    ASSERT_TRUE(a.lastEvent().due);
    const std::vector<double>& read = a.lastFitResiduals();
    ASSERT_EQ(read.size(), z.size());
    const double x_hat = (*smoother->estimate(x))[0];
    for (std::size_t i = 0; i < z.size(); ++i) {
      double num = 0, den = 0;
      for (std::size_t j = 0; j < z.size(); ++j)
        if (loo == 0 || j != i) {
          num += z[j] / (sigma[j] * sigma[j]);
          den += 1 / (sigma[j] * sigma[j]);
        }
      const double expected = (num / den - z[i]) / sigma[i];
      EXPECT_NEAR(read[i], expected, 1e-6) << "loo " << loo << ", measurement " << i << ", x " << x_hat;
    }
  }
}

TEST(AutoAdaptation, LeverageIsCappedAtLoo) {
  // Two measurements of x, one 100 times more precise: its leverage is
  // 100/101 > 0.5, so its residual is inflated by 1/(1 − 0.5) only.
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  AutoAdaptation a({}, *reg.create("auto:every=1:min=2:loo=0.5"));
  SmootherOptions options;
  options.lag = 100;
  auto smoother = makeIncrementalSmoother(options).value();
  UpdateRequest req;
  const Key x = symbol('x', 0);
  req.addVector(x, Eigen::VectorXd::Constant(1, 0.0), 0.0);
  const auto precise = std::make_shared<PriorFactor>(x, Eigen::VectorXd::Constant(1, 1.0), NoiseModel::isotropic(1, 0.1));
  const auto loose = std::make_shared<PriorFactor>(x, Eigen::VectorXd::Constant(1, 0.0), NoiseModel::isotropic(1, 1.0));
  req.addFactor(precise);
  req.addFactor(loose);
  const UpdateResult r = smoother->update(req);
  ASSERT_TRUE(r.ok());
  a.addFactor(r.factor_ids[0], precise);
  a.addFactor(r.factor_ids[1], loose);
  a.accept(*smoother);
  const double x_hat = 100.0 / 101.0;  // (1/0.01)/(1/0.01 + 1)
  ASSERT_EQ(a.lastFitResiduals().size(), 2u);
  EXPECT_NEAR(a.lastFitResiduals()[0], (x_hat - 1.0) / 0.1 / 0.5, 1e-6);
  EXPECT_NEAR(a.lastFitResiduals()[1], (1.0 - 0.0) / 1.0, 1e-6);  // leverage 1/101: against the other alone
}

// One scalar x measured 8 times (σ = 2) in the first epoch; later epochs
// add nothing but a prior that moves x̂ (the weighted mean, computed
// here). Every pseudorange's whitened residual moves by Δx̂/σ: the gate
// must see that change and attempt no fit until it falls below `settle`.
TEST(AutoAdaptation, NoFitUntilTheResidualsHaveSettled) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  AutoAdaptation a({}, *reg.create("auto:every=1:min=2:settle=0.5"));
  SmootherOptions options;
  options.lag = 100;
  auto smoother = makeIncrementalSmoother(options).value();
  const Key x = symbol('x', 0);
  const double sigma = 2.0;
  const std::vector<double> z{1.0, -2.0, 0.5, 3.0, -1.0, 2.0, 0.0, -0.5};
  UpdateRequest req;
  req.addVector(x, Eigen::VectorXd::Constant(1, 0.0), 0.0);
  for (double v : z) req.addFactor(std::make_shared<PriorFactor>(x, Eigen::VectorXd::Constant(1, v), NoiseModel::isotropic(1, sigma)));
  UpdateResult r = smoother->update(req);
  ASSERT_TRUE(r.ok()) << r.message;
  for (std::size_t i = 0; i < z.size(); ++i) a.addFactor(r.factor_ids[i]);
  a.accept(*smoother);
  // Nothing read twice yet: not settled.
  EXPECT_TRUE(a.lastEvent().unsettled);
  EXPECT_FALSE(a.lastEvent().due);
  EXPECT_TRUE(std::isnan(a.lastEvent().residual_change));

  // The mean of z with a prior of precision p at m: x̂ = (Σz/σ² + p·m)/(n/σ² + p).
  const double sum = 0.0 + 1.0 - 2.0 + 0.5 + 3.0 - 1.0 + 2.0 + 0.0 - 0.5, n = 8;
  double x_prev = sum / n;
  double prior_precision = 0, prior_num = 0;
  auto pull = [&](double target, double prior_sigma) {
    UpdateRequest q;
    q.addFactor(std::make_shared<PriorFactor>(x, Eigen::VectorXd::Constant(1, target), NoiseModel::isotropic(1, prior_sigma)));
    ASSERT_TRUE(smoother->update(q).ok());
    prior_precision += 1 / (prior_sigma * prior_sigma);
    prior_num += target / (prior_sigma * prior_sigma);
    a.accept(*smoother);
  };
  pull(20.0, 0.5);  // x̂ moves by several σ
  double x_now = (sum / (sigma * sigma) + prior_num) / (n / (sigma * sigma) + prior_precision);
  ASSERT_NEAR((*smoother->estimate(x))[0], x_now, 1e-6);
  EXPECT_NEAR(a.lastEvent().residual_change, std::abs(x_now - x_prev) / sigma, 1e-6);
  EXPECT_GT(a.lastEvent().residual_change, 0.5);
  EXPECT_TRUE(a.lastEvent().unsettled);
  EXPECT_FALSE(a.lastEvent().due);
  x_prev = x_now;
  pull(x_now, 100.0);  // a prior at the estimate moves it by nothing
  x_now = (sum / (sigma * sigma) + prior_num) / (n / (sigma * sigma) + prior_precision);
  EXPECT_NEAR(a.lastEvent().residual_change, std::abs(x_now - x_prev) / sigma, 1e-6);
  EXPECT_LT(a.lastEvent().residual_change, 0.5);
  EXPECT_FALSE(a.lastEvent().unsettled);
  EXPECT_TRUE(a.lastEvent().due);
  EXPECT_EQ(a.counts().unsettled, 2);
  EXPECT_EQ(a.counts().attempted, 1);
}

// Inliers narrower than `smin`: the fit stops the inlier σ at that bound;
// with the default bound it recovers their σ.
TEST(AutoAdaptation, InlierSigmaIsBoundedBelowBySmin) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> zn(0, 1);
  std::vector<double> e;
  for (int i = 0; i < 3000; ++i) e.push_back(u(rng) < 0.8 ? 0.5 * zn(rng) : -6 + 2 * zn(rng));
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  AutoAdaptation free_fit({}, *reg.create("auto:w=0.75,0.2,0.05:s=1,3,30:mu=0,-3,0"));
  ASSERT_EQ(free_fit.fit(e).outcome, MixtureFitOutcome::kFitted);
  EXPECT_NEAR(free_fit.mixture().components[0].sigma, 0.5, 0.04);
  AutoAdaptation bounded({}, *reg.create("auto:w=0.75,0.2,0.05:s=1,3,30:mu=0,-3,0:smin=0.8"));
  ASSERT_EQ(bounded.fit(e).outcome, MixtureFitOutcome::kFitted);
  EXPECT_NEAR(bounded.mixture().components[0].sigma, 0.8, 1e-9);
  EXPECT_FALSE(reg.create("auto:smin=0").ok());
  EXPECT_FALSE(reg.create("auto:settle=-1").ok());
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
