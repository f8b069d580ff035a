// The tuner (eval/tune.hpp): finds the known optimum of synthetic objectives
// of the kernel's parameters, keeps to the bounds, gives back a spec the
// registry accepts, and refuses what it cannot tune.
#include <gtest/gtest.h>

#include <cmath>

#include "fixlag/eval/tune.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::eval {
namespace {

// The objective reads the parameters back from the spec through the
// registry, as a run would.
TuneEvaluator quadratic(const KernelRegistry& reg, std::function<double(const KernelParams&)> f, int* calls) {
  return [&reg, f, calls](const std::string& spec) -> Result<double> {
    ++*calls;
    Result<KernelInstance> k = reg.create(spec);
    if (!k.ok()) return k.status();
    return f(k->params);
  };
}

TEST(Tune, FindsTheOptimumOfOneParameter) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  TuneOptions o;
  o.kernel = "huber";
  o.max_evaluations = 60;
  int calls = 0;
  auto r = tuneKernel(o, reg, quadratic(reg, [](const KernelParams& p) { return std::pow(p.scalar("k") - 2.7, 2) + 1; }, &calls));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->dimensions.size(), 1u);
  EXPECT_NEAR(r->best[0], 2.7, 0.01);
  EXPECT_NEAR(r->best_value, 1.0, 1e-4);
  EXPECT_NEAR(r->start_value, std::pow(1.345 - 2.7, 2) + 1, 1e-9);
  EXPECT_LE(r->evaluations, 60);
  EXPECT_EQ(calls, r->evaluations);
  auto back = reg.create(r->best_spec);
  ASSERT_TRUE(back.ok()) << r->best_spec;
  EXPECT_NEAR(back->params.scalar("k"), 2.7, 0.01);
}

TEST(Tune, FindsACoupledOptimumOfTwoParametersAndKeepsToBounds) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  TuneOptions o;
  o.kernel = "skew";
  o.params = {"early", "late"};
  o.max_evaluations = 200;
  int calls = 0;
  // Minimum at early = 2.2, late = 0.3 (inside the default bounds [0.2, 5] and [0.1, 2.5]).
  auto f = [](const KernelParams& p) {
    const double a = p.scalar("early") - 2.2, b = p.scalar("late") - 0.3;
    return a * a + 4 * b * b + a * b + 0.5;
  };
  auto r = tuneKernel(o, reg, quadratic(reg, f, &calls));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->dimensions.size(), 2u);  // floor = 0 stays fixed
  EXPECT_NEAR(r->best[0], 2.2, 0.02);
  EXPECT_NEAR(r->best[1], 0.3, 0.01);
  // An optimum outside the bounds ends on the bound.
  o.bounds["late"] = {0.5, 1.0};
  auto bounded = tuneKernel(o, reg, quadratic(reg, f, &calls));
  ASSERT_TRUE(bounded.ok());
  EXPECT_NEAR(bounded->best[1], 0.5, 1e-3);
  EXPECT_GE(bounded->best[1], 0.5);
}

TEST(Tune, ListParametersWholeNumbersAndWeights) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  TuneOptions o;
  o.kernel = "auto";
  o.params = {"s", "every"};
  o.max_evaluations = 300;
  auto dims = tuneDimensions(o, reg);
  ASSERT_TRUE(dims.ok()) << dims.status().message();
  ASSERT_EQ(dims->size(), 4u);  // s[0], s[1], s[2], every
  EXPECT_EQ((*dims)[1].label(), "s[1]");
  EXPECT_TRUE((*dims)[3].whole);
  EXPECT_FALSE((*dims)[0].whole);
  int calls = 0;
  auto r = tuneKernel(o, reg, quadratic(reg, [](const KernelParams& p) {
    const auto& s = p.list("s");
    return std::pow(std::log(s[0] / 0.6), 2) + std::pow(std::log(s[1] / 5.0), 2) + std::pow(std::log(s[2] / 60.0), 2) +
           0.01 * std::pow(p.scalar("every") - 17, 2);
  }, &calls));
  ASSERT_TRUE(r.ok()) << r.status().message();
  auto k = reg.create(r->best_spec);
  ASSERT_TRUE(k.ok()) << r->best_spec;
  EXPECT_NEAR(k->params.list("s")[0], 0.6, 0.02);
  EXPECT_NEAR(k->params.list("s")[1], 5.0, 0.15);
  EXPECT_NEAR(k->params.list("s")[2], 60.0, 2.0);
  EXPECT_EQ(k->params.scalar("every"), 17);
  // Weights tuned as a list come back summing to 1.
  const std::string spec = tuneSpec(*reg.create("auto"), {{"w", 0, 0.5, 0.1, 1, false, false, true}}, {0.5});
  auto w = reg.create(spec);
  ASSERT_TRUE(w.ok()) << spec;
  double total = 0;
  for (double v : w->params.list("w")) total += v;
  EXPECT_NEAR(total, 1.0, 1e-4);
}

TEST(Tune, RefusesUnknownKernelsParametersAndBounds) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  int calls = 0;
  auto never = quadratic(reg, [](const KernelParams&) { return 0.0; }, &calls);
  TuneOptions o;
  o.kernel = "nope";
  EXPECT_FALSE(tuneKernel(o, reg, never).ok());
  o.kernel = "huber";
  o.params = {"q"};
  auto r = tuneKernel(o, reg, never);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("has no parameter 'q'"), std::string::npos) << r.status().message();
  o.kernel = "l2";
  o.params = {};
  EXPECT_FALSE(tuneKernel(o, reg, never).ok());  // nothing to tune
  o.kernel = "huber";
  o.bounds["c"] = {1, 2};
  EXPECT_FALSE(tuneKernel(o, reg, never).ok());
  EXPECT_EQ(calls, 0);
  EXPECT_FALSE(parseTuneObjective("3d-median").ok());
  EXPECT_TRUE(parseTuneObjective("nll").ok());
}

}  // namespace
}  // namespace fixlag::eval
