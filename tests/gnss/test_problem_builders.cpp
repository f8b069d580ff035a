// The problem builders on their own: the clock-jump detector, the requests
// they build (variables, thresholds, switch variables), and that a rejected
// epoch leaves the problem able to go on from the last accepted one.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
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
  for (const std::string name : {"gnss-cv", "gnss-odo", "gnss-imu"}) {
    ProblemOptions options{reg_.registry.create("switch").value()};
    options.start_window.duration_s = 0;  // else the first 10 s get skew, without switches
    auto made = makeProblem(name, options);
    ASSERT_TRUE(made.ok()) << made.status().message();
    auto& problem = *made;
    const EpochPlan plan = problem->plan(epochs_[0]);
    EXPECT_FALSE(plan.start_window);
    ASSERT_TRUE(plan.status.ok()) << plan.status.message();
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
  for (const std::string name : {"gnss-cv", "gnss-odo", "gnss-imu"}) {
    auto made = makeProblem(name, ProblemOptions{reg_.registry.create("switch").value()});
    ASSERT_TRUE(made.ok()) << made.status().message();
    auto& problem = *made;
    const EpochPlan plan = problem->plan(epochs_[0]);
    ASSERT_TRUE(plan.status.ok()) << plan.status.message();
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

// The relinearization thresholds are what they claim to be: within a
// threshold of its linearization point each factor on a component stays
// linear to well under its noise, so skipping the relinearization costs
// nothing. Checked on the plan's own factors with their own evaluate().
TEST_F(ProblemBuilders, RelinearizationThresholdsKeepFactorsLinear) {
  for (const std::string name : {"gnss-cv", "gnss-odo", "gnss-imu"}) {
    SCOPED_TRACE(name);
    auto problem = makeProblem(name, ProblemOptions{reg_.registry.create("cauchy").value()}).value();
    const EpochPlan plan = problem->plan(epochs_[0]);
    ASSERT_TRUE(plan.status.ok()) << plan.status.message();
    const NewVariable& x = plan.request.variables.front();
    ASSERT_EQ(x.key, plan.state_key);
    ASSERT_EQ(x.relinearize_threshold.size(), x.initial.size());
    std::map<Key, Eigen::VectorXd> at;
    for (const auto& v : plan.request.variables) at[v.key] = v.initial;
    int checked = 0;
    for (const auto& pm : plan.measurements) {
      const Factor& f = *pm.factor;  // the Gaussian pseudorange factor
      std::vector<Eigen::VectorXd> point;
      for (Key k : f.keys()) point.push_back(at.at(k));
      const auto eval = [&f](const std::vector<Eigen::VectorXd>& p, std::vector<Eigen::MatrixXd>* J) {
        std::vector<const double*> ptr;
        for (const auto& v : p) ptr.push_back(v.data());
        Eigen::VectorXd r(f.residualDim());
        std::vector<Eigen::MatrixXd> jac;
        if (J)
          for (const auto& v : p) jac.emplace_back(f.residualDim(), v.size());
        EXPECT_TRUE(f.evaluate(ptr, r, jac));
        if (J) *J = jac;
        Eigen::VectorXd e = r;
        f.noise().whiten(e);
        return e;
      };
      std::vector<Eigen::MatrixXd> J;
      const Eigen::VectorXd e0 = eval(point, &J);
      for (int c = 0; c < x.initial.size(); ++c) {
        std::vector<Eigen::VectorXd> moved = point;
        moved[0][c] += x.relinearize_threshold[c];  // keys()[0] is the epoch state
        Eigen::VectorXd step = Eigen::VectorXd::Zero(x.initial.size());
        step[c] = x.relinearize_threshold[c];
        Eigen::VectorXd linear = J[0] * step;
        f.noise().whiten(linear);
        // Linearization error in units of σ.
        EXPECT_LT(std::abs((eval(moved, nullptr) - e0 - linear)[0]), 1e-3) << "component " << c;
        ++checked;
      }
    }
    EXPECT_GT(checked, 0);
  }
  // One static ISB (GLONASS) on gnss-odo, with the problem's N(0, 10²) prior.
  auto odo = makeProblem("gnss-odo", ProblemOptions{reg_.registry.create("cauchy").value()}).value();
  const EpochPlan plan = odo->plan(epochs_[0]);
  int statics = 0;
  for (const auto& v : plan.request.variables) statics += v.is_static;
  EXPECT_EQ(statics, 1);
}

// Data a factor refuses fails the plan (no exception) with the reason, and
// the problem goes on with the next epoch.
TEST_F(ProblemBuilders, RefusedPseudorangeFailsThePlanWithoutThrowing) {
  for (const std::string name : {"gnss-cv", "gnss-odo", "gnss-imu"}) {
    SCOPED_TRACE(name);
    auto problem = makeProblem(name, ProblemOptions{reg_.registry.create("cauchy").value()}).value();
    auto smoother = makeIncrementalSmoother({}).value();
    EpochPlan p0 = problem->plan(epochs_[0]);
    ASSERT_TRUE(p0.status.ok()) << p0.status.message();
    UpdateResult r0 = smoother->update(p0.request);
    ASSERT_TRUE(r0.ok()) << r0.message;
    problem->accept(p0, r0, *smoother);

    Epoch bad = epochs_[1];
    bad.pseudoranges.back().variance = -1.0;
    const EpochPlan p1 = problem->plan(bad);
    ASSERT_FALSE(p1.status.ok());
    EXPECT_EQ(p1.status.message().rfind("could not build the epoch: ", 0), 0u) << p1.status.message();
    EXPECT_NE(p1.status.message().find("variance"), std::string::npos) << p1.status.message();
    EXPECT_TRUE(p1.request.factors.empty());
    EXPECT_TRUE(p1.request.variables.empty());
    EXPECT_TRUE(p1.measurements.empty());
    problem->reject(p1, bad);

    EpochPlan p2 = problem->plan(epochs_[2]);
    ASSERT_TRUE(p2.status.ok()) << p2.status.message();
    EXPECT_TRUE(smoother->update(p2.request).ok());
  }
}

TEST_F(ProblemBuilders, TimeNotAfterThePreviousEpochIsRefused) {
  auto problem = makeProblem("gnss-cv", ProblemOptions{reg_.registry.create("l2").value()}).value();
  auto smoother = makeIncrementalSmoother({}).value();
  EpochPlan p0 = problem->plan(epochs_[1]);
  UpdateResult r0 = smoother->update(p0.request);
  ASSERT_TRUE(r0.ok()) << r0.message;
  problem->accept(p0, r0, *smoother);
  const EpochPlan p1 = problem->plan(epochs_[0]);  // earlier than the accepted one
  EXPECT_EQ(p1.status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(p1.status.message(), "epoch time not after the previous epoch");
  EXPECT_TRUE(p1.request.factors.empty());
}

TEST(MakeProblem, UnknownNameAndInvalidOptionsSayWhatToChange) {
  const auto unknown = makeProblem("gnss-ins", ProblemOptions{});
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().code(), StatusCode::kNotFound);
  EXPECT_NE(unknown.status().message().find("gnss-cv, gnss-odo or gnss-imu"), std::string::npos);

  ProblemOptions o;
  o.lock_in.leave_share = 0.95;  // above enter_share 0.88
  for (const std::string name : {"gnss-cv", "gnss-odo", "gnss-imu"}) {
    const auto made = makeProblem(name, o);
    ASSERT_FALSE(made.ok());
    EXPECT_EQ(made.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(made.status().message().find("leave_share <= enter_share"), std::string::npos)
        << made.status().message();
  }
  o = ProblemOptions{};
  o.start_window.duration_s = -1;
  EXPECT_NE(makeProblem("gnss-cv", o).status().message().find("duration_s"), std::string::npos);
  o = ProblemOptions{};
  o.imu.zupt_window_s = 0;
  EXPECT_NE(makeProblem("gnss-imu", o).status().message().find("zupt_window_s"), std::string::npos);
  o = ProblemOptions{};
  o.imu.stream.noise.gyro_bias_walk = -1;
  EXPECT_NE(makeProblem("gnss-imu", o).status().message().find("gyro_bias_walk"), std::string::npos);
  EXPECT_TRUE(makeProblem("gnss-cv", ProblemOptions{}).ok());
  EXPECT_TRUE(makeProblem("gnss-imu", ProblemOptions{}).ok());
}

TEST_F(ProblemBuilders, RejectedEpochIsForgotten) {
  for (const std::string name : {"gnss-cv", "gnss-odo", "gnss-imu"}) {
    auto problem = makeProblem(name, ProblemOptions{reg_.registry.create("l2").value()}).value();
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
