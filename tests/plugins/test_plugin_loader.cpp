// The plug-in loader: the shipped plug-ins (maxmix, adaptive) against closed
// forms, a good third-party plug-in, and every kind of bad plug-in, each with
// a clear error that names it and leaves the registry as it was.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>

#include "fixlag/core/smoother.hpp"
#include "fixlag/plugins/plugin_loader.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

const std::string kTestPlugins = FIXLAG_TEST_PLUGIN_DIR;
std::string testPlugin(const std::string& name) { return kTestPlugins + "/" + name + ".so"; }

KernelRegistry defaultRegistry() {
  DefaultKernelRegistry d = makeDefaultKernelRegistry();
  EXPECT_TRUE(d.ok()) << (d.errors.empty() ? "" : d.errors.front());
  return std::move(d.registry);
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(DefaultRegistry, LoadsTheShippedPlugins) {
  DefaultKernelRegistry d = makeDefaultKernelRegistry();
  ASSERT_TRUE(d.ok()) << d.errors.front();
  EXPECT_EQ(d.loaded.size(), 2u);
  for (const char* name : {"maxmix", "adaptive"}) {
    const KernelDescriptor* k = d.registry.find(name);
    ASSERT_NE(k, nullptr) << name;
    EXPECT_NE(k->origin, "built-in");
    EXPECT_TRUE(contains(k->origin, std::string("fixlag_kernel_") + name + ".so")) << k->origin;
    EXPECT_FALSE(k->description.empty());
  }
  EXPECT_EQ(d.registry.find("maxmix")->family, KernelFamily::kMixture);
  EXPECT_TRUE(d.registry.find("huber"));  // the built-ins are there too
}

TEST(DefaultRegistry, SaysClearlyWhenADefaultPluginIsMissing) {
  DefaultKernelRegistry d = makeDefaultKernelRegistry({}, PluginLoader({"/nonexistent/dir"}));
  ASSERT_EQ(d.errors.size(), 2u);
  EXPECT_TRUE(contains(d.errors[0], "default kernel plug-in 'adaptive' not found")) << d.errors[0];
  EXPECT_TRUE(contains(d.errors[0], "/nonexistent/dir")) << d.errors[0];
  EXPECT_TRUE(contains(d.errors[0], "FIXLAG_PLUGIN_PATH")) << d.errors[0];
  EXPECT_FALSE(d.registry.contains("maxmix"));
  EXPECT_TRUE(d.registry.contains("huber"));
}

TEST(DefaultRegistry, SearchPathStartsWithTheEnvironment) {
  ::setenv("FIXLAG_PLUGIN_PATH", "/a/b:/c", 1);
  const auto path = PluginLoader::defaultSearchPath();
  ::unsetenv("FIXLAG_PLUGIN_PATH");
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path[0], "/a/b");
  EXPECT_EQ(path[1], "/c");
  EXPECT_EQ(path.back(), PluginLoader::buildDirectory());
  EXPECT_TRUE(contains(PluginLoader::installDirectory(), "fixlag/plugins"));
}

// −log max_j w_j N(e; 0, σ_j²) written out, then shifted by its value at 0.
double maxmixClosedForm(double e, const std::vector<double>& w, const std::vector<double>& s) {
  auto nll = [&](double x) {
    double best = 0;
    for (std::size_t j = 0; j < w.size(); ++j)
      best = std::max(best, w[j] * std::exp(-x * x / (2 * s[j] * s[j])) / (s[j] * std::sqrt(2 * M_PI)));
    return -std::log(best);
  };
  return nll(e) - nll(0);
}

TEST(MaxMixturePlugin, MatchesTheMixtureNegativeLogLikelihood) {
  const KernelRegistry r = defaultRegistry();
  for (const char* spec : {"maxmix", "maxmix:w=0.9,0.1:s=1,10", "maxmix:w=0.5,0.3,0.2:s=1,4,30"}) {
    SCOPED_TRACE(spec);
    const KernelInstance k = r.create(spec).value();
    const auto& w = k.params.list("w");
    const auto& s = k.params.list("s");
    for (double e : {0.0, 0.3, 1.0, 2.0, 2.2, 2.5, 3.0, 7.0, 25.0, 100.0, 1e4}) {
      for (double sign : {1.0, -1.0}) {
        const double x = sign * e;
        const double expected = maxmixClosedForm(x, w, s);
        if (std::abs(x) < 40) {
          EXPECT_NEAR(k.kernel->rho(x), expected, 1e-9 * (1 + expected)) << x;
        }
        // The IRLS weight is 1/σ² of the component selected at x.
        std::size_t best = 0;
        for (std::size_t j = 1; j < w.size(); ++j)
          if (x * x / (2 * s[j] * s[j]) - std::log(w[j] / s[j]) <
              x * x / (2 * s[best] * s[best]) - std::log(w[best] / s[best]))
            best = j;
        EXPECT_DOUBLE_EQ(k.kernel->weight(x), 1 / (s[best] * s[best])) << x;
        EXPECT_DOUBLE_EQ(k.kernel->derivative(x), x / (s[best] * s[best])) << x;
      }
    }
  }
  // Default: the inlier component is chosen at 0, so the weight starts at 1.
  EXPECT_EQ(r.create("maxmix")->kernel->weight(0), 1.0);
  EXPECT_EQ(r.create("maxmix")->kernel->rho(0), 0.0);
}

