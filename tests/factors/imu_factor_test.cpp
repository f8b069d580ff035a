#include "fixlag/factors/imu_factor.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "factor_test_util.hpp"
#include "fixlag/core/manifold.hpp"
#include "fixlag/common/constants.hpp"
#include "fixlag/factors/gravitation.hpp"
#include "fixlag/factors/imu_preintegration.hpp"
#include "fixlag/factors/random_walk_factor.hpp"

namespace fixlag {
namespace {

const GnssStateLayout kLayout = GnssStateLayout::imu(1);
const Eigen::Vector3d kEarthRate(0, 0, kEarthRotationRate);

Eigen::VectorXd quat(const Eigen::Matrix3d& R) {
  Eigen::VectorXd q(4);
  manifold::matrixToQuaternion(R, q.data());
  return q;
}

Eigen::VectorXd imuState(const Eigen::Vector3d& p, const Eigen::Vector3d& v, const Eigen::Vector3d& ba,
                         const Eigen::Vector3d& bg) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(kLayout.dim);
  x.segment<3>(imu_state::kPosition) = p;
  x.segment<3>(imu_state::kVelocity) = v;
  x.segment<3>(imu_state::kAccelBias) = ba;
  x.segment<3>(imu_state::kGyroBias) = bg;
  x[imu_state::kClock] = 1e5;
  return x;
}

// Ground truth by fine integration of the ECEF mechanization
//   Ṙ = R [ω_b]× - [ω_ie]× R,  v̇ = R f + g(p) - 2 ω_ie × v - ω_ie × (ω_ie × p),  ṗ = v
// (RK4, inputs held constant over each sample as the IMU reports them).
struct NavState {
  Eigen::Matrix3d R;
  Eigen::Vector3d p, v;
};

NavState derivative(const NavState& s, const Eigen::Vector3d& f, const Eigen::Vector3d& w) {
  const Eigen::Matrix3d Om = manifold::hat(kEarthRate);
  NavState d;
  d.R = s.R * manifold::hat(w) - Om * s.R;
  d.p = s.v;
  d.v = s.R * f + gravitationEcef(s.p) - 2.0 * Om * s.v - Om * Om * s.p;
  return d;
}

NavState rk4(const NavState& s, const Eigen::Vector3d& f, const Eigen::Vector3d& w, double h) {
  auto add = [](const NavState& a, const NavState& d, double k) {
    return NavState{a.R + k * d.R, a.p + k * d.p, a.v + k * d.v};
  };
  const NavState k1 = derivative(s, f, w);
  const NavState k2 = derivative(add(s, k1, h / 2), f, w);
  const NavState k3 = derivative(add(s, k2, h / 2), f, w);
  const NavState k4 = derivative(add(s, k3, h), f, w);
  NavState out{s.R + h / 6 * (k1.R + 2 * k2.R + 2 * k3.R + k4.R), s.p + h / 6 * (k1.p + 2 * k2.p + 2 * k3.p + k4.p),
               s.v + h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v)};
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(out.R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  out.R = svd.matrixU() * svd.matrixV().transpose();  // stay on SO(3)
  return out;
}

Eigen::Matrix3d randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return manifold::expSO3(Eigen::Vector3d(n(rng), n(rng), n(rng)));
}

TEST(Gravitation, MagnitudeNearBerlin) {
  std::mt19937 rng(1);
  const Eigen::Vector3d p = test::receiverNearBerlin(rng, 0.0);
  const Eigen::Vector3d g = gravitationEcef(p);
  // Apparent gravity (with the centrifugal term) at 52.5°N is ≈ 9.8127 m/s².
  const Eigen::Vector3d apparent = g - kEarthRate.cross(kEarthRate.cross(p));
  EXPECT_NEAR(apparent.norm(), 9.8127, 3e-3);
  // Points nearly at the centre; J2 is a small correction to the point mass.
  const Eigen::Vector3d point_mass = -kEarthGravitationalConstant / std::pow(p.norm(), 3) * p;
  EXPECT_LT((g - point_mass).norm(), 0.05);
  EXPECT_GT((g - point_mass).norm(), 1e-3);
}

