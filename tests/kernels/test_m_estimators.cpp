// Each M-estimator against its closed form (written out here independently of
// the implementation), finite differences, and its declared shape.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/m_estimators.hpp"

namespace fixlag {
namespace {

struct ClosedForm {
  const char* spec;
  std::function<double(double)> rho;
  std::function<double(double)> weight;
};

std::vector<double> residuals() {
  std::vector<double> out;
  for (double e : {0.0, 1e-4, 0.1, 0.5, 0.99, 1.0, 1.2, 1.345, 2.0, 2.5, 3.7, 4.6, 5.0, 10.0, 37.0, 1e3}) {
    out.push_back(e);
    out.push_back(-e);
  }
  return out;
}

std::vector<ClosedForm> closedForms() {
  const double hk = 1.345, ck = 2.3849, phi = 1.0, tc = 4.6851, gc = 1.0, wc = 2.9846;
  return {
      {"l2", [](double e) { return e * e / 2; }, [](double) { return 1.0; }},
      {"huber", [=](double e) { return std::abs(e) <= hk ? e * e / 2 : hk * (std::abs(e) - hk / 2); },
       [=](double e) { return std::abs(e) <= hk ? 1.0 : hk / std::abs(e); }},
      {"huber:k=2.5", [](double e) { return std::abs(e) <= 2.5 ? e * e / 2 : 2.5 * (std::abs(e) - 1.25); },
       [](double e) { return std::abs(e) <= 2.5 ? 1.0 : 2.5 / std::abs(e); }},
      {"cauchy", [=](double e) { return ck * ck / 2 * std::log(1 + e * e / (ck * ck)); },
       [=](double e) { return 1 / (1 + e * e / (ck * ck)); }},
      {"dcs",
       [=](double e) {
         // ρ = ∫ t s(t)² dt, integrated by hand: e²/2 up to √Φ, then 3Φ/2 − 2Φ²/(Φ + e²).
         return e * e <= phi ? e * e / 2 : 1.5 * phi - 2 * phi * phi / (phi + e * e);
       },
       [=](double e) {
         const double s = std::min(1.0, 2 * phi / (phi + e * e));
         return s * s;
       }},
      {"tukey",
       [=](double e) {
         if (std::abs(e) > tc) return tc * tc / 6;
         const double u = 1 - (e / tc) * (e / tc);
         return tc * tc / 6 * (1 - u * u * u);
       },
       [=](double e) {
         if (std::abs(e) > tc) return 0.0;
         const double u = 1 - (e / tc) * (e / tc);
         return u * u;
       }},
      {"geman-mcclure", [=](double e) { return gc * gc / 2 * e * e / (gc * gc + e * e); },
       [=](double e) { return std::pow(gc * gc / (gc * gc + e * e), 2); }},
      {"welsch", [=](double e) { return wc * wc / 2 * (1 - std::exp(-(e / wc) * (e / wc))); },
       [=](double e) { return std::exp(-(e / wc) * (e / wc)); }},
  };
}

TEST(MEstimators, MatchClosedFormsAndFiniteDifferences) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  for (const auto& form : closedForms()) {
    SCOPED_TRACE(form.spec);
    const Result<KernelInstance> created = registry.create(form.spec);
    ASSERT_TRUE(created.ok()) << created.status().message();
    const KernelInstance& k = *created;
    ASSERT_TRUE(k.kernel);
    for (double e : residuals()) {
      SCOPED_TRACE(e);
      EXPECT_NEAR(k.kernel->rho(e), form.rho(e), 1e-12 * (1 + form.rho(e)));
      EXPECT_NEAR(k.kernel->weight(e), form.weight(e), 1e-12);
      EXPECT_NEAR(k.kernel->derivative(e), e * form.weight(e), 1e-12 * (1 + std::abs(e)));
      // Central differences of the closed-form ρ (smooth enough away from the kinks).
      const double h = 1e-6;
      const double fd = (form.rho(e + h) - form.rho(e - h)) / (2 * h);
      EXPECT_NEAR(k.kernel->derivative(e), fd, 1e-5 * (1 + std::abs(fd)));
    }
    EXPECT_EQ(k.kernel->rho(0), 0.0);
    EXPECT_EQ(k.kernel->weight(0), 1.0);
  }
}

TEST(MEstimators, DcsWeightIsTheSquaredScalingExactly) {
  const double phi = 1.7;
  const DcsKernel dcs(phi);
  for (double e = -30; e <= 30; e += 0.0625) {
    const double s = std::min(1.0, 2 * phi / (phi + e * e));
    EXPECT_EQ(dcs.scaling(e), s);
    EXPECT_EQ(dcs.weight(e), s * s);
  }
}

// Redescending: the influence ρ' goes to 0 for gross residuals.
bool redescendsNumerically(const RobustKernel& k) {
  return std::abs(k.derivative(1e4)) < 1e-2 * std::abs(k.derivative(1.0));
}

TEST(MEstimators, Classification) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  for (const char* name : {"cauchy", "geman-mcclure", "tukey", "welsch", "dcs"}) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(registry.find(name)->flags.redescending);
    EXPECT_FALSE(registry.find(name)->flags.convex);
    EXPECT_TRUE(redescendsNumerically(*registry.create(name)->kernel));
  }
  for (const char* name : {"huber", "l2"}) {
    SCOPED_TRACE(name);
    EXPECT_FALSE(registry.find(name)->flags.redescending);
    EXPECT_TRUE(registry.find(name)->flags.convex);
    EXPECT_FALSE(redescendsNumerically(*registry.create(name)->kernel));
  }
  const HuberKernel huber;
  EXPECT_DOUBLE_EQ(huber.derivative(1e6), 1.345);  // bounded, but never zero influence
  for (const auto& d : registry.descriptors())  // the signed ones: skew, and auto (its late components)
    EXPECT_EQ(d->flags.symmetric, d->name != "skew" && d->name != "auto") << d->name;
}

TEST(MEstimators, ConvexityMatchesSecondDifferences) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  for (const auto& d : registry.descriptors()) {
    if (d->needsSwitchVariable()) continue;
    const auto k = registry.create(d->name)->kernel;
    bool convex = true;
    for (double e = -20; e <= 20; e += 0.01) {
      const double h = 1e-3;
      if (k->rho(e + h) - 2 * k->rho(e) + k->rho(e - h) < -1e-12) convex = false;
    }
    EXPECT_EQ(convex, d->flags.convex) << d->name;
  }
}

// The constructors take valid parameters; the registry is where a user's
// value is checked, and its message says which parameter is wrong.
TEST(MEstimators, RegistryRefusesNonPositiveParameters) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  for (const auto& [spec, message] :
       {std::pair{"huber:k=0", "huber: k must be a positive finite number"},
        std::pair{"cauchy:k=-1", "cauchy: k must be a positive finite number"},
        std::pair{"dcs:phi=0", "dcs: phi must be a positive finite number"},
        std::pair{"tukey:c=inf", "tukey: c must be a positive finite number"},
        std::pair{"geman-mcclure:c=-inf", "geman-mcclure: c must be a positive finite number"},
        std::pair{"welsch:c=-2", "welsch: c must be a positive finite number"}}) {
    const Result<KernelInstance> r = registry.create(spec);
    ASSERT_FALSE(r.ok()) << spec;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << spec;
    EXPECT_EQ(r.status().message(), message);
  }
}

}  // namespace
}  // namespace fixlag
