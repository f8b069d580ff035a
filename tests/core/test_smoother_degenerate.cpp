// Bad requests and degenerate systems: reported by status, never thrown, and
// the smoother is left exactly as it was so that the next update works.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "fixlag/core/batch_solver.hpp"
#include "smoother_factory.hpp"
#include "test_factors.hpp"

namespace fixlag {
namespace {

constexpr int kLag = 3;

Key x(int k) { return symbol('x', static_cast<std::uint64_t>(k)); }

class SmootherDegenerate : public ::testing::TestWithParam<test::SmootherFactory> {
 protected:
  std::unique_ptr<Smoother> make(DegeneracyPolicy policy = DegeneracyPolicy::kError) {
    SmootherOptions opt;
    opt.lag = kLag;
    opt.wildfire_threshold = 0;
    opt.degeneracy_policy = policy;
    return GetParam().make(opt);
  }
  // One epoch of the linear chain (1D position + velocity).
  UpdateRequest epoch(int k) {
    UpdateRequest req;
    req.addVector(x(k), Eigen::Vector2d(k + 0.3, 0.8), k);
    if (k == 0)
      req.addFactor(std::make_shared<test::PriorFactor>(x(0), Eigen::Vector2d(0, 1), NoiseModel::isotropic(2, 1.0)));
    else
      req.addFactor(std::make_shared<test::CvFactor>(x(k - 1), x(k), 1, 1.0, 0.1));
    req.addFactor(std::make_shared<test::PositionFactor>(x(k), Eigen::VectorXd::Constant(1, k + 0.05 * (k % 2)), 0.5));
    return req;
  }
  // Runs epochs [0, n), keeping every factor for a full-history batch solve.
  void run(Smoother& s, int n) {
    for (int k = next_; k < n; ++k) {
      UpdateRequest req = epoch(k);
      const auto r = s.update(req);
      ASSERT_TRUE(r.ok()) << "epoch " << k << ": " << r.message;
      for (const auto& f : req.factors) all_.push_back(f);
      initial_.insertVector(x(k), req.variables[0].initial);
    }
    next_ = n;
  }
  static void expectSameState(const Smoother& s, const Values& before, std::size_t factors) {
    const Values now = s.estimates();
    ASSERT_EQ(now.size(), before.size());
    for (const auto& [k, e] : before.entries()) {
      ASSERT_TRUE(now.contains(k)) << keyToString(k);
      EXPECT_EQ(now.at(k), e.value) << keyToString(k);
    }
    EXPECT_EQ(s.numFactors(), factors);
  }
  FactorGraph all_;
  Values initial_;
  int next_ = 0;
};

TEST_P(SmootherDegenerate, RankDeficientUpdateIsRefusedAndStateUnchanged) {
  auto s = make();
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 6);
  const Values before = s->estimates();
  const std::size_t nf = s->numFactors();
  // A new 2D variable seen by a single 1D measurement, nothing else.
  const Key lone = symbol('y', 0);
  UpdateRequest bad;
  bad.addVector(lone, Eigen::Vector2d(1, 2), 5.0);
  bad.addFactor(std::make_shared<test::ComponentFactor>(lone, 2, 0, 1.5, 0.1));
  const UpdateResult r = s->update(bad);
  EXPECT_EQ(r.status, UpdateStatus::kRankDeficient) << toString(r.status) << ": " << r.message;
  EXPECT_NE(std::find(r.involved.begin(), r.involved.end(), lone), r.involved.end()) << r.message;
  EXPECT_FALSE(r.message.empty());
  EXPECT_FALSE(s->contains(lone));
  expectSameState(*s, before, nf);
  // The next valid update works.
  run(*s, 7);
  EXPECT_TRUE(s->contains(x(6)));
}

// The rank test judges a pivot against its own variable's information, not
// the clique's largest diagonal: a variable pinned with an information of
// 1e19 (a navigation-grade bias walk) beside the chain's metre-level states
// (information near 1) is well determined and is solved; the same 1e19
// information on a difference only leaves a direction free and is still
// refused.
TEST_P(SmootherDegenerate, TinyVarianceIsSolvedAndAFreeDirectionStillRefused) {
  auto s = make();
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 6);
  const double sigma = std::sqrt(1e-19);  // information 1e19 per component
  const Key z = symbol('z', 0);
  UpdateRequest stiff;
  stiff.addVector(z, Eigen::Vector2d(0.1, 0.2), 5.0);
  // z tied to x(5) by the chain's own motion model (information ~10) and
  // pinned by the 1e19 prior: both in one clique.
  stiff.addFactor(std::make_shared<test::CvFactor>(x(5), z, 1, 1.0, 0.1));
  stiff.addFactor(std::make_shared<test::PriorFactor>(z, Eigen::Vector2d(5.2, 0.9), NoiseModel::isotropic(2, sigma)));
  const UpdateResult r = s->update(stiff);
  ASSERT_TRUE(r.ok()) << toString(r.status) << ": " << r.message;
  // Against a batch Gauss-Newton solve of the same history.
  FactorGraph graph = all_;
  Values values = initial_;
  for (const auto& f : stiff.factors) graph.push_back(f);
  values.insertVector(z, stiff.variables[0].initial);
  // The old rank test (relative to the largest diagonal) would call the
  // batch's clique singular too; its sparse Cholesky already judges d_j
  // against A_jj, so it solves.
  const BatchSolverSummary b = solveBatch(graph, values);
  ASSERT_TRUE(b.success) << b.message;
  EXPECT_NEAR(s->estimate(z)->x(), 5.2, 1e-8);
  EXPECT_NEAR(s->estimate(z)->y(), 0.9, 1e-8);
  EXPECT_TRUE(test::nearRel(*s->estimate(x(5)), values.at(x(5)), 1e-6))
      << s->estimate(x(5))->transpose() << " vs " << values.at(x(5)).transpose();
  const auto cov = s->marginalCovariance(z);
  ASSERT_TRUE(cov.has_value());
  EXPECT_NEAR((*cov)(0, 0), 1e-19, 1e-21);
  run(*s, 7);

