// The error mixture's ML fit (error_mixture.hpp) and its kernel
// (mixture_kernel.hpp): parameters recovered from samples drawn from known
// mixtures, the fall-backs, the analytic gradient against finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fixlag/kernels/conformance.hpp"
#include "fixlag/kernels/error_mixture.hpp"
#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/mixture_kernel.hpp"

namespace fixlag {
namespace {

std::vector<double> draw(const ErrorMixture& m, std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    double r = u(rng), acc = 0;
    std::size_t j = 0;
    for (; j + 1 < m.components.size(); ++j) {
      acc += m.components[j].weight;
      if (r < acc) break;
    }
    const double n = m.components[j].dof > 0 ? std::student_t_distribution<double>(m.components[j].dof)(rng) : z(rng);
    double v = m.components[j].mean + m.components[j].sigma * n;
    if (m.components[j].delay > 0) v -= std::exponential_distribution<double>(1 / m.components[j].delay)(rng);
    out.push_back(v);
  }
  return out;
}

ErrorMixture mixture(std::vector<MixtureComponent> c) { return ErrorMixture{std::move(c)}; }

ErrorMixture defaultStart() { return autoDefaultMixture(); }

// The start of the Gaussian-only tests: the former default (late N(-3, 3²)).
ErrorMixture gaussianStart() { return mixture({{0.75, 0.0, 1.0}, {0.2, -3.0, 3.0}, {0.05, 0.0, 30.0}}); }

void expectClose(const ErrorMixture& fitted, const ErrorMixture& truth, double weight_tol, double sigma_rel,
                 double mean_tol) {
  ASSERT_EQ(fitted.components.size(), truth.components.size());
  for (std::size_t j = 0; j < truth.components.size(); ++j) {
    SCOPED_TRACE("component " + std::to_string(j));
    EXPECT_NEAR(fitted.components[j].weight, truth.components[j].weight, weight_tol);
    EXPECT_NEAR(fitted.components[j].sigma, truth.components[j].sigma, sigma_rel * truth.components[j].sigma);
    EXPECT_NEAR(fitted.components[j].mean, truth.components[j].mean, mean_tol);
  }
}

TEST(ErrorMixtureFit, RecoversInlierLateNlosAndGrossComponents) {
  const ErrorMixture truth = mixture({{0.7, 0.0, 1.0}, {0.2, -5.0, 2.0}, {0.1, 0.0, 40.0}});
  const std::vector<double> e = draw(truth, 20000, 1);
  const MixtureFitResult r = fitErrorMixture(e, gaussianStart());
  ASSERT_EQ(r.outcome, MixtureFitOutcome::kFitted) << toString(r.outcome);
  EXPECT_LT(r.nll, r.start_nll);
  expectClose(r.mixture, truth, 0.02, 0.08, 0.25);
  // The truth is no better on these samples than the ML fit (it is the ML fit up to round-off).
  EXPECT_LE(r.nll, truth.meanNegativeLogLikelihood(e) + 1e-6);
}

TEST(ErrorMixtureFit, RecoversAOneSidedOutlierComponent) {
  // Inlier narrower than the stated sigma, every outlier late (e < 0).
  const ErrorMixture truth = mixture({{0.85, 0.0, 0.5}, {0.15, -8.0, 3.0}});
  const std::vector<double> e = draw(truth, 10000, 7);
  const ErrorMixture start = mixture({{0.5, 0.0, 1.0}, {0.5, -1.0, 5.0}});
  const MixtureFitResult r = fitErrorMixture(e, start);
  ASSERT_EQ(r.outcome, MixtureFitOutcome::kFitted) << toString(r.outcome);
  expectClose(r.mixture, truth, 0.015, 0.06, 0.2);
}

TEST(ErrorMixtureFit, SymmetricOutlierMeanStaysAtZero) {
  const ErrorMixture truth = mixture({{0.8, 0.0, 1.0}, {0.2, 0.0, 20.0}});
  const MixtureFitResult r = fitErrorMixture(draw(truth, 5000, 3), mixture({{0.9, 0.0, 1.5}, {0.1, 0.0, 5.0}}));
  ASSERT_TRUE(r.fitted());
  EXPECT_EQ(r.mixture.components[1].mean, 0.0);
  expectClose(r.mixture, truth, 0.02, 0.1, 0.0);
}

TEST(ErrorMixtureFit, DegenerateWindowsKeepThePreviousParameters) {
  const ErrorMixture start = defaultStart();
  auto same = [&](const MixtureFitResult& r) {
    for (std::size_t j = 0; j < start.components.size(); ++j) {
      EXPECT_EQ(r.mixture.components[j].weight, start.components[j].weight);
      EXPECT_EQ(r.mixture.components[j].sigma, start.components[j].sigma);
      EXPECT_EQ(r.mixture.components[j].mean, start.components[j].mean);
    }
  };
  const std::vector<double> few = draw(start, 10, 2);
  MixtureFitResult r = fitErrorMixture(few, start);
  EXPECT_EQ(r.outcome, MixtureFitOutcome::kTooFew);
  same(r);
  r = fitErrorMixture(std::vector<double>(500, 0.37), start);
  EXPECT_EQ(r.outcome, MixtureFitOutcome::kNoSpread);
  same(r);
  r = fitErrorMixture(std::vector<double>(500, std::nan("")), start);
  EXPECT_EQ(r.outcome, MixtureFitOutcome::kTooFew);
  same(r);
  // One evaluation is the start itself: nothing better found, start kept.
  ErrorMixtureFitOptions once;
  once.max_evaluations = 1;
  r = fitErrorMixture(draw(mixture({{0.6, 0.0, 2.0}, {0.4, -6.0, 1.0}}), 2000, 5),
                      mixture({{0.5, 0.0, 1.0}, {0.5, -1.0, 5.0}}), once);
  EXPECT_EQ(r.outcome, MixtureFitOutcome::kNotImproved);
  EXPECT_EQ(r.mixture.components[1].sigma, 5.0);
  // An invalid start is refused, not fitted.
  r = fitErrorMixture(draw(start, 1000, 4), mixture({{0.5, 0.0, 1.0}, {0.5, 2.0, 3.0}}));
  EXPECT_EQ(r.outcome, MixtureFitOutcome::kFailed);
}

TEST(ErrorMixtureFit, GradientMatchesFiniteDifferences) {
  const ErrorMixture m = mixture({{0.6, 0.0, 0.8}, {0.3, -4.0, 2.5}, {0.1, 0.0, 25.0}});
  const std::vector<double> e = draw(m, 300, 11);
  const MixtureLikelihood L(m, ErrorMixtureBounds{});
  ASSERT_EQ(L.dimension(), 2u + 3u + 1u);
  std::vector<double> x = L.pack(mixture({{0.5, 0.0, 1.2}, {0.3, -2.0, 4.0}, {0.2, 0.0, 15.0}}));
  std::vector<double> g;
  L.value(x, e, &g);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double h = 1e-6;
    std::vector<double> xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = (L.value(xp, e, nullptr) - L.value(xm, e, nullptr)) / (2 * h);
    EXPECT_NEAR(g[i], fd, 1e-6 * (1 + std::abs(fd))) << "parameter " << i;
  }
  // pack/unpack round trip
  const ErrorMixture back = L.unpack(L.pack(m));
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_NEAR(back.components[j].weight, m.components[j].weight, 1e-12);
    EXPECT_NEAR(back.components[j].sigma, m.components[j].sigma, 1e-12);
    EXPECT_NEAR(back.components[j].mean, m.components[j].mean, 1e-12);
  }
}

