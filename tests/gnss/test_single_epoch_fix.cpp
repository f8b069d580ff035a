#include "fixlag/gnss/single_epoch_fix.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <limits>
#include <random>

#include "../factors/factor_test_util.hpp"
#include "fixlag/common/geodesy.hpp"

namespace fixlag::gnss {
namespace {

constexpr int kGps = 1;
constexpr int kGalileo = 8;
constexpr double kClock = 1e5;
constexpr double kIsb = 30.0;

// The model written out again here, independently of pseudorange_model.cpp.
double pseudorangeByHand(const Eigen::Vector3d& s, const Eigen::Vector3d& p, double clock, double isb) {
  const double dx = s.x() - p.x(), dy = s.y() - p.y(), dz = s.z() - p.z();
  const double omega = 7.2921151467e-5, c = 299792458.0;
  return std::sqrt(dx * dx + dy * dy + dz * dz) + omega / c * (s.x() * p.y() - s.y() * p.x()) + clock + isb;
}

struct SyntheticEpoch {
  Eigen::Vector3d truth;
  std::vector<PseudorangeRecord> meas;
};

// n_gps GPS and n_gal Galileo satellites above Berlin, noise-free ranges.
SyntheticEpoch makeEpoch(unsigned seed, int n_gps, int n_gal) {
  std::mt19937 rng(seed);
  SyntheticEpoch e;
  e.truth = test::receiverNearBerlin(rng, 2000.0);
  for (int i = 0; i < n_gps + n_gal; ++i) {
    const bool gps = i < n_gps;
    PseudorangeRecord m;
    const Eigen::Vector3d sat = test::satelliteAbove(rng, e.truth, 15.0);
    m.satellite = {sat.x(), sat.y(), sat.z()};
    m.system = static_cast<Constellation>(gps ? kGps : kGalileo);
    m.variance = 4.0 + i % 3;
    m.pseudorange = pseudorangeByHand(sat, e.truth, kClock, gps ? 0.0 : kIsb);
    e.meas.push_back(m);
  }
  return e;
}

TEST(SingleEpochFix, NoiseFreeEpochIsRecoveredExactly) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const SyntheticEpoch e = makeEpoch(seed, 6, 4);
    const SingleEpochFix fix = solveSingleEpochFix(e.meas);
    ASSERT_EQ(fix.status, SingleEpochFixStatus::kOk) << toString(fix.status);
    EXPECT_LE((fix.position - e.truth).norm(), 1e-6);
    EXPECT_NEAR(fix.clock, kClock, 1e-6);
    EXPECT_EQ(fix.reference_constellation, kGps);
    ASSERT_EQ(fix.isb_constellations, std::vector<int>{kGalileo});
    ASSERT_EQ(fix.isb.size(), 1);
    EXPECT_NEAR(fix.isb[0], kIsb, 1e-6);
    EXPECT_TRUE(fix.isb_observed[0]);
    EXPECT_LE(fix.residuals.cwiseAbs().maxCoeff(), 1e-6);
    for (bool u : fix.used) EXPECT_TRUE(u);
    EXPECT_GT(fix.iterations, 2);  // started from the earth centre
    // Covariance: 5 x 5, symmetric positive definite, metre-level σ for σ_ρ ≈ 2 m.
    ASSERT_EQ(fix.covariance.rows(), 5);
    EXPECT_LE((fix.covariance - fix.covariance.transpose()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(fix.covariance).info(), Eigen::Success);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GT(std::sqrt(fix.covariance(i, i)), 0.5);
      EXPECT_LT(std::sqrt(fix.covariance(i, i)), 50.0);
    }
  }
}