TEST(ImuFactor, StationaryReceiverHasZeroResidual) {
  std::mt19937 rng(2);
  const Eigen::Vector3d p = test::receiverNearBerlin(rng, 0.0);
  const Eigen::Matrix3d R = randomRotation(rng);
  const Eigen::Matrix3d Om = manifold::hat(kEarthRate);
  // At rest on the rotating earth the IMU senses the earth rate and the
  // reaction to apparent gravity.
  const Eigen::Vector3d w_b = R.transpose() * kEarthRate;
  const Eigen::Vector3d f_b = R.transpose() * (Om * Om * p - gravitationEcef(p));
  ImuPreintegration pim;
  for (int k = 0; k < 100; ++k)
    ASSERT_TRUE(pim.integrate(f_b, w_b, 0.01, Eigen::Vector3d::Constant(1e-4), Eigen::Vector3d::Constant(1e-6)));
  EXPECT_NEAR(pim.dt(), 1.0, 1e-12);
  ImuFactor f(symbol('r', 0), symbol('x', 0), symbol('r', 1), symbol('x', 1), kLayout, pim, p);
  const Eigen::VectorXd x = imuState(p, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Eigen::VectorXd r = test::residualAt(f, {quat(R), x, quat(R), x});
  EXPECT_LE(r.segment<3>(0).norm(), 1e-9);
  EXPECT_LE(r.segment<3>(3).norm(), 1e-5);  // left Riemann sum of a turning body: ~4e-6
  EXPECT_LE(r.segment<3>(6).norm(), 1e-5);
  // Without earth rotation in the model this would be off by ω_ie×... ≫ 1e-5:
  // check the residual reacts to a wrong attitude at j of 1e-5 rad.
  const Eigen::Matrix3d Rj = R * manifold::expSO3(Eigen::Vector3d(1e-5, 0, 0));
  EXPECT_NEAR(test::residualAt(f, {quat(R), x, quat(Rj), x}).segment<3>(0).norm(), 1e-5, 1e-8);
}

TEST(ImuFactor, MovingVehicleMatchesEcefMechanization) {
  std::mt19937 rng(3);
  NavState s{randomRotation(rng), test::receiverNearBerlin(rng, 0.0), Eigen::Vector3d(12.0, -15.0, 1.0)};
  const NavState s0 = s;
  ImuPreintegration pim;
  const double h = 1e-4;
  for (int k = 0; k < 10000; ++k) {
    const double t = k * h;
    // Specific force and rate in the body frame: gravity reaction plus manoeuvres.
    const Eigen::Vector3d f = s.R.transpose() * (-gravitationEcef(s.p)) +
                              Eigen::Vector3d(1.0 * std::sin(2 * t), 0.5, -0.3 * std::cos(3 * t));
    const Eigen::Vector3d w(0.02, -0.05 * std::cos(t), 0.1 + 0.05 * std::sin(4 * t));
    ASSERT_TRUE(pim.integrate(f, w, h, Eigen::Vector3d::Constant(1e-4), Eigen::Vector3d::Constant(1e-6)));
    s = rk4(s, f, w, h);
  }
  ImuFactor fac(0, 1, 2, 3, kLayout, pim, s0.p);
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  const Eigen::VectorXd r =
      test::residualAt(fac, {quat(s0.R), imuState(s0.p, s0.v, z, z), quat(s.R), imuState(s.p, s.v, z, z)});
  EXPECT_LE(r.segment<3>(0).norm(), 1e-7) << r.transpose();
  // Coriolis alone is 2|ω_ie × v| ≈ 2.8e-3 m/s here; the tolerance is far below.
  EXPECT_LE(r.segment<3>(3).norm(), 2e-4) << r.transpose();
  EXPECT_LE(r.segment<3>(6).norm(), 2e-4) << r.transpose();
  EXPECT_GT(s.p.norm(), 0);
}

TEST(ImuFactor, BiasCorrectionMatchesReintegration) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d ba0(0.05, -0.02, 0.1), bg0(1e-3, -2e-3, 5e-4);
  const Eigen::Vector3d dba(0.01, 0.02, -0.01), dbg(2e-4, -1e-4, 3e-4);
  ImuPreintegration at_guess(ba0, bg0), at_true(ba0 + dba, bg0 + dbg);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d f(n(rng), n(rng), 9.8 + n(rng)), w(0.3 * n(rng), 0.3 * n(rng), 0.3 * n(rng));
    at_guess.integrate(f, w, 0.01, Eigen::Vector3d::Constant(1e-4), Eigen::Vector3d::Constant(1e-6));
    at_true.integrate(f, w, 0.01, Eigen::Vector3d::Constant(1e-4), Eigen::Vector3d::Constant(1e-6));
  }
  const Eigen::Matrix3d dR = at_guess.deltaR() * manifold::expSO3(at_guess.dR_dbg() * dbg);
  EXPECT_LE(manifold::logSO3(dR.transpose() * at_true.deltaR()).norm(), 1e-7);
  const Eigen::Vector3d dV = at_guess.deltaV() + at_guess.dV_dba() * dba + at_guess.dV_dbg() * dbg;
  const Eigen::Vector3d dP = at_guess.deltaP() + at_guess.dP_dba() * dba + at_guess.dP_dbg() * dbg;
  EXPECT_LE((dV - at_true.deltaV()).norm(), 1e-5);
  EXPECT_LE((dP - at_true.deltaP()).norm(), 1e-5);
  // The first-order correction beats ignoring the bias change by orders of magnitude.
  EXPECT_GT((at_guess.deltaV() - at_true.deltaV()).norm(), 1e-3);
}

