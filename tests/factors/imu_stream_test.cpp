// The IMU sample stream (imu_stream.hpp), noise presets, predictWithImu and
// the attitude factors: checked against the simulator's noise-free twin,
// composition of split intervals, a Monte Carlo of noisy integrations and
// finite differences.
#include "fixlag/factors/imu_stream.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "factor_test_util.hpp"
#include "fixlag/core/manifold.hpp"
#include "fixlag/factors/attitude_factors.hpp"
#include "fixlag/factors/imu_factor.hpp"
#include "fixlag/factors/imu_noise.hpp"
#include "fixlag/factors/pseudorange_factor.hpp"
#include "fixlag/factors/pseudorange_model.hpp"

namespace fixlag {
namespace {

Eigen::VectorXd quat(const Eigen::Matrix3d& R) {
  Eigen::VectorXd q(4);
  manifold::matrixToQuaternion(R, q.data());
  return q;
}

ImuSample sample(double t, const Eigen::Vector3d& f, const Eigen::Vector3d& w, double var_f = 2e-4,
                 double var_w = 3e-6) {
  ImuSample s;
  s.time = t;
  s.specific_force = f;
  s.angular_rate = w;
  s.force_variance.setConstant(var_f);
  s.rate_variance.setConstant(var_w);
  return s;
}

// A smooth manoeuvre: gravity reaction, braking and turning.
Eigen::Vector3d forceAt(double t) { return {0.8 * std::sin(3 * t), 0.4 * std::cos(2 * t), 9.81 + 0.1 * t}; }
Eigen::Vector3d rateAt(double t) { return {0.02 * t, -0.03, 0.3 * std::sin(5 * t)}; }

// Composition of consecutive preintegrations (i→k then k→j).
struct Delta {
  Eigen::Matrix3d R;
  Eigen::Vector3d v, p;
  double dt;
};
Delta compose(const ImuPreintegration& a, const ImuPreintegration& b) {
  return {a.deltaR() * b.deltaR(), a.deltaV() + a.deltaR() * b.deltaV(),
          a.deltaP() + a.deltaV() * b.dt() + a.deltaR() * b.deltaP(), a.dt() + b.dt()};
}

TEST(ImuNoise, PresetsGiveTheSimulatorsPerSampleSigmas) {
  // shared/tools/sim/README.md: "At 100 Hz the consumer per-sample σ is
  // 0.0147 m/s² and 1.75e-3 rad/s".
  const Result<ImuNoise> consumer = imuNoisePreset("consumer");
  ASSERT_TRUE(consumer.ok());
  EXPECT_NEAR(std::sqrt(consumer->accelSampleVariance(0.01)[0]), 0.0147, 5e-5);
  EXPECT_NEAR(std::sqrt(consumer->gyroSampleVariance(0.01)[0]), 1.75e-3, 1e-5);
  // The noise-free twin's lines carry the nominal variances: 0.000216383, 3.04617e-06.
  EXPECT_NEAR(consumer->accelSampleVariance(0.01)[0], 0.000216383, 2e-7);
  EXPECT_NEAR(consumer->gyroSampleVariance(0.01)[0], 3.04617e-06, 2e-9);
  for (const char* g : {"tactical", "navigation"}) {
    const Result<ImuNoise> n = imuNoisePreset(g);
    ASSERT_TRUE(n.ok()) << g;
    EXPECT_TRUE(n->validate().ok());
    EXPECT_LT(n->accel_noise_density, consumer->accel_noise_density) << g;
    EXPECT_LT(n->gyro_bias_walk, consumer->gyro_bias_walk) << g;
  }
  // navigation: 0.002 °/√h = 5.82e-7 rad/s/√Hz, 25 µg turn-on bias.
  EXPECT_NEAR(imuNoisePreset("navigation")->gyro_noise_density, 0.002 * M_PI / 180 / 60, 1e-9);
  EXPECT_NEAR(imuNoisePreset("navigation")->accel_bias_sigma, 25e-6 * 9.80665, 1e-9);
  const Result<ImuNoise> bad = imuNoisePreset("mems");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kNotFound);
  EXPECT_NE(bad.status().message().find("consumer, tactical or navigation"), std::string::npos);
  ImuNoise broken;
  broken.gyro_bias_walk = -1;
  EXPECT_FALSE(broken.validate().ok());
}

TEST(ImuSampleStream, RefusesFaultySamples) {
  ImuSampleStream s;
  EXPECT_EQ(s.push(sample(0.0, forceAt(0), rateAt(0))), ImuSampleFault::kNone);
  EXPECT_EQ(s.push(sample(0.01, Eigen::Vector3d(NAN, 0, 9.8), rateAt(0))), ImuSampleFault::kNonFinite);
  EXPECT_EQ(s.push(sample(0.01, Eigen::Vector3d(0, 0, 200.0), rateAt(0))), ImuSampleFault::kSaturated);
  EXPECT_EQ(s.push(sample(0.01, forceAt(0), Eigen::Vector3d(0, 0, -40.0))), ImuSampleFault::kSaturated);
  EXPECT_EQ(s.push(sample(0.0, forceAt(0), rateAt(0))), ImuSampleFault::kTimeNotIncreasing);
  EXPECT_EQ(s.push(sample(-1.0, forceAt(0), rateAt(0))), ImuSampleFault::kTimeNotIncreasing);
  EXPECT_EQ(s.push(sample(0.01, forceAt(0.01), rateAt(0.01))), ImuSampleFault::kNone);
  EXPECT_STREQ(toString(ImuSampleFault::kSaturated), "saturated");
}

// An epoch between two samples: the two intervals split there integrate the
// same signal as one interval over both (up to the second-order difference
// of cutting one piece in two), and no time is lost or counted twice.
TEST(ImuSampleStream, SplitAtEpochComposesToUnsplit) {
  ImuSampleStream split, whole;
  for (int k = 0; k <= 30; ++k) {
    const double t = 0.003 + 0.01 * k;  // epochs at 0.1, 0.2 fall between samples
    ASSERT_EQ(split.push(sample(t, forceAt(t), rateAt(t))), ImuSampleFault::kNone);
    ASSERT_EQ(whole.push(sample(t, forceAt(t), rateAt(t))), ImuSampleFault::kNone);
  }
  ImuPreintegration a, b, ab;
  EXPECT_TRUE(split.integrate(0.1, 0.2, a).ok());
  EXPECT_TRUE(split.integrate(0.2, 0.3, b).ok());
  EXPECT_TRUE(whole.integrate(0.1, 0.3, ab).ok());
  const Delta c = compose(a, b);
  EXPECT_NEAR(a.dt(), 0.1, 1e-15);
  EXPECT_NEAR(c.dt, ab.dt(), 1e-15);
  // Cutting the piece [0.193, 0.203] at 0.2 changes the deltas by
  // O(h²) of that piece (measured 1.3e-9 rad, 2e-8 m/s, 1e-7 m); a lost or
  // doubled piece would show as 1e-3 rad, 0.1 m/s, 1e-3 m.
  EXPECT_LE(manifold::logSO3(c.R.transpose() * ab.deltaR()).norm(), 1e-8);
  EXPECT_LE((c.v - ab.deltaV()).norm(), 2e-7);
  EXPECT_LE((c.p - ab.deltaP()).norm(), 1e-6);
  // Against the signal itself: the rotation about z is ∫ 0.3 sin(5t) dt to
  // the integrator's second order (|Δ| ~ 0.006 rad here).
  const double exact_z = 0.3 / 5 * (std::cos(5 * 0.1) - std::cos(5 * 0.3));
  EXPECT_NEAR(manifold::logSO3(ab.deltaR()).z(), exact_z, 2e-4);
}

// Real time: the newest sample is older than the epoch, so the signal is
// held to the epoch and pinned there; the next interval starts from it and
// a sample older than the pin is refused.
TEST(ImuSampleStream, HoldsAndPinsWhenSamplesEndBeforeTheEpoch) {
  ImuSampleStream s;
  for (int k = 0; k <= 9; ++k) s.push(sample(0.003 + 0.01 * k, forceAt(0), rateAt(0)));  // last at 0.093
  ImuPreintegration a;
  const ImuIntegrationReport r = s.integrate(0.0, 0.1, a);
  EXPECT_NEAR(r.held_s, 0.003 + 0.007, 1e-12);  // before the first sample and after the last
  EXPECT_EQ(r.samples, 10);
  EXPECT_NEAR(a.dt(), 0.1, 1e-15);
  EXPECT_EQ(s.push(sample(0.099, forceAt(0), rateAt(0))), ImuSampleFault::kTimeNotIncreasing);
  EXPECT_EQ(s.push(sample(0.103, forceAt(0), rateAt(0))), ImuSampleFault::kNone);
  s.discardBefore(0.1);
  ImuPreintegration b;
  const ImuIntegrationReport rb = s.integrate(0.1, 0.2, b);
  EXPECT_NEAR(b.dt(), 0.1, 1e-15);
  EXPECT_EQ(rb.samples, 1);
  // A constant signal: held or not, the deltas are those of constant inputs.
  ImuPreintegration ref;
  for (int k = 0; k < 1000; ++k)
    ref.integrate(forceAt(0), rateAt(0), 1e-4, Eigen::Vector3d::Constant(2e-4), Eigen::Vector3d::Constant(3e-6));
  EXPECT_LE((a.deltaV() - ref.deltaV()).norm(), 1e-6);
  EXPECT_LE(manifold::logSO3(a.deltaR().transpose() * ref.deltaR()).norm(), 1e-12);
}

TEST(ImuSampleStream, GapInflatesTheCovariance) {
  ImuSampleStream gap, full;
  for (int k = 0; k <= 20; ++k) {
    const double t = 0.01 * k;
    full.push(sample(t, forceAt(t), rateAt(t)));
    if (k < 5 || k > 15) gap.push(sample(t, forceAt(t), rateAt(t)));
  }
  EXPECT_EQ(gap.gaps(), 1);
  EXPECT_EQ(full.gaps(), 0);
  ImuPreintegration pg, pf;
  const ImuIntegrationReport rg = gap.integrate(0.0, 0.2, pg);
  full.integrate(0.0, 0.2, pf);
  EXPECT_NEAR(rg.gap_s, 0.12, 1e-9);  // 0.04 .. 0.16
  // Δv over the 0.12 s gap: σ ≈ gap_accel_sigma · 0.12 = 0.24 m/s, against mm/s.
  EXPECT_GT(pg.covariance()(3, 3), 100 * pf.covariance()(3, 3));
  EXPECT_GT(std::sqrt(pg.covariance()(3, 3)), 0.15);
}

// The propagated covariance against 2000 noisy integrations of the same
// signal (white noise of the given per-sample variance on every sample).
TEST(ImuSampleStream, CovarianceMatchesMonteCarlo) {
  const double var_f = 2.2e-4, var_w = 3e-6;
  const int n = 50;
  ImuSampleStream clean_stream;
  for (int k = 0; k <= n; ++k) clean_stream.push(sample(0.01 * k, forceAt(0.01 * k), rateAt(0.01 * k), var_f, var_w));
  ImuPreintegration clean;
  clean_stream.integrate(0.0, 0.01 * n, clean);
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const int runs = 2000;
  Eigen::Matrix<double, 9, 9> C = Eigen::Matrix<double, 9, 9>::Zero();
  for (int m = 0; m < runs; ++m) {
    ImuSampleStream s;
    for (int k = 0; k <= n; ++k) {
      const double t = 0.01 * k;
      const Eigen::Vector3d nf(g(rng), g(rng), g(rng)), nw(g(rng), g(rng), g(rng));
      s.push(sample(t, forceAt(t) + std::sqrt(var_f) * nf, rateAt(t) + std::sqrt(var_w) * nw, var_f, var_w));
    }
    ImuPreintegration p;
    s.integrate(0.0, 0.01 * n, p);
    Eigen::Matrix<double, 9, 1> e;
    e.segment<3>(0) = manifold::logSO3(clean.deltaR().transpose() * p.deltaR());
    e.segment<3>(3) = p.deltaV() - clean.deltaV();
    e.segment<3>(6) = p.deltaP() - clean.deltaP();
    C += e * e.transpose();
  }
  C /= runs;
  // Each sample enters two pieces with half weight, the model treats the
  // pieces as independent: equal except at the two ends (1/n), well inside 10 %.
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(C(i, i) / clean.covariance()(i, i), 1.0, 0.1) << "component " << i;
}

// Preintegrated deltas against the simulator's noise-free twin (a 90° turn,
// tests/data/sim_noise_free_turn_*), over 0.1 s and 1 s, predicted from the
// true state with predictWithImu.
struct TruthRow {
  Eigen::Vector3d p, v;
  Eigen::Matrix3d R;
};

std::map<long, TruthRow> readTwinTruth() {
  std::map<long, TruthRow> rows;
  std::ifstream in(std::string(FIXLAG_TEST_DATA_DIR) + "/sim_noise_free_turn_truth.txt");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream w(line);
    double v[11];
    for (double& x : v) w >> x;
    TruthRow r;
    r.p = {v[1], v[2], v[3]};
    r.v = {v[4], v[5], v[6]};
    r.R = Eigen::Quaterniond(v[7], v[8], v[9], v[10]).normalized().toRotationMatrix();
    rows[std::lround(v[0] * 10)] = r;
  }
  return rows;
}

