// The `auto` adaptation's bookkeeping on epochs with no fit due allocates
// nothing once warm (auto_adaptation.hpp): a smoother with a window of 50
// epochs of 8 scalar measurements each goes through 400 epochs; from the
// second hundred on, addFactor() and accept() of the epochs between two
// fits are counted (this binary replaces operator new,
// replaced_operator_new.hpp). The fits themselves still run and read the
// window (checked: they see its 400 residuals).
#include <gtest/gtest.h>

#include <memory>

#include "../support/replaced_operator_new.hpp"
#include "fixlag/core/smoother.hpp"
#include "fixlag/factors/prior_factor.hpp"
#include "fixlag/gnss/auto_adaptation.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::gnss {
namespace {

TEST(AutoAdaptationAllocations, NoneOnEpochsWithoutAFit) {
  const KernelRegistry reg = KernelRegistry::withBuiltins();
  AutoAdaptation a({}, *reg.create("auto:every=10:min=20"));
  ASSERT_TRUE(a.active());
  SmootherOptions options;
  options.lag = 4.95;  // 50 epochs of 0.1 s
  auto smoother = makeIncrementalSmoother(options).value();
  const int per_epoch = 8;
  long counted_epochs = 0, allocations = 0, fits = 0, fit_allocations = 0;
  std::size_t last_fit_residuals = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = 0.1 * k;
    UpdateRequest req;
    const Key x = symbol('x', k);
    req.addVector(x, Eigen::VectorXd::Constant(1, 0.0), t);
    for (int j = 0; j < per_epoch; ++j)
      req.addFactor(std::make_shared<PriorFactor>(x, Eigen::VectorXd::Constant(1, 0.1 * (j - 3.5)),
                                                  NoiseModel::isotropic(1, 1.0), a.kernel()));
    const UpdateResult r = smoother->update(req);
    ASSERT_TRUE(r.ok()) << r.message;
    const bool count = k >= 100;
    test::g_allocations = 0;
    test::g_counting = true;
    for (FactorId id : r.factor_ids) a.addFactor(id);
    a.accept(*smoother);
    test::g_counting = false;
    if (a.lastEvent().due) {
      ++fits;
      if (count) fit_allocations += test::g_allocations;
      last_fit_residuals = a.lastFitResiduals().size();
    } else if (count) {
      ++counted_epochs;
      allocations += test::g_allocations;
    }
  }
  EXPECT_EQ(counted_epochs, 270);
  EXPECT_EQ(allocations, 0) << "over " << counted_epochs << " epochs without a fit";
  EXPECT_EQ(fits, 40);
  EXPECT_GT(fit_allocations, 0);  // the counter counts: a fit allocates (the optimizer's vectors)
  EXPECT_EQ(last_fit_residuals, 50u * per_epoch);  // the whole window: every epoch still in it
  EXPECT_EQ(a.counts().fitted + a.counts().not_improved, 40);
}

}  // namespace
}  // namespace fixlag::gnss