// Central differences on the manifold: SO(3) keys perturbed by x·Exp(h e_j).
std::vector<Eigen::MatrixXd> manifoldNumericJacobians(const Factor& f, const test::Point& x,
                                                      const std::vector<VariableType>& types) {
  std::vector<Eigen::MatrixXd> J;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const int n = types[k].dim;
    Eigen::MatrixXd Jk(f.residualDim(), n);
    for (int j = 0; j < n; ++j) {
      const double h = types[k].kind == ManifoldKind::kSO3 ? 1e-6 : std::max(1e-4, 1e-7 * std::abs(x[k][j]));
      Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
      test::Point xp = x, xm = x;
      d[j] = h;
      manifold::retract(types[k], x[k].data(), d.data(), xp[k].data());
      d[j] = -h;
      manifold::retract(types[k], x[k].data(), d.data(), xm[k].data());
      Jk.col(j) = (test::residualAt(f, xp) - test::residualAt(f, xm)) / (2 * h);
    }
    J.push_back(Jk);
  }
  return J;
}

TEST(ImuFactor, JacobiansMatchFiniteDifferences) {
  for (unsigned seed : {5u, 6u, 7u}) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    ImuPreintegration pim(Eigen::Vector3d(0.05, -0.02, 0.1), Eigen::Vector3d(1e-3, -2e-3, 5e-4));
    for (int k = 0; k < 40; ++k)
      pim.integrate(Eigen::Vector3d(n(rng), n(rng), 9.8 + n(rng)), 0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng)),
                    0.005, Eigen::Vector3d::Constant(1e-4), Eigen::Vector3d::Constant(1e-6));
    const Eigen::Vector3d p = test::receiverNearBerlin(rng);
    ImuFactor f(0, 1, 2, 3, kLayout, pim, p);
    const Eigen::Vector3d v(10 * n(rng), 10 * n(rng), n(rng));
    const test::Point x{quat(randomRotation(rng)),
                        imuState(p, v, Eigen::Vector3d(0.06, -0.01, 0.08), Eigen::Vector3d(2e-3, -1e-3, 1e-3)),
                        quat(randomRotation(rng)),
                        imuState(p + 0.2 * v + Eigen::Vector3d(n(rng), n(rng), n(rng)), v + Eigen::Vector3d(n(rng), 0, 0),
                                 Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero())};
    const std::vector<VariableType> types{VariableType::so3(), VariableType::vector(kLayout.dim),
                                          VariableType::so3(), VariableType::vector(kLayout.dim)};
    // Jacobians are sized by tangent dimension (3 for the attitudes).
    std::vector<Eigen::MatrixXd> Ja;
    for (const auto& t : types) Ja.emplace_back(Eigen::MatrixXd::Constant(9, t.dim, 1e300));
    Eigen::VectorXd r(9);
    const auto ptrs = test::pointers(x);
    ASSERT_TRUE(f.evaluate(ptrs, r, Ja));
    EXPECT_EQ((r - test::residualAt(f, x)).cwiseAbs().maxCoeff(), 0.0);
    const auto Jn = manifoldNumericJacobians(f, x, types);
    for (std::size_t k = 0; k < 4; ++k) {
      const double scale = 1.0 + Ja[k].cwiseAbs().maxCoeff();
      EXPECT_LE((Ja[k] - Jn[k]).cwiseAbs().maxCoeff(), 1e-5 * scale)
          << "seed " << seed << " key " << k << "\nanalytic\n" << Ja[k] << "\nnumeric\n" << Jn[k];
    }
  }
}