  // Two new 2D variables seen only through their difference, at the same
  // 1e19 information: two of the four directions are free.
  const Key a = symbol('a', 0), c = symbol('c', 0);
  UpdateRequest loose;
  loose.addVector(a, Eigen::Vector2d(1, 2), 6.0);
  loose.addVector(c, Eigen::Vector2d(1.5, 2.5), 6.0);
  loose.addFactor(std::make_shared<test::CvFactor>(a, c, 1, 1.0, 1e-19));
  const Values before = s->estimates();
  const std::size_t nf = s->numFactors();
  const UpdateResult bad = s->update(loose);
  EXPECT_EQ(bad.status, UpdateStatus::kRankDeficient) << toString(bad.status) << ": " << bad.message;
  EXPECT_FALSE(s->contains(a));
  EXPECT_FALSE(s->contains(c));
  expectSameState(*s, before, nf);
}

TEST_P(SmootherDegenerate, DampingPolicyAcceptsTheSameUpdate) {
  auto s = make(DegeneracyPolicy::kDamping);
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 6);
  const Key lone = symbol('y', 0);
  UpdateRequest bad;
  bad.addVector(lone, Eigen::Vector2d(1, 2), 5.0);
  bad.addFactor(std::make_shared<test::ComponentFactor>(lone, 2, 0, 1.5, 0.1));
  const UpdateResult r = s->update(bad);
  ASSERT_TRUE(r.ok()) << toString(r.status) << ": " << r.message;
  EXPECT_TRUE(r.stats.damped);
  ASSERT_TRUE(s->contains(lone));
  // The observed component is estimated; the other one barely moves from its guess.
  EXPECT_NEAR(s->estimate(lone)->x(), 1.5, 1e-3);
  EXPECT_NEAR(s->estimate(lone)->y(), 2.0, 1e-3);
  run(*s, 8);
}