TEST(DelayedComponent, IsADensityWithTheDelayAsMeanAndItsDerivative) {
  // By quadrature: ∫p = 1, ∫e·p = mean − delay; the derivative against central differences.
  const MixtureComponent c{1.0, -0.5, 0.7, 3.0};
  double total = 0, first = 0;
  const double h = 1e-3;
  for (double e = -80; e < 15; e += h) {
    const double p = std::exp(componentLogDensity(c, e + h / 2)) * h;
    total += p;
    first += (e + h / 2) * p;
  }
  EXPECT_NEAR(total, 1.0, 1e-6);
  EXPECT_NEAR(first, -0.5 - 3.0, 1e-4);
  for (double e : {-40.0, -6.0, -1.0, 0.0, 0.8, 4.0, 12.0}) {
    const double d = 1e-6 * std::max(1.0, std::abs(e));
    const double fd = (componentLogDensity(c, e + d) - componentLogDensity(c, e - d)) / (2 * d);
    EXPECT_NEAR(componentLogDensityDerivative(c, e), fd, 1e-5 * (1 + std::abs(fd))) << "e " << e;
  }
  // Far below: the log-density falls linearly, with slope 1/delay.
  EXPECT_NEAR(componentLogDensityDerivative(c, -60.0), 1 / 3.0, 1e-6);
}