TEST(ImuSampleStream, NoiseFreeTwinDeltas) {
  const std::map<long, TruthRow> truth = readTwinTruth();
  ASSERT_GE(truth.size(), 41u);
  ImuSampleStream stream;
  std::ifstream in(std::string(FIXLAG_TEST_DATA_DIR) + "/sim_noise_free_turn_imu.txt");
  std::string word;
  int samples = 0;
  while (in >> word) {
    double v[13];
    for (double& x : v) in >> x;
    ImuSample s = sample(v[0], {v[1], v[2], v[3]}, {v[4], v[5], v[6]});
    ASSERT_EQ(stream.push(s), ImuSampleFault::kNone);
    ++samples;
  }
  ASSERT_EQ(samples, 401);
  double yaw_turned = 0;
  for (long span : {1L, 10L}) {
    double worst_p = 0, worst_v = 0, worst_r = 0;
    for (long k = 600; k + span <= 640; ++k) {
      const TruthRow& a = truth.at(k);
      const TruthRow& b = truth.at(k + span);
      ImuPreintegration pim;
      ASSERT_TRUE(stream.integrate(k * 0.1, (k + span) * 0.1, pim).ok());
      const ImuNavState pred = predictWithImu(pim, {a.R, a.p, a.v}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), a.p);
      worst_p = std::max(worst_p, (pred.position - b.p).norm());
      worst_v = std::max(worst_v, (pred.velocity - b.v).norm());
      worst_r = std::max(worst_r, manifold::logSO3(b.R.transpose() * pred.attitude).norm());
      if (span == 10) yaw_turned = std::max(yaw_turned, manifold::logSO3(a.R.transpose() * b.R).norm());
    }
    // The simulator's own RK4 check reaches 0.17 mm over 10 s. Measured
    // here: 0.1 s 1.2e-5 m, 1.2e-6 m/s, 3.1e-7 rad; 1 s 2.2e-5 m, 1.0e-5 m/s,
    // 2.9e-6 rad (holding the rotation at the start of each sample instead
    // gave 3e-3 m and 6e-3 m/s over 1 s).
    if (span == 1) {
      EXPECT_LE(worst_p, 5e-5) << "0.1 s";
      EXPECT_LE(worst_v, 1e-5) << "0.1 s";
      EXPECT_LE(worst_r, 1e-6) << "0.1 s";
    } else {
      EXPECT_LE(worst_p, 1e-4) << "1 s";
      EXPECT_LE(worst_v, 5e-5) << "1 s";
      EXPECT_LE(worst_r, 1e-5) << "1 s";
    }
    std::printf("span %.1f s: position %.2e m, velocity %.2e m/s, attitude %.2e rad\n", span * 0.1, worst_p, worst_v,
                worst_r);
  }
  EXPECT_GT(yaw_turned, 0.2);  // the excerpt does turn
}

