// The problem builders on their own: the clock-jump detector, the requests
// they build (variables, thresholds, switch variables), and that a rejected
// epoch leaves the problem able to go on from the last accepted one.
#include <gtest/gtest.h>

#include <vector>

#include "fixlag/io/load.hpp"
#include "fixlag/gnss/clock_jump.hpp"
#include "fixlag/gnss/problem.hpp"
#include "fixlag/gnss/relinearization.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

namespace fixlag::gnss {
namespace {

TEST(ClockJump, WholeMillisecondsAreFoundDespiteOutliers) {
  std::vector<double> r{2 * kClockJumpUnit + 3, 2 * kClockJumpUnit - 20, 2 * kClockJumpUnit + 150, 5.0,
                        2 * kClockJumpUnit + 1};
  const ClockJumpCheck c = checkClockJump(r);
  EXPECT_EQ(c.jump_ms, 2);
  EXPECT_NEAR(c.remaining_m, 1.0, 1e-6);  // median of the offsets {outlier, -20, 1, 3, 150}
  EXPECT_FALSE(c.discontinuity);
}

TEST(ClockJump, OrdinaryResidualsAndOtherJumps) {
  EXPECT_EQ(checkClockJump(std::vector<double>{30, -40, 200, 10}).jump_ms, 0);
  EXPECT_EQ(checkClockJump(std::vector<double>{}).jump_ms, 0);
  EXPECT_EQ(checkClockJump(std::vector<double>{-kClockJumpUnit + 2}).jump_ms, -1);
  // Half a millisecond: no whole-ms jump, but a discontinuity.
  const ClockJumpCheck half = checkClockJump(std::vector<double>{0.5 * kClockJumpUnit, 0.5 * kClockJumpUnit});
  EXPECT_EQ(half.jump_ms, 0);
  EXPECT_TRUE(half.discontinuity);
}

class ProblemBuilders : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<io::LoadedData> data = io::loadFile(FIXLAG_REPO_DATA_DIR "/Berlin_Potsdamer_Platz_Input.txt");
    ASSERT_TRUE(data.ok()) << data.status().message();
    data->epochs.resize(5);
    epochs_ = std::move(data->epochs);
  }
  std::vector<Epoch> epochs_;
  DefaultKernelRegistry reg_ = makeDefaultKernelRegistry();
};

TEST_F(ProblemBuilders, SwitchKernelAddsOneSwitchPerPseudorange) {
  for (const std::string name : {"gnss-cv", "gnss-odo"}) {
    ProblemOptions options{reg_.registry.create("switch").value()};
    options.start_window_s = 0;  // else the first 10 s get skew, without switches
    auto problem = makeProblem(name, options);
    ASSERT_TRUE(problem);
    const EpochPlan plan = problem->plan(epochs_[0]);
    EXPECT_FALSE(plan.start_window);
    ASSERT_TRUE(plan.skip_reason.empty()) << plan.skip_reason;
    int switches = 0;
    for (const auto& v : plan.request.variables)
      if (symbolLetter(v.key) == 's') {
        ++switches;
        EXPECT_DOUBLE_EQ(v.time, epochs_[0].time);
        ASSERT_EQ(v.relinearize_threshold.size(), 1);
        EXPECT_DOUBLE_EQ(v.relinearize_threshold[0], relinearization::kSwitch);
      }
    EXPECT_EQ(switches, static_cast<int>(epochs_[0].pseudoranges.size()));
    EXPECT_EQ(plan.measurements.size(), epochs_[0].pseudoranges.size());
  }
}

TEST_F(ProblemBuilders, StartWindowGivesSkewWithoutSwitches) {
  for (const std::string name : {"gnss-cv", "gnss-odo"}) {
    auto problem = makeProblem(name, ProblemOptions{reg_.registry.create("switch").value()});
    ASSERT_TRUE(problem);
    const EpochPlan plan = problem->plan(epochs_[0]);
    ASSERT_TRUE(plan.skip_reason.empty()) << plan.skip_reason;
    EXPECT_TRUE(plan.start_window);
    for (const auto& v : plan.request.variables) EXPECT_NE(symbolLetter(v.key), 's');
    ASSERT_EQ(plan.measurements.size(), epochs_[0].pseudoranges.size());
    for (const auto& pm : plan.measurements) {
      EXPECT_EQ(pm.switch_key, 0u);
      const auto& f = plan.request.factors[pm.request_index];
      ASSERT_TRUE(f->kernel());
      EXPECT_EQ(f->kernel()->name(), "skew");
    }
  }
}

TEST_F(ProblemBuilders, StateThresholdsFollowTheCurvature) {
  auto problem = makeProblem("gnss-odo", ProblemOptions{reg_.registry.create("cauchy").value()});
  const EpochPlan plan = problem->plan(epochs_[0]);
  const auto& x = plan.request.variables.front();
  EXPECT_EQ(x.key, plan.state_key);
  ASSERT_EQ(x.relinearize_threshold.size(), 6);
  EXPECT_DOUBLE_EQ(x.relinearize_threshold[0], relinearization::kPosition);
  EXPECT_DOUBLE_EQ(x.relinearize_threshold[3], relinearization::kHeading);
  // One static ISB (GLONASS) with the problem's N(0, 10²) prior.
  int statics = 0;
  for (const auto& v : plan.request.variables) statics += v.is_static;
  EXPECT_EQ(statics, 1);
}

TEST_F(ProblemBuilders, RejectedEpochIsForgotten) {
  for (const std::string name : {"gnss-cv", "gnss-odo"}) {
    auto problem = makeProblem(name, ProblemOptions{reg_.registry.create("l2").value()});
    auto smoother = makeIncrementalSmoother({}).value();
    EpochPlan p0 = problem->plan(epochs_[0]);
    UpdateResult r0 = smoother->update(p0.request);
    ASSERT_TRUE(r0.ok()) << r0.message;
    problem->accept(p0, r0, *smoother);
    EpochPlan p1 = problem->plan(epochs_[1]);
    problem->reject(p1, epochs_[1]);  // as if the smoother had refused it
    EpochPlan p2 = problem->plan(epochs_[2]);
    UpdateResult r2 = smoother->update(p2.request);
    ASSERT_TRUE(r2.ok()) << name << ": " << r2.message;  // links to epoch 0, not the rejected 1
    problem->accept(p2, r2, *smoother);
    EXPECT_LT((problem->position(r2.newest_estimate) - problem->position(r0.newest_estimate)).norm(), 100.0);
  }
}

}  // namespace
}  // namespace fixlag::gnss