TEST(ErrorMixtureFit, RecoversADelayedLateComponent) {
  // Inlier, late = N(0, 0.8²) minus an exponential delay of mean 4, gross.
  const ErrorMixture truth = mixture({{0.6, 0.0, 0.5}, {0.3, 0.0, 0.8, 4.0}, {0.1, 0.0, 25.0}});
  const std::vector<double> e = draw(truth, 20000, 13);
  const MixtureFitResult r = fitErrorMixture(e, defaultStart());
  ASSERT_EQ(r.outcome, MixtureFitOutcome::kFitted) << toString(r.outcome);
  // The delayed component's noise part overlaps the inlier: its sigma is
  // the least determined parameter (checked to 25 %, the others tighter).
  expectClose(r.mixture, truth, 0.03, 0.25, 0.0);
  EXPECT_NEAR(r.mixture.components[0].sigma, 0.5, 0.05);
  EXPECT_NEAR(r.mixture.components[1].delay, 4.0, 0.4);
  EXPECT_EQ(r.mixture.components[0].delay, 0.0);
  EXPECT_EQ(r.mixture.components[2].delay, 0.0);
  EXPECT_LE(r.nll, truth.meanNegativeLogLikelihood(e) + 1e-4);
}

TEST(ErrorMixtureFit, GradientWithADelayedComponentMatchesFiniteDifferences) {
  const ErrorMixture m = mixture({{0.6, 0.0, 0.8}, {0.3, 0.0, 1.5, 3.0}, {0.1, 0.0, 25.0}});
  const std::vector<double> e = draw(m, 300, 17);
  const MixtureLikelihood L(m, ErrorMixtureBounds{});
  ASSERT_EQ(L.dimension(), 2u + 3u + 1u);  // two logits, three log sigmas, one log delay
  std::vector<double> x = L.pack(mixture({{0.5, 0.0, 1.2}, {0.3, 0.0, 2.0, 5.0}, {0.2, 0.0, 15.0}}));
  std::vector<double> g;
  L.value(x, e, &g);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double h = 1e-5;
    std::vector<double> xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = (L.value(xp, e, nullptr) - L.value(xm, e, nullptr)) / (2 * h);
    EXPECT_NEAR(g[i], fd, 1e-5 * (1 + std::abs(fd))) << "parameter " << i;
  }
  EXPECT_NEAR(L.unpack(L.pack(m)).components[1].delay, 3.0, 1e-12);
}

TEST(MixtureKernel, WithADelayedComponentConformsAndWeighsLongDelaysLikeL1) {
  const MixtureKernel d(autoDefaultMixture());
  const Status conforms = checkKernelConformance(d, KernelFlags{false, false, false});
  EXPECT_TRUE(conforms.ok()) << conforms.message();
  // Inlier and delayed component only: far on the late side ρ grows
  // linearly (slope c/τ), the weight falls as 1/|e|.
  const MixtureKernel k(mixture({{0.7, 0.0, 1.0}, {0.3, 0.0, 1.0, 3.0}}));
  EXPECT_TRUE(checkKernelConformance(k, KernelFlags{false, false, false}).ok());
  const double w1 = k.weight(-40.0), w2 = k.weight(-80.0);
  EXPECT_GT(w1, 0);
  EXPECT_NEAR(w1 / w2, 2.0, 0.1);
}