TEST(MaxMixturePlugin, RejectsInconsistentComponents) {
  const KernelRegistry r = defaultRegistry();
  EXPECT_TRUE(contains(r.create("maxmix:w=0.9,0.1:s=1").status().message(), "same number of values")) <<
      r.create("maxmix:w=0.9,0.1:s=1").status().message();
  EXPECT_TRUE(contains(r.create("maxmix:w=0.9,-0.1").status().message(), "weights must be positive"));
  EXPECT_TRUE(contains(r.create("maxmix:q=1").status().message(), "maxmix takes w (default 0.9,0.1), s (default 1,10)"));
}

TEST(AdaptivePlugin, MatchesBarronsLossAndItsSpecialCases) {
  const KernelRegistry r = defaultRegistry();
  // Independent forms: the general expression by pow, and the named limits.
  auto general = [](double e, double a, double c) {
    const double x = e / c, b = std::abs(a - 2);
    return c * c * b / a * (std::pow(x * x / b + 1, a / 2) - 1);
  };
  for (double alpha : {1.0, 0.5, -2.0, 4.0, 1.5}) {
    for (double c : {1.0, 2.5}) {
      const auto k = r.create("adaptive:alpha=" + std::to_string(alpha) + ":c=" + std::to_string(c))->kernel;
      for (double e : {-20.0, -3.0, -0.5, 0.0, 0.1, 1.0, 2.0, 7.0, 50.0}) {
        EXPECT_NEAR(k->rho(e), general(e, alpha, c), 1e-9 * (1 + std::abs(general(e, alpha, c))))
            << alpha << " " << c << " " << e;
        const double h = 1e-6;
        const double fd = (general(e + h, alpha, c) - general(e - h, alpha, c)) / (2 * h);
        EXPECT_NEAR(k->derivative(e), fd, 1e-5 * (1 + std::abs(fd)));
      }
    }
  }
  const auto l2 = r.create("adaptive:alpha=2")->kernel;
  const auto cauchy = r.create("adaptive:alpha=0:c=2")->kernel;
  const auto welsch = r.create("adaptive:alpha=-inf:c=2")->kernel;
  const auto pseudo_huber = r.create("adaptive")->kernel;
  for (double e : {0.0, 0.5, 3.0, 40.0}) {
    EXPECT_DOUBLE_EQ(l2->rho(e), e * e / 2);
    EXPECT_NEAR(cauchy->rho(e), 4 * std::log(e * e / 8 + 1), 1e-12 * (1 + e * e));
    EXPECT_NEAR(welsch->rho(e), 4 * (1 - std::exp(-e * e / 8)), 1e-12);
    EXPECT_NEAR(pseudo_huber->rho(e), std::sqrt(1 + e * e) - 1, 1e-12 * (1 + e));
    EXPECT_NEAR(welsch->weight(e), std::exp(-e * e / 8), 1e-15);
  }
  EXPECT_TRUE(r.find("adaptive")->flags.convex);
  EXPECT_TRUE(contains(r.create("adaptive:c=0").status().message(), "c must be a positive"));
}

TEST(PluginLoader, LoadsAThirdPartyPluginByPathAndByName) {
  KernelRegistry r = KernelRegistry::withBuiltins();
  const Result<LoadedPlugin> byPath = PluginLoader().load(testPlugin("logistic"), r);
  ASSERT_TRUE(byPath.ok()) << byPath.status().message();
  EXPECT_EQ(byPath->kernel_name, "logistic");
  EXPECT_EQ(byPath->path, testPlugin("logistic"));
  const KernelDescriptor* d = r.find("logistic");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->version, "2.1");
  EXPECT_EQ(d->licence, "BSD-3-Clause");
  EXPECT_EQ(d->parameters.at(0).default_value, std::vector<double>{1.205});
  const auto k = r.create("logistic:c=2")->kernel;
  for (double e : {-30.0, -1.0, 0.0, 0.5, 4.0, 300.0}) {
    EXPECT_NEAR(k->rho(e), 4 * std::log(std::cosh(e / 2)), 1e-9 * (1 + std::abs(e)));
    EXPECT_NEAR(k->derivative(e), 2 * std::tanh(e / 2), 1e-12);
  }
  EXPECT_EQ(r.create("logistic:c=-1").status().message(), "logistic (plug-in " + testPlugin("logistic") +
                                                    "): logistic: c must be positive");

  KernelRegistry r2 = KernelRegistry::withBuiltins();
  const Result<LoadedPlugin> byName = PluginLoader({kTestPlugins}).load("logistic", r2);
  ASSERT_TRUE(byName.ok()) << byName.status().message();
  EXPECT_EQ(byName->path, testPlugin("logistic"));
}