TEST(SingleEpochFix, CovarianceIsInverseWeightedNormalMatrix) {
  const SyntheticEpoch e = makeEpoch(5, 5, 4);
  const SingleEpochFix fix = solveSingleEpochFix(e.meas);
  ASSERT_TRUE(fix.ok());
  // Independent normal matrix from line-of-sight vectors at the truth.
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(5, 5);
  const double k = 7.2921151467e-5 / 299792458.0;
  for (const auto& m : e.meas) {
    Eigen::RowVectorXd h = Eigen::RowVectorXd::Zero(5);
    const Eigen::Vector3d sat(m.satellite[0], m.satellite[1], m.satellite[2]);
    const Eigen::Vector3d u = (e.truth - sat).normalized();
    h << u.x() - k * sat.y(), u.y() + k * sat.x(), u.z(), 1.0, m.system == Constellation::kGalileo ? 1.0 : 0.0;
    N += h.transpose() * h / m.variance;
  }
  const Eigen::MatrixXd expected = N.inverse();
  EXPECT_LE((fix.covariance - expected).cwiseAbs().maxCoeff(), 1e-6 * expected.cwiseAbs().maxCoeff());
}

TEST(SingleEpochFix, StartsFromAGivenGuess) {
  const SyntheticEpoch e = makeEpoch(7, 7, 3);
  SingleEpochFixOptions opt;
  opt.initial_position = e.truth + Eigen::Vector3d(300, -200, 100);
  opt.initial_clock = kClock - 50;
  const SingleEpochFix fix = solveSingleEpochFix(e.meas, opt);
  ASSERT_TRUE(fix.ok());
  EXPECT_LE((fix.position - e.truth).norm(), 1e-6);
  EXPECT_NEAR(fix.clock, kClock, 1e-6);
}

TEST(SingleEpochFix, RobustModesSurviveAGrossOutlier) {
  for (unsigned seed : {11u, 12u, 13u}) {
    SyntheticEpoch e = makeEpoch(seed, 6, 4);
    const std::size_t bad = 2;  // a GPS satellite
    e.meas[bad].pseudorange += 300.0;

    const SingleEpochFix plain = solveSingleEpochFix(e.meas);
    ASSERT_TRUE(plain.ok());
    EXPECT_GT((plain.position - e.truth).norm(), 10.0) << "plain WLS should be pulled off";

    SingleEpochFixOptions huber;
    huber.weighting = SingleEpochFixOptions::Weighting::kHuber;
    const SingleEpochFix h = solveSingleEpochFix(e.meas, huber);
    ASSERT_TRUE(h.ok()) << toString(h.status);
    // Huber only bounds the outlier's influence: better than plain, not clean.
    EXPECT_LT((h.position - e.truth).norm(), (plain.position - e.truth).norm());

    SingleEpochFixOptions cauchy;
    cauchy.weighting = SingleEpochFixOptions::Weighting::kCauchy;
    const SingleEpochFix c = solveSingleEpochFix(e.meas, cauchy);
    ASSERT_TRUE(c.ok()) << toString(c.status);
    EXPECT_LE((c.position - e.truth).norm(), 3.0);

    SingleEpochFixOptions reject;
    reject.reject_outliers = true;
    const SingleEpochFix r = solveSingleEpochFix(e.meas, reject);
    ASSERT_TRUE(r.ok()) << toString(r.status);
    EXPECT_LE((r.position - e.truth).norm(), 1e-6);
    EXPECT_NEAR(r.clock, kClock, 1e-6);
    EXPECT_NEAR(r.isb[0], kIsb, 1e-6);
    EXPECT_TRUE(r.rejected[bad]);
    EXPECT_FALSE(r.used[bad]);
    int n_rejected = 0;
    for (bool x : r.rejected) n_rejected += x;
    EXPECT_EQ(n_rejected, 1);
    EXPECT_NEAR(r.residuals[static_cast<Eigen::Index>(bad)], -300.0, 1e-5);  // pred - ρ

    // Both together (the recommended robust mode).
    const SingleEpochFix b = solveSingleEpochFix(e.meas, robustSingleEpochFixOptions());
    ASSERT_TRUE(b.ok());
    EXPECT_LE((b.position - e.truth).norm(), 1e-4);
  }
}