TEST(MixtureKernel, IsTheScaledNegativeLogDensityAboutItsMode) {
  const ErrorMixture m = mixture({{0.7, 0.0, 1.0}, {0.2, -3.0, 3.0}, {0.1, 0.0, 30.0}});
  const MixtureKernel k(m);
  // The mode: (log p)'(m) = 0, close to 0 and pulled towards the late side.
  EXPECT_NEAR(m.logDensityDerivative(k.mode()), 0.0, 1e-9);
  EXPECT_LT(k.mode(), 0.0);
  EXPECT_GT(k.mode(), -1.0);
  // The scale c = 1 / curvature at the mode, by finite differences of log p.
  const double h = 1e-4;
  const double curv = -(m.logDensity(k.mode() + h) - 2 * m.logDensity(k.mode()) + m.logDensity(k.mode() - h)) / (h * h);
  EXPECT_NEAR(k.scale(), 1 / curv, 1e-5);
  for (double e : {-20.0, -2.0, -0.3, 0.5, 4.0, 50.0})
    EXPECT_NEAR(k.rho(e), k.scale() * (m.logDensity(k.mode()) - m.logDensity(k.mode() + e)), 1e-9) << e;
  EXPECT_TRUE(checkKernelConformance(k, KernelFlags{false, false, false}).ok())
      << checkKernelConformance(k, KernelFlags{false, false, false}).message();
  // Late residuals are discounted sooner than early ones of the same size.
  EXPECT_LT(k.weight(-4.0), k.weight(4.0));
}

TEST(MixtureKernel, AFarNarrowLateComponentGetsAFlatStretchNotANegativeWeight) {
  // log p has a second mode near e = -10: ρ would fall there.
  const ErrorMixture m = mixture({{0.6, 0.0, 1.0}, {0.35, -10.0, 1.0}, {0.05, 0.0, 50.0}});
  const MixtureKernel k(m);
  const Status c = checkKernelConformance(k, KernelFlags{false, false, false});
  EXPECT_TRUE(c.ok()) << c.message();
  double prev = 0;
  for (double e = 0; e > -40; e -= 0.01) {
    EXPECT_GE(k.rho(e), prev - 1e-12) << "rho must not fall outward, e = " << e;
    EXPECT_GE(k.weight(e), 0.0);
    prev = k.rho(e);
  }
  EXPECT_EQ(k.weight(-10.0), 0.0);  // inside the flat stretch
}

TEST(AutoKernel, RegisteredWithItsMixtureAndRefusesBadOnes) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  ASSERT_TRUE(reg.contains("auto"));
  auto k = reg.create("auto");
  ASSERT_TRUE(k.ok()) << k.status().message();
  EXPECT_TRUE(k->kernel->isSigned());
  auto two = reg.create("auto:w=0.9,0.1:s=0.5,8:mu=0,-6:every=5");
  ASSERT_TRUE(two.ok()) << two.status().message();
  EXPECT_FALSE(reg.create("auto:w=0.5,0.5:s=1,2:mu=0,1").ok());   // early outlier mean
  EXPECT_FALSE(reg.create("auto:w=0.5,0.5:s=1,2:mu=1,0").ok());   // inlier off 0
  EXPECT_FALSE(reg.create("auto:w=0.5,0.3:s=1,2:mu=0,-1").ok());  // weights do not sum to 1
  EXPECT_FALSE(reg.create("auto:w=0.9,0.1:s=1:mu=0,-1").ok());    // lengths differ
  EXPECT_FALSE(reg.create("auto:every=2.5").ok());
  EXPECT_FALSE(reg.create("auto:w=0.9,0.1:s=1,2:mu=0,0:tau=0,2,0").ok());  // tau's length differs
  EXPECT_FALSE(reg.create("auto:tau=1,1,0").ok());                          // the inlier has no delay
  EXPECT_TRUE(reg.create("auto:w=0.9,0.1:s=1,2:mu=0,0:tau=0,2").ok());
  // The spec form of a mixture creates the same kernel.
  const ErrorMixture m = mixture({{0.8, 0.0, 0.7}, {0.15, 0.0, 3.0, 2.5}, {0.05, 0.0, 30.0}});
  auto again = reg.create("auto:" + m.toSpecParameters());
  ASSERT_TRUE(again.ok()) << again.status().message();
  const MixtureKernel direct(m);
  for (double e : {-5.0, -1.0, 2.0}) EXPECT_NEAR(again->kernel->rho(e), direct.rho(e), 1e-3 * (1 + direct.rho(e)));
}

