#include "fixlag/gnss/gnss_odo_problem.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "fixlag/factors/clock_factor.hpp"
#include "fixlag/common/geodesy.hpp"
#include "fixlag/factors/odometry_factor.hpp"
#include "fixlag/factors/prior_factor.hpp"
#include "fixlag/factors/yaw_rate_factor.hpp"
#include "fixlag/gnss/backsubstitution.hpp"
#include "fixlag/gnss/relinearization.hpp"
#include "gnss_problem_base.hpp"

namespace fixlag::gnss {
namespace {

constexpr GnssStateLayout kLayout = GnssStateLayout::odometry(1);
constexpr double kIsbPriorSigma = 10.0;

/// Body velocity and turn rate over one step, with variances.
struct OdometryStep {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_variance = Eigen::Vector3d::Constant(30.0 * 30.0);
  double yaw_rate = 0;
  double yaw_rate_variance = 3.0 * 3.0;
};

OdometryStep average(const std::vector<OdometryRecord>& records) {
  OdometryStep s;
  s.velocity.setZero();
  s.velocity_variance.setZero();
  s.yaw_rate_variance = 0;
  for (const auto& r : records) {
    s.velocity += Eigen::Vector3d(r.velocity[0], r.velocity[1], r.velocity[2]);
    s.velocity_variance += Eigen::Vector3d(r.variances[0], r.variances[1], r.variances[2]);
    s.yaw_rate += r.turn_rate[2];
    s.yaw_rate_variance += r.variances[5];
  }
  const double n = static_cast<double>(records.size());
  s.velocity /= n;
  s.velocity_variance /= n;
  s.yaw_rate /= n;
  s.yaw_rate_variance /= n;
  return s;
}

class GnssOdoProblem final : public GnssProblemBase {
 public:
  explicit GnssOdoProblem(const ProblemOptions& options)
      : GnssProblemBase(options, options.lock_in.fix_distance_m) {}

  std::string name() const override { return "gnss-odo"; }
  Eigen::Vector3d position(const Eigen::VectorXd& x) const override { return x.head<3>(); }
  double clock(const Eigen::VectorXd& x) const override { return x[odo_state::kClock]; }

  EpochPlan planEpoch(const Epoch& epoch) noexcept override {
    EpochPlan plan;
    plan.time = epoch.time;
    registerConstellations(epoch);
    plan.state_key = symbol('x', epoch_counter_++);
    pending_isb_.clear();
    if (!last_state_) return first(epoch, plan);

    const double dt = epoch.time - last_time_;
    if (!(dt > 0)) {
      return refuse(plan, Status::invalidArgument("epoch time not after the previous epoch"));
    }
    std::vector<OdometryRecord> records = pending_odometry_;
    records.insert(records.end(), epoch.odometry.begin(), epoch.odometry.end());
    OdometryStep step;
    if (!records.empty()) step = average(records);
    else if (last_odometry_) step = *last_odometry_;
    planned_records_ = std::move(records);

    const Eigen::VectorXd& prev = *last_state_;
    Eigen::VectorXd x = prev;
    const double psi = prev[odo_state::kHeading];
    x.head<3>() += dt * ecef_to_enu_.transpose() * (OdometryFactor::enuToBody(psi).transpose() * step.velocity);
    x[odo_state::kHeading] += dt * step.yaw_rate;
    x[odo_state::kClock] += dt * prev[odo_state::kDrift];
    const ClockJumpCheck jump = checkClock(epoch, x.head<3>(), x[odo_state::kClock], knownIsbs(isb_keys_, isb_values_), plan);
    ClockNoise clock_noise;
    if (jump.discontinuity) {
      x[odo_state::kClock] += jump.remaining_m;
      clock_noise.q_bias = 1e10 / dt;
    }
    addState(plan, x);
    const Key a = last_key_, b = plan.state_key;
    plan.request.addFactor(std::make_shared<OdometryFactor>(a, b, kLayout, ecef_to_enu_, dt, step.velocity,
                                                            step.velocity_variance));
    plan.request.addFactor(std::make_shared<YawRateFactor>(a, b, kLayout, dt, step.yaw_rate, step.yaw_rate_variance));
    plan.request.addFactor(std::make_shared<ClockFactor>(a, b, kLayout, dt, clock_noise));
    addNewIsbs(epoch, plan, x.head<3>(), x[odo_state::kClock]);
    sampleGuardFix(epoch, plan);
    if (Status added = addMeasurements(epoch, plan); !added.ok()) return refuse(plan, std::move(added));
    return plan;
  }

  void accept(const EpochPlan& plan, const UpdateResult& result, const Smoother& smoother) override {
    acceptPolicies(plan, result, smoother);
    if (result.newest == plan.state_key) last_state_ = result.newest_estimate;
    else if (auto v = smoother.estimate(plan.state_key)) last_state_ = *v;
    last_key_ = plan.state_key;
    last_time_ = plan.time;
    if (pending_frame_) ecef_to_enu_ = *pending_frame_;
    pending_frame_.reset();
    // Held for later steps without odometry; only a measured step replaces it.
    if (!planned_records_.empty()) last_odometry_ = average(planned_records_);
    planned_records_.clear();
    pending_odometry_.clear();
    isb_keys_.resize(numSlots(), 0);
    isb_values_.resize(numSlots(), 0.0);
    for (const auto& [slot, key] : pending_isb_) isb_keys_[slot] = key;
    for (int c = 0; c < numSlots(); ++c)
      if (isb_keys_[c] != 0)
        if (auto v = smoother.estimate(isb_keys_[c])) isb_values_[c] = (*v)[0];
  }

