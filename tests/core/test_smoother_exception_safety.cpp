// Nothing that throws inside an update leaves a trace. Two smoothers get the
// same epochs; one of them first gets each epoch with a failure injected:
// the n-th heap allocation of the update throws std::bad_alloc, for every n
// up to the update's last allocation (so every step fails once: adding,
// linearizing, eliminating, back-substituting, the covariance, the
// marginalization), or a factor's or a kernel's code throws at the step
// where it runs. Each failed update must report kInternalError and leave the
// window bit for bit as it was (estimates, linearization points, sizes, the
// newest covariance); the epoch then goes in, and the two smoothers must
// agree bit for bit (allocation failures on the incremental smoother; see
// below). This binary replaces the global operator new
// (replaced_operator_new.hpp) to inject the failures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>
#include <random>
#include <stdexcept>

#include "../support/replaced_operator_new.hpp"
#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

// Where a factor's or kernel's code throws when armed.
enum class Throw { kNever, kLinearize, kAtEstimate, kKernel };

struct Trap {
  Throw where = Throw::kNever;
};

// Cauchy with scale 1 (redescending: re-weighting happens); throws from
// weight() when its trap says so.
class TrappedCauchy final : public RobustKernel {
 public:
  explicit TrappedCauchy(std::shared_ptr<Trap> trap) : trap_(std::move(trap)) {}
  double rho(double e) const override { return 0.5 * std::log1p(e * e); }
  double derivative(double e) const override { return e / (1 + e * e); }
  double weight(double e) const override {
    if (trap_->where == Throw::kKernel) throw std::runtime_error("kernel trap");
    return 1 / (1 + e * e);
  }
  std::string name() const override { return "trapped-cauchy"; }

 private:
  std::shared_ptr<Trap> trap_;
};

// A range factor that throws when linearized (Jacobians asked) or when
// evaluated at the estimate (no Jacobians: re-weighting, factor states,
// marginalization), as its trap says.
class TrappedRange final : public Factor {
 public:
  TrappedRange(Key key, Eigen::Vector2d beacon, double range, double sigma, RobustKernelPtr kernel,
               std::shared_ptr<Trap> trap)
      : Factor({key}, NoiseModel::isotropic(1, sigma), std::move(kernel)),
        inner_(key, beacon, range, sigma),
        trap_(std::move(trap)) {}
  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> r,
                std::span<Eigen::MatrixXd> J) const override {
    if (trap_->where == Throw::kLinearize && !J.empty()) throw std::runtime_error("linearize trap");
    if (trap_->where == Throw::kAtEstimate && J.empty()) throw std::runtime_error("estimate trap");
    return inner_.evaluate(x, r, J);
  }

 private:
  test::RangeFactor inner_;
  std::shared_ptr<Trap> trap_;
};

struct Snapshot {
  Values estimates, theta;
  std::size_t variables = 0, factors = 0;
  Eigen::MatrixXd newest_covariance;
};

Snapshot snapshot(const Smoother& s, Key newest) {
  Snapshot out{s.estimates(), s.linearizationPoint(), s.numVariables(), s.numFactors(), {}};
  if (auto c = s.marginalCovariance(newest)) out.newest_covariance = *c;
  return out;
}

void expectSame(const Snapshot& a, const Snapshot& b, const std::string& where) {
  ASSERT_EQ(a.variables, b.variables) << where;
  ASSERT_EQ(a.factors, b.factors) << where;
  ASSERT_EQ(a.estimates.size(), b.estimates.size()) << where;
  for (const auto& [k, e] : a.estimates.entries()) {
    ASSERT_TRUE(b.estimates.contains(k)) << where << " " << keyToString(k);
    ASSERT_EQ(b.estimates.at(k), e.value) << where << " estimate of " << keyToString(k);
    ASSERT_EQ(b.theta.at(k), a.theta.at(k)) << where << " linearization point of " << keyToString(k);
  }
  ASSERT_EQ(a.newest_covariance, b.newest_covariance) << where;
}

// One epoch of a 2-D constant-velocity target ranged from five beacons,
// every seventh epoch with one range off by 3 m (weights move).
class Scenario {
 public:
  explicit Scenario(std::shared_ptr<Trap> trap) : trap_(std::move(trap)), F_(test::cvTransition(2, 1.0)) {}
  /// The trap of the factors of the epochs to come.
  void setTrap(std::shared_ptr<Trap> trap) { trap_ = std::move(trap); }