TEST(StudentComponent, IsADensityWithItsScaleAndItsDerivative) {
  // By quadrature: ∫p = 1 and, for ν = 5, Var = s²·ν/(ν − 2); a
  // component of ν = 1 is the Cauchy density 1/(π s (1 + z²)).
  const MixtureComponent c{1.0, -2.0, 1.5, 0.0, 5.0};
  double total = 0, second = 0;
  const double h = 1e-2;
  for (double e = -3000; e < 3000; e += h) {
    const double p = std::exp(componentLogDensity(c, e + h / 2)) * h;
    total += p;
    second += (e + h / 2 + 2.0) * (e + h / 2 + 2.0) * p;
  }
  EXPECT_NEAR(total, 1.0, 1e-6);
  EXPECT_NEAR(second, 1.5 * 1.5 * 5.0 / 3.0, 1e-3);
  const MixtureComponent cauchy{1.0, 0.0, 2.0, 0.0, 1.0};
  for (double e : {-30.0, -1.0, 0.0, 3.0})
    EXPECT_NEAR(componentLogDensity(cauchy, e), -std::log(std::numbers::pi * 2.0 * (1 + e * e / 4.0)), 1e-12) << e;
  for (double e : {-40.0, -6.0, -1.0, 0.0, 0.8, 4.0, 12.0}) {
    const double d = 1e-6 * std::max(1.0, std::abs(e));
    const double fd = (componentLogDensity(c, e + d) - componentLogDensity(c, e - d)) / (2 * d);
    EXPECT_NEAR(componentLogDensityDerivative(c, e), fd, 1e-5 * (1 + std::abs(fd))) << "e " << e;
  }
}

TEST(ErrorMixtureFit, RecoversAStudentGrossComponent) {
  // Inlier, late delayed, gross Student-t (ν = 2) of scale 12: samples from it, fitted from the default start
  // with ν = 2 on the gross component.
  const ErrorMixture truth = mixture({{0.65, 0.0, 0.8}, {0.2, 0.0, 1.0, 3.0}, {0.15, 0.0, 12.0, 0.0, 2.0}});
  const std::vector<double> e = draw(truth, 20000, 23);
  ErrorMixture start = defaultStart();
  start.components[2].dof = 2.0;
  const MixtureFitResult r = fitErrorMixture(e, start);
  ASSERT_EQ(r.outcome, MixtureFitOutcome::kFitted) << toString(r.outcome);
  expectClose(r.mixture, truth, 0.03, 0.15, 0.0);
  EXPECT_NEAR(r.mixture.components[1].delay, 3.0, 0.4);
  EXPECT_EQ(r.mixture.components[2].dof, 2.0);  // ν is the structure's, not fitted
  EXPECT_LE(r.nll, truth.meanNegativeLogLikelihood(e) + 1e-4);
}

TEST(ErrorMixtureFit, GradientWithAStudentComponentMatchesFiniteDifferences) {
  // A late Student-t (fitted mean) and a gross one: logits, log sigmas, the late mean.
  const ErrorMixture m = mixture({{0.6, 0.0, 0.8}, {0.25, -4.0, 1.5, 0.0, 3.0}, {0.15, 0.0, 20.0, 0.0, 1.0}});
  const std::vector<double> e = draw(m, 300, 29);
  const MixtureLikelihood L(m, ErrorMixtureBounds{});
  ASSERT_EQ(L.dimension(), 2u + 3u + 1u);
  std::vector<double> x = L.pack(mixture({{0.5, 0.0, 1.2}, {0.3, -2.0, 2.0, 0.0, 3.0}, {0.2, 0.0, 15.0, 0.0, 1.0}}));
  std::vector<double> g;
  L.value(x, e, &g);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double h = 1e-5;
    std::vector<double> xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = (L.value(xp, e, nullptr) - L.value(xm, e, nullptr)) / (2 * h);
    EXPECT_NEAR(g[i], fd, 1e-5 * (1 + std::abs(fd))) << "parameter " << i;
  }
}