  void reject(const EpochPlan&, const Epoch& epoch) override {
    // The epoch's odometry still belongs to the step from the last accepted epoch.
    pending_odometry_.insert(pending_odometry_.end(), epoch.odometry.begin(), epoch.odometry.end());
    pending_frame_.reset();
    planned_records_.clear();
    pending_isb_.clear();
  }

 private:
  EpochPlan& first(const Epoch& epoch, EpochPlan& plan) {
    const SingleEpochFix fix = solveFix(epoch);
    if (!fix.ok()) {
      return refuse(plan, Status::numerical("no initial single-epoch fix yet (" + toString(fix.status) + ")"));
    }
    pending_frame_ = ecefToEnuRotation(fix.position);
    planned_records_ = pending_odometry_;
    planned_records_.insert(planned_records_.end(), epoch.odometry.begin(), epoch.odometry.end());
    Eigen::VectorXd x(odo_state::kDim);
    x << fix.position, 0.0, fix.clock, 0.0;  // ψ_0 = 0 (σ = π): no causal heading at epoch 0
    addState(plan, x);
    Eigen::VectorXd sigma(odo_state::kDim);
    sigma << 100, 100, 100, std::numbers::pi, 1000, 100;
    plan.request.addFactor(std::make_shared<PriorFactor>(plan.state_key, x, NoiseModel::diagonal(sigma)));
    plan.clock_correction_m = clock_correction_;
    addNewIsbs(epoch, plan, fix.position, fix.clock);
    if (Status added = addMeasurements(epoch, plan); !added.ok()) return refuse(plan, std::move(added));
    return plan;
  }

  void addState(EpochPlan& plan, const Eigen::VectorXd& x) {
    plan.request.addVector(plan.state_key, x, plan.time);
    Eigen::VectorXd thr(odo_state::kDim);
    thr << Eigen::Vector3d::Constant(relinearization::kPosition), relinearization::kHeading,
        relinearization::kLinear, relinearization::kLinear;
    plan.request.variables.back().relinearize_threshold = thr;
    Eigen::VectorXd wf(odo_state::kDim);
    wf << Eigen::Vector3d::Constant(backsubstitution::kPosition), backsubstitution::kHeading, backsubstitution::kClock,
        backsubstitution::kDrift;
    plan.request.variables.back().wildfire_threshold = wf;
  }

  /// Static ISB variables for constellations seen for the first time.
  void addNewIsbs(const Epoch& epoch, EpochPlan& plan, const Eigen::Vector3d& p, double b) {
    for (const auto& m : epoch.pseudoranges) {
      const int slot = slotOf(static_cast<int>(m.system));
      if (slot < 0 || hasIsb(slot)) continue;
      const Key key = symbol('j', static_cast<std::uint64_t>(slot));
      // Initial value from the data (linear factor: only a starting point);
      // the prior is the problem's N(0, 10²).
      const double guess = isbGuess(epoch, static_cast<int>(m.system), p, b, plan.clock_correction_m);
      plan.request.addStatic(key, VariableType::vector(1), Eigen::VectorXd::Constant(1, guess));
      plan.request.variables.back().relinearize_threshold = Eigen::VectorXd::Constant(1, relinearization::kLinear);
      plan.request.variables.back().wildfire_threshold = Eigen::VectorXd::Constant(1, backsubstitution::kClock);
      plan.request.addFactor(std::make_shared<PriorFactor>(key, Eigen::VectorXd::Zero(1),
                                                           NoiseModel::isotropic(1, kIsbPriorSigma)));
      pending_isb_.emplace_back(slot, key);
    }
  }
  bool hasIsb(int slot) const {
    if (slot < static_cast<int>(isb_keys_.size()) && isb_keys_[slot] != 0) return true;
    for (const auto& [s, k] : pending_isb_)
      if (s == slot) return true;
    return false;
  }
  Key isbKey(int slot) const {
    if (slot < static_cast<int>(isb_keys_.size()) && isb_keys_[slot] != 0) return isb_keys_[slot];
    for (const auto& [s, k] : pending_isb_)
      if (s == slot) return k;
    return 0;
  }
  /// Stops at the first pseudorange refused.
  Status addMeasurements(const Epoch& epoch, EpochPlan& plan) {
    for (const auto& m : epoch.pseudoranges) {
      const int slot = slotOf(static_cast<int>(m.system));
      Status added;
      if (slot == -1) added = addPseudorange(plan, m, plan.clock_correction_m, plan.state_key, 0, kLayout);
      else if (slot >= 0) added = addPseudorange(plan, m, plan.clock_correction_m, plan.state_key, isbKey(slot), kLayout);
      if (!added.ok()) return added;
    }
    return Status::success();
  }

  std::optional<Eigen::VectorXd> last_state_;
  Key last_key_ = 0;
  double last_time_ = 0;
  Eigen::Matrix3d ecef_to_enu_ = Eigen::Matrix3d::Identity();
  std::optional<Eigen::Matrix3d> pending_frame_;
  std::vector<OdometryRecord> pending_odometry_;  ///< from rejected epochs since the last accepted
  std::vector<OdometryRecord> planned_records_;   ///< the step of the pending plan
  std::optional<OdometryStep> last_odometry_;
  std::vector<Key> isb_keys_;
  std::vector<double> isb_values_;
  std::vector<std::pair<int, Key>> pending_isb_;
};

}  // namespace

Result<std::unique_ptr<Problem>> makeGnssOdoProblem(const ProblemOptions& options) {
  if (Status valid = options.validate(); !valid.ok()) return valid.withContext("gnss-odo options");
  return std::unique_ptr<Problem>(std::make_unique<GnssOdoProblem>(options));
}

}  // namespace fixlag::gnss