// kReset: the bad update is refused, the window restarts from the newest
// state's marginal (same estimate, same covariance), and the chain goes on.
TEST_P(SmootherDegenerate, ResetPolicyRestartsFromTheNewestMarginal) {
  auto s = make(DegeneracyPolicy::kReset);
  run(*s, 6);
  const Eigen::VectorXd newest = *s->estimate(x(5));
  const auto cov = s->marginalCovariance(x(5));
  ASSERT_TRUE(cov.has_value());
  UpdateRequest bad;
  bad.addVector(symbol('y', 0), Eigen::Vector2d(1, 2), 5.0);
  bad.addFactor(std::make_shared<test::ComponentFactor>(symbol('y', 0), 2, 0, 1.5, 0.1));
  const UpdateResult r = s->update(bad);
  EXPECT_EQ(r.status, UpdateStatus::kRankDeficient) << r.message;
  EXPECT_FALSE(s->contains(symbol('y', 0)));
  ASSERT_TRUE(s->contains(x(5)));
  EXPECT_FALSE(s->contains(x(4)));  // the rest of the window is gone
  EXPECT_TRUE(test::nearRel(*s->estimate(x(5)), newest, 1e-9));
  const auto cov_after = s->marginalCovariance(x(5));
  ASSERT_TRUE(cov_after.has_value());
  EXPECT_TRUE(test::nearRel(*cov_after, *cov, 1e-9));
  run(*s, 8);
  EXPECT_TRUE(s->contains(x(7)));
}

TEST_P(SmootherDegenerate, LateFactorInsideTheWindowIsUsed) {
  auto s = make();
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 7);  // window x3..x6
  ASSERT_TRUE(s->contains(x(4)));
  UpdateRequest late;
  late.addFactor(std::make_shared<test::PositionFactor>(x(4), Eigen::VectorXd::Constant(1, 3.2), 0.2));
  const UpdateResult r = s->update(late);
  ASSERT_TRUE(r.ok()) << toString(r.status) << ": " << r.message;
  ASSERT_EQ(r.factor_ids.size(), 1u);
  EXPECT_TRUE(s->factorState(r.factor_ids[0]).has_value());
  all_.push_back(late.factors[0]);
  // Linear-Gaussian: the window must equal the full-history batch solution.
  Values full = initial_;
  ASSERT_TRUE(solveBatch(all_, full).success);
  const Values window = s->estimates();
  for (const auto& [k, e] : window.entries())
    EXPECT_TRUE(test::nearRel(e.value, full.at(k), 1e-9))
        << keyToString(k) << ": " << e.value.transpose() << " vs " << full.at(k).transpose();
  run(*s, 9);
}

TEST_P(SmootherDegenerate, FactorOnMarginalizedVariable) {
  auto s = make();
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 8);
  ASSERT_FALSE(s->contains(x(1)));
  const Values before = s->estimates();
  const std::size_t nf = s->numFactors();
  UpdateRequest req = epoch(8);
  req.addFactor(std::make_shared<test::CvFactor>(x(1), x(8), 1, 7.0, 0.1));
  const UpdateResult r = s->update(req);
  EXPECT_EQ(r.status, UpdateStatus::kMarginalizedKey) << toString(r.status) << ": " << r.message;
  EXPECT_NE(std::find(r.involved.begin(), r.involved.end(), x(1)), r.involved.end());
  expectSameState(*s, before, nf);
  run(*s, 9);
}