struct BadCase {
  const char* file;
  const char* expected;
  StatusCode code = StatusCode::kInvalidArgument;
};

class BadPlugin : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadPlugin, IsRefusedWithAClearErrorAndTheRegistryIsUnchanged) {
  KernelRegistry r = defaultRegistry();
  const auto before = r.names();
  const std::string path = testPlugin(GetParam().file);
  const Result<LoadedPlugin> res = PluginLoader().load(path, r);
  ASSERT_FALSE(res.ok());
  const std::string& error = res.status().message();
  EXPECT_EQ(error.rfind("kernel plug-in '" + path + "': ", 0), 0u) << error;  // names the plug-in first
  EXPECT_TRUE(contains(error, GetParam().expected)) << error;
  EXPECT_EQ(res.status().code(), GetParam().code) << error;
  EXPECT_EQ(r.names(), before);
  EXPECT_TRUE(r.create("maxmix").ok());  // still usable
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadPlugin,
    ::testing::Values(BadCase{"missing", "no such file", StatusCode::kNotFound},
                      BadCase{"not_a_library", "cannot be loaded", StatusCode::kIoError},
                      BadCase{"no_entry", "no entry point 'fixlag_kernel_plugin_v1'"},
                      BadCase{"null_descriptor", "returned no descriptor"},
                      BadCase{"wrong_abi", "ABI version 999, but this fixlag loads ABI version 1"},
                      BadCase{"old_api", "older than this fixlag's 1"},
                      BadCase{"duplicate_name", "a kernel named 'huber' is already registered (from built-in)"},
                      BadCase{"nan_kernel", "refused by the conformance check: rho(1258.93) = nan is not finite"},
                      BadCase{"throwing_kernel", "rho threw an exception across the C boundary"},
                      BadCase{"failing_create", "failing-create: out of licences"}),
    [](const auto& info) { return std::string(info.param.file); });

TEST(PluginLoader, LoadingTheSamePluginTwiceIsADuplicate) {
  KernelRegistry r = defaultRegistry();
  const Result<LoadedPlugin> again = PluginLoader().load("maxmix", r);
  ASSERT_FALSE(again.ok());
  EXPECT_TRUE(contains(again.status().message(), "already registered")) << again.status().message();
  EXPECT_TRUE(r.create("maxmix").ok());
}

TEST(PluginLoader, UnknownNameSaysWhereItLooked) {
  KernelRegistry r;
  const Result<LoadedPlugin> res = PluginLoader({"/x", "/y"}).load("nosuch", r);
  ASSERT_FALSE(res.ok());
  EXPECT_EQ(res.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(res.status().message(), "kernel plug-in 'nosuch' not found (searched /x:/y; set FIXLAG_PLUGIN_PATH or pass the "
                       "library's path)");
}

// A prior x ~ N(z, 1) with the kernel under test, on a 1-D variable per update.
FactorPtr prior(Key key, double z, RobustKernelPtr kernel) {
  return std::make_shared<test::ScalarMeasurement>(key, z, 1.0, std::move(kernel));
}

TEST(PluginLoader, AKernelFailingInsideASmootherIsReportedAndTheSmootherGoesOn) {
  KernelRegistry r = defaultRegistry();
  ASSERT_TRUE(PluginLoader().load(testPlugin("trap"), r).ok());
  const RobustKernelPtr trap = r.create("trap")->kernel;
  auto smoother = makeBatchSmoother().value();
  const Key x = symbol('x', 0);

  UpdateRequest first;
  first.addVector(x, Eigen::VectorXd::Zero(1), 0.0);
  first.addFactor(prior(x, 0.0, trap));
  const UpdateResult started = smoother->update(first);
  ASSERT_TRUE(started.ok()) << started.message;

  // Whitened residual 2.07 at the estimate: the plug-in fails; the update is refused.
  UpdateRequest bad;
  bad.addFactor(prior(x, 2.07, trap));
  const UpdateResult refused = smoother->update(bad);
  EXPECT_FALSE(refused.ok());
  EXPECT_EQ(refused.status, UpdateStatus::kNonFinite) << refused.message;

  // A loading failure meanwhile does not disturb the smoother or the registry.
  EXPECT_FALSE(PluginLoader().load(testPlugin("wrong_abi"), r).ok());

  UpdateRequest good;
  good.addFactor(prior(x, 1.0, r.create("cauchy")->kernel));
  const UpdateResult ok = smoother->update(good);
  ASSERT_TRUE(ok.ok()) << ok.message;
  const double estimate = (*smoother->estimate(x))[0];
  EXPECT_GT(estimate, 0.0);
  EXPECT_LT(estimate, 1.0);
}

}  // namespace
}  // namespace fixlag
