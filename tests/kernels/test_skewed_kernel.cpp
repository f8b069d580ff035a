// The skewed kernel: Huber on one sign, Cauchy on the other, against closed
// forms written out here; its parameters; and that it takes the signed residual.
#include <gtest/gtest.h>

#include <cmath>

#include "fixlag/kernels/conformance.hpp"
#include "fixlag/kernels/kernel_registry.hpp"
#include "fixlag/kernels/skewed_kernel.hpp"
#include "fixlag/kernels/m_estimators.hpp"

namespace fixlag {
namespace {

double huberRho(double e, double k) { return std::abs(e) <= k ? e * e / 2 : k * (std::abs(e) - k / 2); }
double cauchyRho(double e, double c) { return c * c / 2 * std::log1p(e * e / (c * c)); }

TEST(SkewedKernel, HuberEarlyCauchyLate) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  for (const auto& [spec, early, late] : {std::tuple{"skew", 3.0, 0.5}, std::tuple{"skew:early=2:late=1.5", 2.0, 1.5}}) {
    SCOPED_TRACE(spec);
    const KernelInstance k = registry.create(spec);
    ASSERT_TRUE(k.kernel);
    EXPECT_TRUE(k.kernel->isSigned());
    EXPECT_FALSE(k.descriptor->flags.symmetric);
    for (double e : {0.0, 1e-3, 0.3, 0.5, 1.0, 2.0, 2.9, 3.1, 5.0, 50.0}) {
      SCOPED_TRACE(e);
      // e ≥ 0: the range is shorter than predicted (Huber); e < 0: longer (Cauchy).
      EXPECT_NEAR(k.kernel->rho(e), huberRho(e, early), 1e-12 * (1 + huberRho(e, early)));
      EXPECT_NEAR(k.kernel->rho(-e), cauchyRho(e, late), 1e-12 * (1 + cauchyRho(e, late)));
      const double h = 1e-6;
      for (double x : {e, -e}) {
        const double fd = (k.kernel->rho(x + h) - k.kernel->rho(x - h)) / (2 * h);
        EXPECT_NEAR(k.kernel->derivative(x), fd, 1e-5 * (1 + std::abs(fd)));
        if (x != 0) {
          EXPECT_NEAR(k.kernel->weight(x), k.kernel->derivative(x) / x, 1e-12);
        }
      }
    }
    // A delayed range (NLOS, e = −5) pulls far less than an early one of the same size.
    EXPECT_LT(k.kernel->derivative(-5.0) * -1, 0.5 * k.kernel->derivative(5.0));
    EXPECT_EQ(checkKernelConformance(*k.kernel, k.descriptor->flags), std::nullopt);
  }
}

TEST(SkewedKernel, RejectsBadParameters) {
  const KernelRegistry registry = KernelRegistry::withBuiltins();
  for (const char* spec : {"skew:early=0", "skew:late=-1", "skew:late=inf"}) {
    const KernelResult r = registry.tryCreate(spec);
    EXPECT_FALSE(r.ok()) << spec;
    EXPECT_NE(r.error.find("skew"), std::string::npos) << r.error;
  }
  EXPECT_THROW(SkewedKernel(nullptr, std::make_shared<const CauchyKernel>(), "x"), std::invalid_argument);
}

}  // namespace
}  // namespace fixlag
