// The heap a smoother holds stays flat over a long run, also when an epoch
// brings several variables (a state and per-measurement variables, as
// switchable constraints add), not all in time order: once the window is full and
// has been through its sizes, what operator new handed out and delete did
// not take back (this binary counts it, replaced_operator_new.hpp) does not
// grow with the epochs. A time index that grew by a slot per variable ever
// added went unnoticed by the slot counters of SmootherMemory.
#include <gtest/gtest.h>

#include "../support/replaced_operator_new.hpp"
#include "fixlag/core/smoother.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

TEST(SmootherHeap, FlatWithSeveralVariablesAnEpoch) {
  SmootherOptions options;
  options.lag = 10.0;
  auto smoother = makeIncrementalSmoother(options).value();
  const double dt = 0.1;
  const int per_epoch = 4;     // scalar variables beside the state
  const int warm = 3000;       // the window (100 epochs) full many times over
  const int epochs = 20000;    // then 1700 s more
  long long live_warm = 0;
  std::uint64_t next_scalar = 0;
  for (int k = 0; k < epochs; ++k) {
    UpdateRequest req;
    const double t = k * dt;
    req.addVector(symbol('x', k), Eigen::VectorXd::Constant(2, 0.5 * t), t);
    if (k == 0)
      req.addFactor(std::make_shared<test::PriorFactor>(symbol('x', 0), Eigen::VectorXd::Zero(2),
                                                        NoiseModel::isotropic(2, 1.0)));
    else
      req.addFactor(std::make_shared<test::CvFactor>(symbol('x', k - 1), symbol('x', k), 1, dt, 1.0));
    req.addFactor(std::make_shared<test::PositionFactor>(symbol('x', k), Eigen::VectorXd::Constant(1, 0.5 * t), 1.0));
    for (int j = 0; j < per_epoch; ++j) {
      const Key s = symbol('s', next_scalar++);
      // Stamped half a step before the state, so that they go into the
      // time index before an entry already there, not at its end.
      req.addVector(s, Eigen::VectorXd::Constant(1, 1.0), t - 0.5 * dt);
      req.addFactor(std::make_shared<test::ScalarMeasurement>(s, 1.0, 0.1));
    }
    const UpdateResult r = smoother->update(req);
    ASSERT_TRUE(r.ok()) << r.message << " at epoch " << k;
    if (k == warm) live_warm = test::g_live_bytes;
  }
  const long long growth = test::g_live_bytes - live_warm;
  // Growing by 16 bytes a variable would be 16 x 5 x 17000 = 1.4 MB.
  EXPECT_LT(growth, 64 * 1024) << "live heap " << live_warm << " -> " << test::g_live_bytes << " bytes";
  EXPECT_GT(live_warm, 0);  // the counter counts
}

}  // namespace
}  // namespace fixlag
