// Runs after build_template.cmake (ctest fixture): loads the template's Fair
// kernel, built out of tree against the installed fixlag, by path and by
// name, and uses it in a fixed-lag smoother run. The default plug-ins come
// from the installed tree (FIXLAG_PLUGIN_PATH points there).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>

#include "fixlag/core/smoother.hpp"
#include "fixlag/plugins/plugin_loader.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

TEST(PluginTemplate, LoadsByPathAndMatchesTheFairClosedForm) {
  const std::string path = env("FIXLAG_TEMPLATE_PLUGIN");
  ASSERT_FALSE(path.empty()) << "FIXLAG_TEMPLATE_PLUGIN not set (run through ctest)";
  DefaultKernelRegistry d = makeDefaultKernelRegistry({path});
  ASSERT_TRUE(d.ok()) << d.errors.front();
  for (const auto& loaded : d.loaded) {  // the shipped ones from the install, not the build tree
    if (loaded.find("fixlag_kernel_fair") == std::string::npos) {
      EXPECT_EQ(loaded.rfind(env("FIXLAG_INSTALLED_PLUGINS"), 0), 0u) << loaded;
    }
  }
  const KernelDescriptor* fair = d.registry.find("fair");
  ASSERT_NE(fair, nullptr);
  EXPECT_EQ(fair->origin, path);
  EXPECT_TRUE(fair->flags.convex);
  const auto k = d.registry.create("fair:c=2")->kernel;
  for (double e : {-50.0, -1.0, 0.0, 0.3, 2.0, 9.0}) {
    const double a = std::abs(e) / 2;
    EXPECT_NEAR(k->rho(e), 4 * (a - std::log(1 + a)), 1e-12 * (1 + std::abs(e)));
    EXPECT_NEAR(k->weight(e), 1 / (1 + a), 1e-15);
  }
}

TEST(PluginTemplate, LoadsByNameFromThePluginPath) {
  KernelRegistry r = KernelRegistry::withBuiltins();
  const Result<LoadedPlugin> res = PluginLoader().load("fair", r);  // FIXLAG_PLUGIN_PATH includes the template build
  ASSERT_TRUE(res.ok()) << res.status().message();
  EXPECT_EQ(res->path, env("FIXLAG_TEMPLATE_PLUGIN"));
  EXPECT_EQ(res->kernel_name, "fair");
}

// x_k − x_{k−1} ~ N(v Δ, q).
class Motion final : public Factor {
 public:
  Motion(Key a, Key b, double step) : Factor({a, b}, NoiseModel::isotropic(1, 0.05)), step_(step) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    r[0] = x[1][0] - x[0][0] - step_;
    if (!J.empty()) {
      J[0](0, 0) = -1.0;
      J[1](0, 0) = 1.0;
    }
    return true;
  }

 private:
  double step_;
};

// Both smoothers: the incremental one (the real-time path) and the batch oracle.
class PluginTemplateSmoother : public ::testing::TestWithParam<bool> {};

TEST_P(PluginTemplateSmoother, DrivesAFixedLagSmoother) {
  DefaultKernelRegistry d = makeDefaultKernelRegistry({env("FIXLAG_TEMPLATE_PLUGIN")});
  ASSERT_TRUE(d.ok()) << d.errors.front();
  const RobustKernelPtr fair = d.registry.create("fair")->kernel;
  SmootherOptions options;
  options.lag = 3.0;
  options.iterations = 3;
  auto smoother = (GetParam() ? makeIncrementalSmoother(options) : makeBatchSmoother(options)).value();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.1);
  double worst = 0;
  for (int k = 0; k < 30; ++k) {
    const double truth = 0.2 * k;
    UpdateRequest req;
    const Key x = symbol('x', k);
    req.addVector(x, Eigen::VectorXd::Constant(1, k == 0 ? 0.0 : 0.2 * k), k);
    const bool outlier = k % 5 == 3;
    for (int m = 0; m < 3; ++m)
      req.addFactor(std::make_shared<test::ScalarMeasurement>(  // x_k ~ N(z_k, 0.1²) with the kernel under test
          x, truth + noise(rng) + (outlier && m == 0 ? 25.0 : 0.0), 0.1, fair));
    if (k > 0) req.addFactor(std::make_shared<Motion>(symbol('x', k - 1), x, 0.2));
    const UpdateResult res = smoother->update(req);
    ASSERT_TRUE(res.ok()) << k << ": " << res.message;
    worst = std::max(worst, std::abs((*smoother->estimate(x))[0] - truth));
  }
  // The 25 m outliers (250 σ) move the estimate by a fraction of a metre at most.
  EXPECT_LT(worst, 0.5);
  EXPECT_LE(smoother->numVariables(), 5u);  // the window is 3 s long
}

INSTANTIATE_TEST_SUITE_P(Smoothers, PluginTemplateSmoother, ::testing::Values(true, false),
                         [](const auto& info) { return info.param ? "incremental" : "batch"; });

}  // namespace
}  // namespace fixlag