TEST(PredictWithImu, ZeroesTheImuFactorResidual) {
  std::mt19937 rng(21);
  ImuPreintegration pim(Eigen::Vector3d(0.02, -0.01, 0.03), Eigen::Vector3d(1e-3, 2e-4, -5e-4));
  for (int k = 0; k < 100; ++k)
    pim.integrate(forceAt(0.01 * k), rateAt(0.01 * k), 0.01, Eigen::Vector3d::Constant(2e-4),
                  Eigen::Vector3d::Constant(3e-6));
  const Eigen::Vector3d p = test::receiverNearBerlin(rng);
  const Eigen::Matrix3d R = manifold::expSO3(Eigen::Vector3d(0.3, -1.0, 2.0));
  const Eigen::Vector3d v(8, -3, 0.5), ba(0.03, -0.02, 0.01), bg(5e-4, 1e-4, -2e-4);
  const ImuNavState j = predictWithImu(pim, {R, p, v}, ba, bg, p);
  const GnssStateLayout L = GnssStateLayout::imu(0);
  Eigen::VectorXd xi = Eigen::VectorXd::Zero(L.dim), xj = Eigen::VectorXd::Zero(L.dim);
  xi << p, v, ba, bg, 0, 0;
  xj << j.position, j.velocity, ba, bg, 0, 0;
  ImuFactor f(0, 1, 2, 3, L, pim, p);
  EXPECT_LE(test::residualAt(f, {quat(R), xi, quat(j.attitude), xj}).norm(), 1e-8);
}

