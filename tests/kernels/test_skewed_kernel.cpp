// The skew kernel (DCS on one sign, Cauchy on the other, optional Huber floor) and its parts
// against closed forms written out here; its parameters; that it takes the
// signed residual; and that the floor keeps a pull where Cauchy has none.
#include <gtest/gtest.h>

#include <cmath>

#include "fixlag/kernels/conformance.hpp"
#include "fixlag/kernels/floored_kernel.hpp"
#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"
#include "fixlag/kernels/m_estimators.hpp"

namespace fixlag {
namespace {

double huberRho(double e, double k) { return std::abs(e) <= k ? e * e / 2 : k * (std::abs(e) - k / 2); }
double cauchyRho(double e, double c) { return c * c / 2 * std::log1p(e * e / (c * c)); }
// ∫ t s(t)² dt with s = min(1, 2Φ/(Φ + t²)), integrated by hand.
double dcsRho(double e, double phi) { return e * e <= phi ? e * e / 2 : 1.5 * phi - 2 * phi * phi / (phi + e * e); }

TEST(SkewedKernel, DcsEarlyCauchyLatePlusFloor) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  for (const auto& [spec, early, late, eps] :
       {std::tuple{"skew", 1.0, 0.5, 0.0}, std::tuple{"skew:early=2:late=1.5:floor=0.2", 2.0, 1.5, 0.2},
        std::tuple{"skew:floor=0.05", 1.0, 0.5, 0.05}}) {
    SCOPED_TRACE(spec);
    const Result<KernelInstance> created = registry.create(spec);
    ASSERT_TRUE(created.ok()) << created.status().message();
    const KernelInstance& k = *created;
    ASSERT_TRUE(k.kernel);
    EXPECT_TRUE(k.kernel->isSigned());
    EXPECT_FALSE(k.descriptor->flags.symmetric);
    for (double e : {0.0, 1e-3, 0.3, 0.5, 1.0, 2.0, 2.9, 3.1, 5.0, 50.0}) {
      SCOPED_TRACE(e);
      // e ≥ 0: the range is shorter than predicted; e < 0: longer.
      const double early_rho = (dcsRho(e, early) + eps * huberRho(e, 1.0)) / (1 + eps);
      const double late_rho = (cauchyRho(e, late) + eps * huberRho(e, 1.0)) / (1 + eps);
      EXPECT_NEAR(k.kernel->rho(e), early_rho, 1e-12 * (1 + early_rho));
      EXPECT_NEAR(k.kernel->rho(-e), late_rho, 1e-12 * (1 + late_rho));
      const double h = 1e-6;
      for (double x : {e, -e}) {
        const double fd = (k.kernel->rho(x + h) - k.kernel->rho(x - h)) / (2 * h);
        EXPECT_NEAR(k.kernel->derivative(x), fd, 1e-5 * (1 + std::abs(fd)));
        if (x != 0) {
          EXPECT_NEAR(k.kernel->weight(x), k.kernel->derivative(x) / x, 1e-12);
        }
      }
    }
    // A range 1σ late (NLOS) pulls far less than one 1σ early.
    EXPECT_LT(-k.kernel->derivative(-1.0), k.kernel->derivative(1.0));
    EXPECT_EQ(k.kernel->weight(0.0), 1.0);
    const Status conforms = checkKernelConformance(*k.kernel, k.descriptor->flags);
    EXPECT_TRUE(conforms.ok()) << conforms.message();
  }
}

TEST(FlooredKernel, InfluenceNeverVanishes) {
  const double eps = 0.05;
  const FlooredKernel floored(std::make_shared<const CauchyKernel>(1.0), eps, "floored-cauchy");
  const CauchyKernel cauchy(1.0);
  for (double e : {2.0, 10.0, 1e3, 1e6}) {
    // Cauchy's pull ψ = e/(1 + e²) goes to zero; the floor's stays at ε/(1 + ε).
    EXPECT_GE(floored.derivative(e), eps / (1 + eps) - 1e-15) << e;
    EXPECT_LE(floored.derivative(-e), -eps / (1 + eps) + 1e-15) << e;
  }
  EXPECT_LT(cauchy.derivative(1e6), 1e-5);
  EXPECT_FALSE(floored.isSigned());
}

TEST(SkewedKernel, RejectsBadParameters) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  for (const auto& [spec, message] : {std::pair{"skew:early=0", "skew: early must be a positive finite number"},
                                      std::pair{"skew:late=-1", "skew: late must be a positive finite number"},
                                      std::pair{"skew:late=inf", "skew: late must be a positive finite number"},
                                      std::pair{"skew:floor=-0.1", "skew: floor must be a finite number >= 0"}}) {
    const Result<KernelInstance> r = registry.create(spec);
    ASSERT_FALSE(r.ok()) << spec;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << spec;
    EXPECT_EQ(r.status().message(), message);
  }
}

}  // namespace
}  // namespace fixlag
