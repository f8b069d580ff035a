#include "fixlag/gnss/gnss_cv_problem.hpp"

#include <cmath>
#include <limits>

#include "fixlag/factors/constant_velocity_factor.hpp"
#include "fixlag/factors/prior_factor.hpp"
#include "fixlag/factors/random_walk_factor.hpp"
#include "fixlag/gnss/backsubstitution.hpp"
#include "fixlag/gnss/relinearization.hpp"
#include "gnss_problem_base.hpp"

namespace fixlag::gnss {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The epoch state without ISBs, and the same with a separate 1-D ISB variable
// (PseudorangeFactor's two-key form reads component 0 of that variable).
constexpr GnssStateLayout kMotionLayout = GnssStateLayout::constantVelocity(0);
constexpr GnssStateLayout kRangeLayout{cv_state::dim(0), cv_state::kPosition, cv_state::kVelocity, -1,
                                       cv_state::kClock, cv_state::kDrift, -1, 1};

class GnssCvProblem final : public GnssProblemBase {
 public:
  // Without odometry, a symmetric kernel's estimate is little better than
  // the fixes the guard compares it with, so its guard distance is shorter.
  explicit GnssCvProblem(const ProblemOptions& options)
      : GnssProblemBase(options, options.kernel.kernel && options.kernel.kernel->isSigned()
                                     ? options.lock_in.fix_distance_m
                                     : options.lock_in.cv_fix_distance_m) {}

  std::string name() const override { return "gnss-cv"; }
  Eigen::Vector3d position(const Eigen::VectorXd& x) const override { return x.head<3>(); }
  double clock(const Eigen::VectorXd& x) const override { return x[cv_state::kClock]; }

  EpochPlan planEpoch(const Epoch& epoch) noexcept override {
    EpochPlan plan;
    plan.time = epoch.time;
    registerConstellations(epoch);
    const std::uint64_t index = epoch_counter_++;
    plan.state_key = symbol('x', index);
    if (!last_state_) return first(epoch, plan);

    const double dt = epoch.time - last_time_;
    if (!(dt > 0)) {
      return refuse(plan, Status::invalidArgument("epoch time not after the previous epoch"));
    }
    const Eigen::VectorXd& prev = *last_state_;
    Eigen::VectorXd x = prev;
    x.head<3>() += dt * prev.segment<3>(cv_state::kVelocity);
    x[cv_state::kClock] += dt * prev[cv_state::kDrift];
    const ClockJumpCheck jump = checkClock(epoch, x.head<3>(), x[cv_state::kClock], knownIsbs(isbs_.keys, isbs_.values), plan);
    ConstantVelocityNoise noise;
    if (jump.discontinuity) {
      // Not a whole-ms jump: let this step's clock move freely.
      x[cv_state::kClock] += jump.remaining_m;
      noise.clock.q_bias = 1e10 / dt;
    }
    addState(plan, x);
    plan.request.addFactor(std::make_shared<ConstantVelocityFactor>(last_key_, plan.state_key, kMotionLayout, dt, noise));

    planIsbs(epoch, plan, x.head<3>(), x[cv_state::kClock], isbs_);
    sampleGuardFix(epoch, plan);
    if (Status added = addEpochPseudoranges(epoch, plan, isbs_, kRangeLayout); !added.ok()) return refuse(plan, std::move(added));
    return plan;
  }

  void accept(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother) override {
    acceptPolicies(plan, result, smoother);
    if (result.newest == plan.state_key) {
      last_state_ = result.newest_estimate;
    } else {
      last_state_ = smoother.estimate(plan.state_key).value_or(Eigen::VectorXd());
    }
    last_key_ = plan.state_key;
    last_time_ = plan.time;
    acceptIsbs(plan, smoother, isbs_);
  }

  void reject(const EpochPlan&, const Epoch&) override { isbs_.pending.clear(); }

 private:
  EpochPlan& first(const Epoch& epoch, EpochPlan& plan) {
    const SingleEpochFix fix = solveFix(epoch);
    if (!fix.ok()) {
      return refuse(plan, Status::numerical("no initial single-epoch fix yet (" + toString(fix.status) + ")"));
    }
    Eigen::VectorXd x = Eigen::VectorXd::Zero(cv_state::dim(0));
    x.head<3>() = fix.position;
    x[cv_state::kClock] = fix.clock;
    addState(plan, x);
    Eigen::VectorXd sigma(cv_state::dim(0));
    sigma << 100, 100, 100, 10, 10, 10, 1000, 100;
    plan.request.addFactor(std::make_shared<PriorFactor>(plan.state_key, x, NoiseModel::diagonal(sigma)));
    plan.clock_correction_m = clock_correction_;
    planFirstIsbs(epoch, plan, fix, isbs_);
    if (Status added = addEpochPseudoranges(epoch, plan, isbs_, kRangeLayout); !added.ok()) return refuse(plan, std::move(added));
    return plan;
  }

  void addState(EpochPlan& plan, const Eigen::VectorXd& x) {
    plan.request.addVector(plan.state_key, x, plan.time);
    Eigen::VectorXd thr(cv_state::dim(0));
    thr << Eigen::Vector3d::Constant(relinearization::kPosition), Eigen::Vector3d::Constant(relinearization::kLinear),
        relinearization::kLinear, relinearization::kLinear;
    plan.request.variables.back().relinearize_threshold = thr;
    Eigen::VectorXd wf(cv_state::dim(0));
    wf << Eigen::Vector3d::Constant(backsubstitution::kPosition), Eigen::Vector3d::Constant(backsubstitution::kVelocity),
        backsubstitution::kClock, backsubstitution::kDrift;
    plan.request.variables.back().wildfire_threshold = wf;
  }

  std::optional<Eigen::VectorXd> last_state_;
  Key last_key_ = 0;
  double last_time_ = 0;
  IsbChain isbs_;
};

}  // namespace

Result<std::unique_ptr<Problem>> makeGnssCvProblem(const ProblemOptions& options) {
  if (Status valid = options.validate(); !valid.ok()) return valid.withContext("gnss-cv options");
  return std::unique_ptr<Problem>(std::make_unique<GnssCvProblem>(options));
}

}  // namespace fixlag::gnss