// Re-integration: beyond the threshold the factor integrates its samples
// again at the (snapped) bias, giving exactly the factor built at that bias;
// the first-order correction alone is off by far more over 2 s of turning.
TEST(ImuFactorReintegration, MatchesTheFactorBuiltAtTheNewBias) {
  const Eigen::Vector3d ba0(0.02, -0.01, 0.03), bg0(1e-3, 2e-4, -5e-4);
  ImuPreintegration pim(ba0, bg0);
  pim.keepSteps();
  for (int k = 0; k < 200; ++k)
    pim.integrate(forceAt(0.01 * k), 3.0 * rateAt(0.01 * k), 0.01, Eigen::Vector3d::Constant(2e-4),
                  Eigen::Vector3d::Constant(3e-6));
  ASSERT_EQ(pim.steps().size(), 200u);
  const GnssStateLayout L = GnssStateLayout::imu(0);
  std::mt19937 rng(5);
  const Eigen::Vector3d p = test::receiverNearBerlin(rng);
  // A bias change of 0.1 m/s² and 0.02 rad/s, on the snapping grid (0.025, 1e-3).
  const Eigen::Vector3d ba1 = Eigen::Vector3d(0.125, -0.01, 0.025), bg1 = Eigen::Vector3d(0.021, 0.0, -0.001);
  const Eigen::Matrix3d R = manifold::expSO3(Eigen::Vector3d(0.1, 0.2, 1.0));
  const ImuNavState j = predictWithImu(pim.reintegrated(ba1, bg1), {R, p, Eigen::Vector3d(5, 1, 0)}, ba1, bg1, p);
  Eigen::VectorXd xi(L.dim), xj(L.dim);
  xi << p, Eigen::Vector3d(5, 1, 0), ba1, bg1, 0, 0;
  xj << j.position, j.velocity, ba1, bg1, 0, 0;
  const test::Point x{quat(R), xi, quat(j.attitude), xj};
  ImuFactor again(0, 1, 2, 3, L, pim, p, ImuReintegration{});
  ImuFactor first_order(0, 1, 2, 3, L, pim, p);
  ASSERT_TRUE(again.status().ok()) << again.status().message();
  EXPECT_LE(test::residualAt(again, x).norm(), 1e-8);  // the state predicted at the new bias
  EXPECT_EQ(again.reintegrations(), 1);
  test::residualAt(again, x);
  EXPECT_EQ(again.reintegrations(), 1) << "cached";
  EXPECT_GT(test::residualAt(first_order, x).norm(), 1e3 * std::max(test::residualAt(again, x).norm(), 1e-9));
  // Within the threshold: the original preintegration, no re-integration.
  Eigen::VectorXd xn = xi;
  xn.segment<3>(imu_state::kAccelBias) = ba0 + Eigen::Vector3d::Constant(0.01);
  xn.segment<3>(imu_state::kGyroBias) = bg0;
  ImuFactor near(0, 1, 2, 3, L, pim, p, ImuReintegration{});
  EXPECT_EQ((test::residualAt(near, {quat(R), xn, quat(j.attitude), xj}) -
             test::residualAt(first_order, {quat(R), xn, quat(j.attitude), xj}))
                .norm(),
            0.0);
  EXPECT_EQ(near.reintegrations(), 0);
  ImuPreintegration without(ba0, bg0);
  for (int k = 0; k < 5; ++k)
    without.integrate(forceAt(0.01 * k), rateAt(0.01 * k), 0.01, Eigen::Vector3d::Constant(2e-4),
                      Eigen::Vector3d::Constant(3e-6));
  test::expectInvalid(ImuFactor(0, 1, 2, 3, L, without, p, ImuReintegration{}), "ImuFactor", "kept no samples");
}

