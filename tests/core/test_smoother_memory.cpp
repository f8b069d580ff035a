// Memory stays flat over a long run: once the window is full, the smoother
// reuses the slots of marginalized variables, factors and cliques.
#include <gtest/gtest.h>

#include "fixlag/core/smoother.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

TEST(SmootherMemory, SlotsStayFlatOverAnHourAt10Hz) {
  SmootherOptions options;
  options.lag = 10.0;
  auto smoother = makeIncrementalSmoother(options).value();
  const double dt = 0.1;
  int slots_after_fill = 0;
  const int epochs = 36000;  // one hour at 10 Hz
  for (int k = 0; k < epochs; ++k) {
    UpdateRequest req;
    req.addVector(symbol('x', k), Eigen::VectorXd::Constant(2, 0.5 * k * dt), k * dt);
    if (k == 0)
      req.addFactor(std::make_shared<test::PriorFactor>(symbol('x', 0), Eigen::VectorXd::Zero(2),
                                                        NoiseModel::isotropic(2, 1.0)));
    else
      req.addFactor(std::make_shared<test::CvFactor>(symbol('x', k - 1), symbol('x', k), 1, dt, 1.0));
    req.addFactor(std::make_shared<test::PositionFactor>(
        symbol('x', k), Eigen::VectorXd::Constant(1, 0.5 * k * dt), 1.0));
    const UpdateResult r = smoother->update(req);
    ASSERT_TRUE(r.ok()) << r.message;
    if (k == 200) slots_after_fill = r.stats.slots_allocated;
    if (k > 200) {
      ASSERT_LE(r.stats.slots_allocated, slots_after_fill + 8) << "at epoch " << k;
      // 10 s of epochs at 10 Hz (the boundary epoch in or out by rounding).
      ASSERT_GE(r.stats.variables_in_window, 100) << "at epoch " << k;
      ASSERT_LE(r.stats.variables_in_window, 101) << "at epoch " << k;
    }
  }
  EXPECT_GT(slots_after_fill, 0);
}

}  // namespace
}  // namespace fixlag