TEST_P(SmootherDegenerate, InvalidRequests) {
  auto s = make();
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 5);
  const Values before = s->estimates();
  const std::size_t nf = s->numFactors();
  auto expectInvalid = [&](const UpdateRequest& req, const char* what) {
    const UpdateResult r = s->update(req);
    EXPECT_EQ(r.status, UpdateStatus::kInvalidRequest) << what << ": " << toString(r.status) << " " << r.message;
    EXPECT_FALSE(r.message.empty()) << what;
    expectSameState(*s, before, nf);
  };
  {  // a factor on a key nobody ever added
    UpdateRequest req = epoch(5);
    req.addFactor(std::make_shared<test::PositionFactor>(symbol('z', 7), Eigen::VectorXd::Constant(1, 0.0), 1.0));
    expectInvalid(req, "unknown key");
  }
  {  // a variable already in the window
    UpdateRequest req;
    req.addVector(x(4), Eigen::Vector2d(0, 0), 4.0);
    req.addFactor(std::make_shared<test::PositionFactor>(x(4), Eigen::VectorXd::Constant(1, 0.0), 1.0));
    expectInvalid(req, "duplicate of a window key");
  }
  {  // the same new key twice in one request
    UpdateRequest req = epoch(5);
    req.addVector(x(5), Eigen::Vector2d(0, 0), 5.0);
    expectInvalid(req, "duplicate within the request");
  }
  {  // initial value of the wrong size
    UpdateRequest req = epoch(5);
    req.variables[0].initial = Eigen::Vector3d(1, 2, 3);
    expectInvalid(req, "size mismatch");
  }
  {  // a null factor
    UpdateRequest req = epoch(5);
    req.addFactor(nullptr);
    expectInvalid(req, "null factor");
  }
  run(*s, 6);
}

TEST_P(SmootherDegenerate, InvalidFactorIsRefusedWithItsMessage) {
  auto s = make();
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 5);
  const Values before = s->estimates();
  const std::size_t nf = s->numFactors();
  // A factor whose noise model failed (σ = -1), and one made with no key.
  const auto bad_sigma = std::make_shared<test::PositionFactor>(x(5), Eigen::VectorXd::Constant(1, 5.0), -1.0);
  ASSERT_FALSE(bad_sigma->status().ok());
  const auto keyless = std::make_shared<test::LinearMeasurement>(
      std::vector<Key>{}, std::vector<Eigen::MatrixXd>{}, Eigen::VectorXd::Zero(1), NoiseModel::isotropic(1, 1.0));
  ASSERT_FALSE(keyless->status().ok());
  for (const FactorPtr& bad : {FactorPtr(bad_sigma), FactorPtr(keyless)}) {
    UpdateRequest req = epoch(5);
    req.factors.insert(req.factors.begin() + 1, bad);  // factor 1 of the request
    const UpdateResult r = s->update(req);
    EXPECT_EQ(r.status, UpdateStatus::kInvalidRequest) << toString(r.status) << ": " << r.message;
    EXPECT_EQ(r.message, "factor 1 of the request is invalid: " + bad->status().message());
    EXPECT_FALSE(s->contains(x(5)));
    expectSameState(*s, before, nf);
  }
  // The same epoch without the bad factor goes through, as if nothing had happened.
  run(*s, 7);
  EXPECT_TRUE(s->contains(x(6)));
}

TEST_P(SmootherDegenerate, NonFiniteFactorIsRefused) {
  auto s = make();
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 5);
  const Values before = s->estimates();
  const std::size_t nf = s->numFactors();
  UpdateRequest req = epoch(5);
  req.addFactor(std::make_shared<test::NanFactor>(x(5), 2));
  const UpdateResult r = s->update(req);
  EXPECT_EQ(r.status, UpdateStatus::kNonFinite) << toString(r.status) << ": " << r.message;
  EXPECT_FALSE(s->contains(x(5)));
  expectSameState(*s, before, nf);
  run(*s, 7);
}