// Central differences on the manifold: SO(3) keys perturbed by x·Exp(h e_j).
void expectSo3JacobiansMatch(const Factor& f, const test::Point& x) {
  std::vector<Eigen::MatrixXd> Ja(x.size(), Eigen::MatrixXd::Constant(3, 3, 1e300));
  Eigen::VectorXd r(3);
  const auto ptrs = test::pointers(x);
  ASSERT_TRUE(f.evaluate(ptrs, r, Ja));
  for (std::size_t k = 0; k < x.size(); ++k)
    for (int j = 0; j < 3; ++j) {
      const double h = 1e-6;
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      test::Point xp = x, xm = x;
      d[j] = h;
      manifold::retract(VariableType::so3(), x[k].data(), d.data(), xp[k].data());
      d[j] = -h;
      manifold::retract(VariableType::so3(), x[k].data(), d.data(), xm[k].data());
      const Eigen::Vector3d col = (test::residualAt(f, xp) - test::residualAt(f, xm)) / (2 * h);
      EXPECT_LE((Ja[k].col(j) - col).cwiseAbs().maxCoeff(), 1e-6) << "key " << k << " column " << j;
    }
}

TEST(AttitudeFactors, ResidualsAndJacobians) {
  const Eigen::Matrix3d A = manifold::expSO3(Eigen::Vector3d(0.1, -0.2, 2.5));
  const Eigen::Matrix3d B = A * manifold::expSO3(Eigen::Vector3d(0.01, 0.02, -0.3));
  AttitudePriorFactor prior(1, A, Eigen::Vector3d(0.01, 0.01, 1.0));
  ASSERT_TRUE(prior.status().ok());
  EXPECT_LE((test::residualAt(prior, {quat(B)}) - Eigen::Vector3d(0.01, 0.02, -0.3)).norm(), 1e-12);
  expectSo3JacobiansMatch(prior, {quat(B)});
  ZeroRotationFactor zero(1, 2, 1e-3);
  ASSERT_TRUE(zero.status().ok());
  EXPECT_LE((test::residualAt(zero, {quat(A), quat(B)}) - Eigen::Vector3d(0.01, 0.02, -0.3)).norm(), 1e-12);
  EXPECT_LE(test::residualAt(zero, {quat(A), quat(A)}).norm(), 1e-12);
  expectSo3JacobiansMatch(zero, {quat(A), quat(B)});
}