TEST(MixtureKernel, AStudentGrossComponentMakesFarResidualsLoseTheirWeight) {
  // The same mixture with a Gaussian and with a Cauchy gross component: the
  // Gaussian keeps a weight near (s0/s2)²·c far out, the Cauchy one's falls
  // like 1/e² (weight(2e) ≈ weight(e)/4 far beyond its scale).
  const MixtureKernel gauss(mixture({{0.7, 0.0, 1.0}, {0.2, 0.0, 2.0, 1.0}, {0.1, 0.0, 10.0}}));
  const MixtureKernel student(mixture({{0.7, 0.0, 1.0}, {0.2, 0.0, 2.0, 1.0}, {0.1, 0.0, 10.0, 0.0, 1.0}}));
  for (const MixtureKernel* k : {&gauss, &student}) {
    const Status c = checkKernelConformance(*k, KernelFlags{false, false, false});
    EXPECT_TRUE(c.ok()) << c.message();
  }
  EXPECT_NEAR(gauss.weight(400.0) / gauss.weight(200.0), 1.0, 0.01);
  EXPECT_NEAR(student.weight(400.0) / student.weight(200.0), 0.25, 0.01);
  EXPECT_NEAR(student.weight(-400.0) / student.weight(-200.0), 0.25, 0.01);
  EXPECT_LT(student.weight(100.0), gauss.weight(100.0));
}

TEST(AutoKernel, TakesStudentComponentsByNuAndRefusesBadOnes) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  auto k = reg.create("auto:nu=0,0,1");
  ASSERT_TRUE(k.ok()) << k.status().message();
  const auto* mk = dynamic_cast<const MixtureKernel*>(k->kernel.get());
  ASSERT_NE(mk, nullptr);
  EXPECT_EQ(mk->mixture().components[2].dof, 1.0);
  EXPECT_EQ(mk->mixture().components[1].dof, 0.0);
  EXPECT_FALSE(reg.create("auto:nu=1,0,0").ok());       // the inlier is Gaussian
  EXPECT_FALSE(reg.create("auto:nu=0,2,0").ok());       // the delayed component cannot be a Student-t too
  EXPECT_FALSE(reg.create("auto:nu=0,0").ok());         // nu's length differs
  EXPECT_FALSE(reg.create("auto:nu=0,0,-1").ok());
  EXPECT_FALSE(reg.create("auto:nu=0,0,1000").ok());
  EXPECT_TRUE(reg.create("auto:w=0.9,0.1:s=1,20:mu=0,0:tau=0:nu=0,3").ok());
  // The spec form round-trips the degrees of freedom.
  const ErrorMixture m = mixture({{0.8, 0.0, 0.7}, {0.15, 0.0, 3.0, 2.5}, {0.05, 0.0, 30.0, 0.0, 4.0}});
  auto again = reg.create("auto:" + m.toSpecParameters());
  ASSERT_TRUE(again.ok()) << again.status().message();
  const MixtureKernel direct(m);
  for (double e : {-50.0, -1.0, 2.0, 60.0})
    EXPECT_NEAR(again->kernel->rho(e), direct.rho(e), 1e-3 * (1 + direct.rho(e)));
}

// The MAP fit's objective, computed here: mean NLL + (S/n)·½‖x − x_prior‖²
// in the fit's parameters (MixtureLikelihood::pack).
double mapObjective(const ErrorMixture& m, const ErrorMixture& prior, const std::vector<double>& e, double strength) {
  const MixtureLikelihood l(prior, ErrorMixtureBounds{});
  const std::vector<double> x = l.pack(m), x0 = l.pack(prior);
  double p = 0;
  for (std::size_t i = 0; i < x.size(); ++i) p += 0.5 * (x[i] - x0[i]) * (x[i] - x0[i]);
  return m.meanNegativeLogLikelihood(e) + strength / static_cast<double>(e.size()) * p;
}