  UpdateRequest next(int k) {
    const Key key = symbol('x', static_cast<std::uint64_t>(k));
    if (k > 0) truth_ = F_ * truth_ + Eigen::Vector4d(0, 0, 0.3 * n01_(rng_), 0.3 * n01_(rng_));
    UpdateRequest req;
    Eigen::VectorXd initial = truth_ + Eigen::Vector4d(0.7, -0.5, 0.1, 0.1);
    req.addVector(key, initial, k * 1.0);
    if (k == 0)
      req.addFactor(std::make_shared<test::PriorFactor>(key, truth_, NoiseModel::isotropic(4, 2.0)));
    else
      req.addFactor(
          std::make_shared<test::CvFactor>(symbol('x', static_cast<std::uint64_t>(k - 1)), key, 2, 1.0, 0.05));
    const auto kernel = std::make_shared<const TrappedCauchy>(trap_);
    for (std::size_t i = 0; i < beacons_.size(); ++i) {
      const double fault = (k % 7 == 3 && i == static_cast<std::size_t>(k) % beacons_.size()) ? 3.0 : 0.0;
      const double range = (truth_.head<2>() - beacons_[i]).norm() + 0.3 * n01_(rng_) + fault;
      req.addFactor(std::make_shared<TrappedRange>(key, beacons_[i], range, 0.3, kernel, trap_));
    }
    return req;
  }

 private:
  std::shared_ptr<Trap> trap_;
  Eigen::MatrixXd F_;
  Eigen::Vector4d truth_{20, 30, 1.5, 0.8};
  std::vector<Eigen::Vector2d> beacons_{{0, 0}, {100, 0}, {0, 80}, {90, 100}, {50, -40}};
  std::mt19937 rng_{11};
  std::normal_distribution<double> n01_;
};

SmootherOptions scenarioOptions() {
  SmootherOptions opt;
  opt.lag = 5.0;  // something leaves the window at every update
  opt.relinearize_threshold = 0.01;
  opt.reweight_threshold = 0.05;
  opt.iterations = 2;
  return opt;
}

class SmootherExceptionSafety : public ::testing::TestWithParam<test::SmootherFactory> {};

// The incremental smoother only: the batch one (a reference for tests) goes
// through Eigen's SparseMatrix, whose copy constructor leaks what it
// allocated when a later allocation inside it throws (LeakSanitizer sees
// it); its state stays right, which the factor and kernel cases below check.
TEST(SmootherExceptionSafetyIncremental, EveryAllocationOfAnUpdateMayFail) {
  auto trap = std::make_shared<Trap>();
  auto a = test::incrementalFactory().make(scenarioOptions());
  auto b = test::incrementalFactory().make(scenarioOptions());
  Scenario scenario(trap);
  long injected = 0;
  for (int k = 0; k < 40; ++k) {
    const UpdateRequest req = scenario.next(k);
    if (k % 4 == 3) {
      const Key newest = symbol('x', static_cast<std::uint64_t>(k - 1));
      const Snapshot before = snapshot(*a, newest);
      for (long n = 1;; ++n) {
        test::g_countdown = n;
        const UpdateResult r = a->update(req);
        const bool hit = test::g_countdown == 0;
        test::g_countdown = 0;
        if (!hit) {  // the update made fewer than n allocations and went in
          ASSERT_TRUE(r.ok()) << "epoch " << k << ": " << r.message;
          break;
        }
        ++injected;
        ASSERT_EQ(r.status, UpdateStatus::kInternalError) << "epoch " << k << " allocation " << n;
        expectSame(before, snapshot(*a, newest), "epoch " + std::to_string(k) + " allocation " + std::to_string(n));
        if (HasFatalFailure()) return;
      }
    } else {
      ASSERT_TRUE(a->update(req).ok()) << "epoch " << k;
    }
    ASSERT_TRUE(b->update(req).ok()) << "epoch " << k;
    expectSame(snapshot(*b, symbol('x', k)), snapshot(*a, symbol('x', k)), "epoch " + std::to_string(k));
    if (HasFatalFailure()) return;
  }
  // Every epoch's update allocates (at least the result's vectors).
  EXPECT_GT(injected, 10 * 4);
}