// The pseudorange at the antenna p + R l: zero residual for a range made
// there, Jacobians (state, ISB variable, attitude) against central
// differences on the manifold.
TEST(PseudorangeLeverArm, ResidualAndJacobians) {
  std::mt19937 rng(8);
  const Eigen::Vector3d p = test::receiverNearBerlin(rng);
  const Eigen::Vector3d sat = test::satelliteAbove(rng, p);
  const Eigen::Matrix3d R = manifold::expSO3(Eigen::Vector3d(0.05, -0.1, 1.2));
  const Eigen::Vector3d l(1.2, -0.4, 1.5);
  const GnssStateLayout L{imu_state::dim(0), imu_state::kPosition, imu_state::kVelocity, -1, imu_state::kClock,
                          imu_state::kDrift, -1, 1, imu_state::kAccelBias, imu_state::kGyroBias};
  Eigen::VectorXd x = Eigen::VectorXd::Zero(L.dim);
  x.head<3>() = p;
  x[imu_state::kClock] = 1234.5;
  const Eigen::VectorXd isb = Eigen::VectorXd::Constant(1, -7.0);
  const double rho = predictPseudorange(sat, p + R * l, 1234.5, -7.0);
  PseudorangeFactor f(1, 2, 3, l, L, sat, rho, 4.0, 0);
  ASSERT_TRUE(f.status().ok()) << f.status().message();
  EXPECT_EQ(f.keys().size(), 3u);
  EXPECT_TRUE(f.hasIsbKey() && f.hasAttitude());
  EXPECT_LE(std::abs(test::residualAt(f, {x, isb, quat(R)})[0]), 1e-6);
  // Ignoring the lever arm is off by about its projection on the line of sight.
  PseudorangeFactor plain(1, 2, L, sat, rho, 4.0, 0);
  EXPECT_GT(std::abs(test::residualAt(plain, {x, isb})[0]), 0.1);
  std::vector<Eigen::MatrixXd> Ja{Eigen::MatrixXd(1, L.dim), Eigen::MatrixXd(1, 1), Eigen::MatrixXd(1, 3)};
  Eigen::VectorXd r(1);
  const test::Point pt{x, isb, quat(R)};
  const auto ptrs = test::pointers(pt);
  ASSERT_TRUE(f.evaluate(ptrs, r, Ja));
  // Steps large enough that the 2e7 m range's round-off (4e-9 m) stays small.
  for (int j = 0; j < 3; ++j) {  // attitude, on the manifold
    const double h = 1e-3;
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    test::Point xp = pt, xm = pt;
    d[j] = h;
    manifold::retract(VariableType::so3(), pt[2].data(), d.data(), xp[2].data());
    d[j] = -h;
    manifold::retract(VariableType::so3(), pt[2].data(), d.data(), xm[2].data());
    const double fd = (test::residualAt(f, xp)[0] - test::residualAt(f, xm)[0]) / (2 * h);
    EXPECT_NEAR(Ja[2](0, j), fd, 1e-5) << j;  // truncation ~ h² |l|
  }
  for (int j = 0; j < 3; ++j) {  // position
    test::Point xp = pt, xm = pt;
    xp[0][j] += 0.1;
    xm[0][j] -= 0.1;
    EXPECT_NEAR(Ja[0](0, j), (test::residualAt(f, xp)[0] - test::residualAt(f, xm)[0]) / 0.2, 1e-7) << j;
  }
  EXPECT_EQ(Ja[0](0, imu_state::kClock), 1.0);
  EXPECT_EQ(Ja[1](0, 0), 1.0);
  // The reference constellation: no ISB variable, keys (state, attitude).
  PseudorangeFactor ref(1, 0, 3, l, L, sat, predictPseudorange(sat, p + R * l, 1234.5), 4.0, -1);
  ASSERT_TRUE(ref.status().ok()) << ref.status().message();
  EXPECT_LE(std::abs(test::residualAt(ref, {x, quat(R)})[0]), 1e-6);
  test::expectInvalid(PseudorangeFactor(1, 0, 1, l, L, sat, rho, 4.0, -1), "PseudorangeFactor", "keys must differ");
}

TEST(AttitudeFactors, RejectBadConstruction) {
  test::expectInvalid(AttitudePriorFactor(1, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, -1, 0.1)),
                      "AttitudePriorFactor", "sigma");
  test::expectInvalid(AttitudePriorFactor(1, 2.0 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(0.1)),
                      "AttitudePriorFactor", "not a rotation");
  test::expectInvalid(ZeroRotationFactor(1, 1, 0.1), "ZeroRotationFactor", "same");
  test::expectInvalid(ZeroRotationFactor(1, 2, 0.0), "ZeroRotationFactor", "sigma");
}

}  // namespace
}  // namespace fixlag