TEST(ErrorMixtureFit, MapFitMinimizesThePenalizedLikelihoodBetweenThePriorAndTheMlFit) {
  // 60 residuals from a mixture far from the prior (inlier 0.5 wide, 40 % late).
  const ErrorMixture truth = mixture({{0.6, 0.0, 0.5}, {0.4, -6.0, 2.0}});
  const ErrorMixture prior = mixture({{0.9, 0.0, 1.0}, {0.1, -3.0, 3.0}});
  const std::vector<double> e = draw(truth, 60, 31);
  ErrorMixtureFitOptions ml;
  ml.min_residuals = 20;
  const MixtureFitResult r_ml = fitErrorMixture(e, prior, ml);
  ASSERT_EQ(r_ml.outcome, MixtureFitOutcome::kFitted);
  ErrorMixtureFitOptions map = ml;
  map.prior = prior.components;
  map.prior_strength = 60;  // the prior weighs as much as the data
  const MixtureFitResult r_map = fitErrorMixture(e, prior, map);
  ASSERT_EQ(r_map.outcome, MixtureFitOutcome::kFitted);
  EXPECT_NEAR(r_map.objective, mapObjective(r_map.mixture, prior, e, 60), 1e-9);
  EXPECT_NEAR(r_map.start_objective, prior.meanNegativeLogLikelihood(e), 1e-12);  // the start is the prior
  // No better point than the fit's among the ML fit, the prior and the truth.
  EXPECT_LE(r_map.objective, mapObjective(r_ml.mixture, prior, e, 60) + 1e-7);
  EXPECT_LE(r_map.objective, mapObjective(prior, prior, e, 60) + 1e-7);
  EXPECT_LE(r_map.objective, mapObjective(truth, prior, e, 60) + 1e-7);
  // Each parameter of the MAP fit lies between the prior's and the ML fit's.
  const double s_ml = r_ml.mixture.components[0].sigma, s_map = r_map.mixture.components[0].sigma;
  EXPECT_LT(s_ml, s_map);
  EXPECT_LT(s_map, 1.0);
  EXPECT_GT(r_map.nll, r_ml.nll);  // the prior costs likelihood
  // With no strength it is the ML fit; with an overwhelming one the prior.
  map.prior_strength = 0;
  EXPECT_NEAR(fitErrorMixture(e, prior, map).mixture.components[0].sigma, s_ml, 1e-12);
  map.prior_strength = 1e9;
  const MixtureFitResult r_hold = fitErrorMixture(e, prior, map);
  EXPECT_NE(r_hold.outcome, MixtureFitOutcome::kFailed);
  EXPECT_NEAR(r_hold.mixture.components[0].sigma, 1.0, 1e-3);
  EXPECT_NEAR(r_hold.mixture.components[1].mean, -3.0, 1e-3);
  // A prior of another structure is refused (kFailed, the start kept).
  map.prior_strength = 60;
  map.prior = gaussianStart().components;
  EXPECT_EQ(fitErrorMixture(e, prior, map).outcome, MixtureFitOutcome::kFailed);
}

TEST(ErrorMixtureFit, MaxWeightRatioKeepsTheInlierTheBody) {
  // 30 % inliers, 70 % late: unbounded, the fit recovers the truth (late
  // component 2.33 times the inlier); with max_weight_ratio 1 it stops at
  // equal weights.
  const ErrorMixture truth = mixture({{0.3, 0.0, 0.8}, {0.7, -6.0, 2.0}});
  const std::vector<double> e = draw(truth, 20000, 37);
  const ErrorMixture start = mixture({{0.7, 0.0, 1.0}, {0.3, -3.0, 3.0}});
  const MixtureFitResult free_fit = fitErrorMixture(e, start);
  ASSERT_EQ(free_fit.outcome, MixtureFitOutcome::kFitted);
  expectClose(free_fit.mixture, truth, 0.02, 0.08, 0.25);
  ErrorMixtureFitOptions o;
  o.bounds.max_weight_ratio = 1;
  const MixtureFitResult bounded = fitErrorMixture(e, start, o);
  ASSERT_EQ(bounded.outcome, MixtureFitOutcome::kFitted);
  EXPECT_NEAR(bounded.mixture.components[0].weight, 0.5, 1e-6);
  EXPECT_NEAR(bounded.mixture.components[1].weight, 0.5, 1e-6);
  EXPECT_GT(bounded.nll, free_fit.nll);
  o.bounds.max_weight_ratio = 1e-4;  // below min_weight
  EXPECT_FALSE(o.validate().ok());
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  EXPECT_TRUE(reg.create("auto:wmax=2").ok());
  EXPECT_FALSE(reg.create("auto:wmax=-1").ok());
  EXPECT_FALSE(reg.create("auto:prior=-1").ok());
  EXPECT_FALSE(reg.create("auto:fade=5").ok());
}

}  // namespace
}  // namespace fixlag