TEST(ImuFactor, RejectsBadConstruction) {
  const Eigen::Vector3d p(3.8e6, 0.9e6, 5.0e6);
  test::expectInvalid(ImuFactor(0, 1, 2, 3, kLayout, ImuPreintegration{}, p), "ImuFactor", "no samples");
  ImuPreintegration pim;  // ten samples: a positive definite covariance
  for (int k = 0; k < 10; ++k)
    ASSERT_TRUE(pim.integrate(Eigen::Vector3d(0, 0, 9.8), Eigen::Vector3d::Zero(), 0.01,
                              Eigen::Vector3d::Constant(1e-4), Eigen::Vector3d::Constant(1e-6)));
  EXPECT_TRUE(ImuFactor(0, 1, 2, 3, kLayout, pim, p).status().ok());
  test::expectInvalid(ImuFactor(0, 1, 2, 3, GnssStateLayout::constantVelocity(0), pim, p), "ImuFactor",
                      "lacks velocity or an IMU bias");
  test::expectInvalid(ImuFactor(0, 1, 2, 3, kLayout, pim, Eigen::Vector3d::Zero()), "ImuFactor",
                      "gravity reference");
  // Zero sample noise leaves a singular covariance: the noise model's reason, in context.
  ImuPreintegration noiseless;
  ASSERT_TRUE(noiseless.integrate(Eigen::Vector3d(0, 0, 9.8), Eigen::Vector3d::Zero(), 0.01,
                                  Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
  test::expectInvalid(ImuFactor(0, 1, 2, 3, kLayout, noiseless, p),
                      "ImuFactor: preintegration covariance", "positive definite");
}

TEST(RandomWalkFactor, ImuBiasWalk) {
  std::mt19937 rng(8);
  Eigen::VectorXd rates(6);
  rates << 1e-6, 1e-6, 1e-6, 1e-8, 1e-8, 1e-8;
  RandomWalkFactor f(1, 3, kLayout.dim, imu_state::kAccelBias, rates, 0.1);
  const Eigen::VectorXd a = imuState(test::receiverNearBerlin(rng), Eigen::Vector3d::Ones(),
                                     Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(1e-3, 2e-3, 3e-3));
  Eigen::VectorXd b = a;
  b.segment<6>(imu_state::kAccelBias) += Eigen::VectorXd::LinSpaced(6, 0.01, 0.06);
  const Eigen::VectorXd r = test::residualAt(f, {a, b});
  EXPECT_LE((r - Eigen::VectorXd::LinSpaced(6, 0.01, 0.06)).norm(), 1e-12);
  EXPECT_NEAR(f.noise().sqrtInformationMatrix()(0, 0), 1.0 / std::sqrt(1e-7), 1e-6);
  test::expectJacobiansMatch(f, {a, b}, 1e-6, 1e-3);
}

}  // namespace
}  // namespace fixlag