// Late ranges (e = (pred − ρ)/σ < 0) discounted by a narrow Cauchy, early
// ones by the usual one: written here, not taken from fixlag::kernels.
class LateCauchy final : public RobustKernel {
 public:
  double rho(double e) const override { return e >= 0 ? c(e, 2.3849) : c(e, 0.5); }
  double derivative(double e) const override { return e * weight(e); }
  double weight(double e) const override { return 1.0 / (1.0 + e * e / (e >= 0 ? 2.3849 * 2.3849 : 0.25)); }
  std::string name() const override { return "late-cauchy"; }
  bool isSigned() const override { return true; }

 private:
  static double c(double e, double k) { return 0.5 * k * k * std::log1p(e * e / (k * k)); }
};

TEST(SingleEpochFix, RefineKernelSeesTheSignOfNlosDelays) {
  // Twenty epochs; in each, four GPS ranges are delayed by 3-6 σ (σ ≈ 2 m):
  // too little for the symmetric fix to reject them, all of one sign, as
  // NLOS makes them. The signed refinement is a local IRLS from the
  // symmetric fix, so it is judged over the set, not epoch by epoch.
  int halved = 0;
  double sum_sym = 0, sum_ref = 0, worst_ratio = 0;
  for (unsigned seed = 21; seed < 41; ++seed) {
    SyntheticEpoch e = makeEpoch(seed, 8, 5);
    for (std::size_t k = 0; k < 4; ++k)
      e.meas[2 * k].pseudorange += (3.0 + static_cast<double>(k)) * std::sqrt(e.meas[2 * k].variance);

    const SingleEpochFix symmetric = solveSingleEpochFix(e.meas, robustSingleEpochFixOptions());
    ASSERT_TRUE(symmetric.ok()) << toString(symmetric.status);
    SingleEpochFixOptions o = robustSingleEpochFixOptions();
    o.refine_kernel = std::make_shared<LateCauchy>();
    const SingleEpochFix refined = solveSingleEpochFix(e.meas, o);
    ASSERT_TRUE(refined.ok()) << toString(refined.status);
    const double err_sym = (symmetric.position - e.truth).norm();
    const double err_ref = (refined.position - e.truth).norm();
    halved += err_ref < 0.5 * err_sym;
    sum_sym += err_sym;
    sum_ref += err_ref;
    worst_ratio = std::max(worst_ratio, err_ref / err_sym);
    // The refinement uses every measurement again and reports none rejected.
    for (std::size_t i = 0; i < e.meas.size(); ++i) {
      EXPECT_TRUE(refined.used[i]);
      EXPECT_FALSE(refined.rejected[i]);
    }
  }
  EXPECT_GE(halved, 12) << "epochs where the refined error is below half the symmetric one";
  EXPECT_LT(sum_ref, 0.6 * sum_sym) << "mean error, refined vs symmetric";
  EXPECT_LT(worst_ratio, 1.3) << "no epoch much worse";
}

TEST(SingleEpochFix, TooFewMeasurementsGivesStatus) {
  SyntheticEpoch e = makeEpoch(21, 3, 1);  // 4 < 4 + 1 unknowns
  SingleEpochFix fix = solveSingleEpochFix(e.meas);
  EXPECT_EQ(fix.status, SingleEpochFixStatus::kTooFewMeasurements);
  e = makeEpoch(22, 3, 0);
  fix = solveSingleEpochFix(e.meas);
  EXPECT_EQ(fix.status, SingleEpochFixStatus::kTooFewMeasurements);
  fix = solveSingleEpochFix(std::span<const PseudorangeRecord>{});
  EXPECT_EQ(fix.status, SingleEpochFixStatus::kTooFewMeasurements);
  // Exactly determined works.
  e = makeEpoch(23, 4, 1);
  fix = solveSingleEpochFix(e.meas);
  EXPECT_EQ(fix.status, SingleEpochFixStatus::kOk);
  EXPECT_LE((fix.position - e.truth).norm(), 1e-5);
}