TEST_P(SmootherDegenerate, ThrowingFactorNeverEscapes) {
  auto s = make();
  ASSERT_TRUE(s) << GetParam().name << " smoother not available";
  run(*s, 5);
  const Values before = s->estimates();
  const std::size_t nf = s->numFactors();
  UpdateRequest req = epoch(5);
  req.addFactor(std::make_shared<test::ThrowingFactor>(x(5)));
  // update() is noexcept: an escaping exception would end the test program.
  // What must hold is the report: an internal error naming the exception.
  const UpdateResult r = s->update(req);
  EXPECT_EQ(r.status, UpdateStatus::kInternalError) << toString(r.status) << ": " << r.message;
  EXPECT_NE(r.message.find("ThrowingFactor"), std::string::npos) << r.message;
  expectSameState(*s, before, nf);
  run(*s, 7);
}

// Each option out of range is refused by both factories, naming the option,
// what to give and what it got; the defaults and the edge values are taken.
TEST(SmootherOptions, FactoriesRefuseOptionsOutOfRange) {
  struct Case {
    const char* option;
    void (*set)(SmootherOptions&);
    const char* got;
  };
  const Case cases[] = {
      {"lag", [](SmootherOptions& o) { o.lag = -1; }, "got -1"},
      {"lag", [](SmootherOptions& o) { o.lag = 0; }, "got 0"},
      {"lag", [](SmootherOptions& o) { o.lag = std::nan(""); }, "got nan"},
      {"iterations", [](SmootherOptions& o) { o.iterations = 0; }, "got 0"},
      {"relinearize_threshold", [](SmootherOptions& o) { o.relinearize_threshold = -0.1; }, "got -0.1"},
      {"reweight_threshold", [](SmootherOptions& o) { o.reweight_threshold = INFINITY; }, "got inf"},
      {"wildfire_threshold", [](SmootherOptions& o) { o.wildfire_threshold = -1e-3; }, "got -0.001"},
      {"relinearize_horizon", [](SmootherOptions& o) { o.relinearize_horizon = -2; }, "got -2"},
      {"max_relinearized_variables", [](SmootherOptions& o) { o.max_relinearized_variables = -1; }, "got -1"},
      {"degeneracy_policy", [](SmootherOptions& o) { o.degeneracy_policy = static_cast<DegeneracyPolicy>(7); }, "got 7"},
      {"damping", [](SmootherOptions& o) { o.damping = 0; }, "got 0"},
      {"rank_tolerance", [](SmootherOptions& o) { o.rank_tolerance = 1.0; }, "got 1"},
  };
  for (const Case& c : cases) {
    SmootherOptions o;
    c.set(o);
    const Status v = o.validate();
    EXPECT_EQ(v.code(), StatusCode::kInvalidArgument) << c.option;
    EXPECT_EQ(v.message().rfind(std::string("SmootherOptions::") + c.option + " must be ", 0), 0u)
        << v.message();
    EXPECT_NE(v.message().find(c.got), std::string::npos) << v.message();
    const Result<std::unique_ptr<Smoother>> incremental = makeIncrementalSmoother(o);
    const Result<std::unique_ptr<Smoother>> batch = makeBatchSmoother(o);
    ASSERT_FALSE(incremental.ok()) << c.option;
    ASSERT_FALSE(batch.ok()) << c.option;
    EXPECT_EQ(incremental.status().message(), v.message());
    EXPECT_EQ(batch.status().message(), v.message());
  }
  EXPECT_TRUE(SmootherOptions{}.validate().ok());
  SmootherOptions edges;  // the smallest values each option takes
  edges.lag = 1e-9;
  edges.relinearize_threshold = edges.reweight_threshold = edges.wildfire_threshold = 0;
  edges.relinearize_horizon = 0;
  edges.rank_tolerance = 0;
  EXPECT_TRUE(edges.validate().ok()) << edges.validate().message();
  EXPECT_TRUE(makeIncrementalSmoother(edges).ok());
  EXPECT_TRUE(makeBatchSmoother(edges).ok());
}

INSTANTIATE_TEST_SUITE_P(Smoothers, SmootherDegenerate,
                         ::testing::Values(test::incrementalFactory(), test::batchFactory()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace fixlag