TEST_P(SmootherExceptionSafety, AThrowingFactorOrKernelLeavesNoTrace) {
  auto trap = std::make_shared<Trap>();
  auto a = GetParam().make(scenarioOptions());
  auto b = GetParam().make(scenarioOptions());
  Scenario scenario(trap);
  const Throw stages[] = {Throw::kLinearize, Throw::kAtEstimate, Throw::kKernel};
  int refused = 0;
  for (int k = 0; k < 40; ++k) {
    const UpdateRequest req = scenario.next(k);
    if (k >= 6 && k % 2 == 0) {
      const Key newest = symbol('x', static_cast<std::uint64_t>(k - 1));
      const Snapshot before = snapshot(*a, newest);
      trap->where = stages[(k / 2) % 3];
      const UpdateResult r = a->update(req);
      trap->where = Throw::kNever;
      // Every stage runs the trapped code at some update: linearizing the
      // new ranges, evaluating them at the estimate (re-weighting; the
      // leaving ones when marginalized), their kernel's weight.
      ASSERT_FALSE(r.ok()) << "epoch " << k;
      ASSERT_EQ(r.status, UpdateStatus::kInternalError) << "epoch " << k << ": " << r.message;
      EXPECT_NE(r.message.find("trap"), std::string::npos) << r.message;
      ++refused;
      expectSame(before, snapshot(*a, newest), "epoch " + std::to_string(k));
      if (HasFatalFailure()) return;
    }
    const UpdateResult ra = a->update(req);
    ASSERT_TRUE(ra.ok()) << "epoch " << k << ": " << ra.message;
    ASSERT_TRUE(b->update(req).ok()) << "epoch " << k;
    expectSame(snapshot(*b, symbol('x', k)), snapshot(*a, symbol('x', k)), "epoch " + std::to_string(k));
    if (HasFatalFailure()) return;
  }
  EXPECT_EQ(refused, 17);
}

// A trap armed only while the oldest epoch leaves: its ranges are
// evaluated at the estimate only when marginalized (their own epochs are
// long past the linearization of new factors).
TEST_P(SmootherExceptionSafety, AFactorThatThrowsWhileMarginalizedLeavesNoTrace) {
  auto trap = std::make_shared<Trap>();
  auto quiet = std::make_shared<Trap>();
  SmootherOptions opt = scenarioOptions();
  auto a = GetParam().make(opt);
  auto b = GetParam().make(opt);
  Scenario scenario(trap);
  // Epoch 0 holds trapped ranges; later epochs do not.
  for (int k = 0; k < 12; ++k) {
    const UpdateRequest ra = scenario.next(k);
    if (k == 0) scenario.setTrap(quiet);
    const Key newest = symbol('x', static_cast<std::uint64_t>(k > 0 ? k - 1 : 0));
    const bool leaves = k * 1.0 - opt.lag > 0.0;  // epoch 0 (t = 0) leaves once t_k − lag > 0
    if (leaves && a->contains(symbol('x', 0))) {
      const Snapshot before = snapshot(*a, newest);
      trap->where = Throw::kAtEstimate;
      const UpdateResult r = a->update(ra);
      trap->where = Throw::kNever;
      ASSERT_EQ(r.status, UpdateStatus::kInternalError) << "epoch " << k << ": " << r.message;
      expectSame(before, snapshot(*a, newest), "epoch " + std::to_string(k));
      ASSERT_TRUE(a->contains(symbol('x', 0)));
    }
    ASSERT_TRUE(a->update(ra).ok()) << "epoch " << k;
    ASSERT_TRUE(b->update(ra).ok()) << "epoch " << k;
    expectSame(snapshot(*b, symbol('x', k)), snapshot(*a, symbol('x', k)), "epoch " + std::to_string(k));
    if (HasFatalFailure()) return;
  }
  EXPECT_FALSE(a->contains(symbol('x', 0)));
}

INSTANTIATE_TEST_SUITE_P(Smoothers, SmootherExceptionSafety,
                         ::testing::Values(test::incrementalFactory(), test::batchFactory()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace fixlag