TEST(SingleEpochFix, NonFiniteInputGivesStatus) {
  SyntheticEpoch e = makeEpoch(31, 6, 2);
  e.meas[3].pseudorange = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solveSingleEpochFix(e.meas).status, SingleEpochFixStatus::kNonFiniteInput);
  e = makeEpoch(31, 6, 2);
  e.meas[0].variance = 0.0;
  EXPECT_EQ(solveSingleEpochFix(e.meas).status, SingleEpochFixStatus::kNonFiniteInput);
}

TEST(SingleEpochFix, ReferenceAndIsbOrderFromOptions) {
  const SyntheticEpoch e = makeEpoch(41, 5, 5);
  SingleEpochFixOptions opt;
  opt.reference_constellation = kGalileo;
  opt.isb_constellations = {4, kGps};  // GLONASS slot without measurements
  const SingleEpochFix fix = solveSingleEpochFix(e.meas, opt);
  ASSERT_TRUE(fix.ok()) << toString(fix.status);
  EXPECT_NEAR(fix.clock, kClock + kIsb, 1e-6);  // Galileo's clock
  ASSERT_EQ(fix.isb.size(), 2);
  EXPECT_FALSE(fix.isb_observed[0]);
  EXPECT_TRUE(std::isnan(fix.isb[0]));
  EXPECT_NEAR(fix.isb[1], -kIsb, 1e-6);
  EXPECT_LE((fix.position - e.truth).norm(), 1e-6);
  EXPECT_EQ(fix.covariance.rows(), 6);
  EXPECT_TRUE(std::isnan(fix.covariance(4, 4)));
  // Missing reference.
  opt.reference_constellation = 4;
  opt.isb_constellations = {};
  EXPECT_EQ(solveSingleEpochFix(e.meas, opt).status, SingleEpochFixStatus::kNoReference);
}

TEST(SingleEpochFix, DegenerateGeometryIsSingular) {
  // All satellites in the same direction: position not determined.
  SyntheticEpoch e = makeEpoch(51, 6, 0);
  for (auto& m : e.meas) {
    m.satellite = e.meas[0].satellite;
    m.pseudorange = e.meas[0].pseudorange;
  }
  const SingleEpochFix fix = solveSingleEpochFix(e.meas);
  EXPECT_EQ(fix.status, SingleEpochFixStatus::kSingular);
}

// The correction is subtracted from every pseudorange: ranges lengthened by a
// receiver clock jump J and solved with correction J give the fix of the
// unjumped ranges (the clock, not the position, would absorb J otherwise).
TEST(SingleEpochFix, ClockCorrectionIsSubtractedFromEveryPseudorange) {
  const SyntheticEpoch e = makeEpoch(9, 6, 3);
  const double jump = 299792.458;  // c · 1 ms
  std::vector<PseudorangeRecord> jumped = e.meas;
  for (auto& m : jumped) m.pseudorange += jump;
  const SingleEpochFix plain = solveSingleEpochFix(e.meas);
  const SingleEpochFix corrected = solveSingleEpochFix(jumped, {}, jump);
  const SingleEpochFix uncorrected = solveSingleEpochFix(jumped);
  ASSERT_TRUE(plain.ok() && corrected.ok() && uncorrected.ok());
  EXPECT_LE((corrected.position - e.truth).norm(), 1e-5);
  EXPECT_NEAR(corrected.clock, kClock, 1e-5);
  EXPECT_NEAR(uncorrected.clock, kClock + jump, 1e-5);
  for (Eigen::Index i = 0; i < plain.residuals.size(); ++i)
    EXPECT_NEAR(corrected.residuals[i], plain.residuals[i], 1e-6);
  // A non-finite correction is non-finite input.
  EXPECT_EQ(solveSingleEpochFix(e.meas, {}, std::numeric_limits<double>::quiet_NaN()).status,
            SingleEpochFixStatus::kNonFiniteInput);
}

}  // namespace
}  // namespace fixlag::gnss
