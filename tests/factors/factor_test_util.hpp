// Test helpers: evaluate a factor, central finite-difference Jacobians, and
// random realistic GNSS geometry.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "fixlag/core/factor.hpp"
#include "fixlag/common/geodesy.hpp"

namespace fixlag::test {

// Values of each key of a factor, as plain vectors.
using Point = std::vector<Eigen::VectorXd>;

inline std::vector<const double*> pointers(const Point& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  return p;
}

// A construction that must fail: the factor is invalid with a message that
// starts with `factor` (the class that found the fault) and contains
// `fragment`, and it refuses to evaluate, even at a point of a plausible size.
inline void expectInvalid(const Factor& f, const std::string& factor, const std::string& fragment) {
  EXPECT_FALSE(f.status().ok());
  EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument);
  const std::string& m = f.status().message();
  EXPECT_EQ(m.rfind(factor + ": ", 0), 0u) << m;
  EXPECT_NE(m.find(fragment), std::string::npos) << m;
  EXPECT_NE(m.find("; give"), std::string::npos) << "the message says what to give: " << m;
  const std::vector<double> zeros(64, 0.0);
  std::vector<const double*> x(f.keys().size(), zeros.data());
  Eigen::VectorXd r = Eigen::VectorXd::Zero(f.residualDim());
  EXPECT_FALSE(f.evaluate(x, r, {}));
  EXPECT_FALSE(f.whitened(x, r, {}));
}

inline Eigen::VectorXd residualAt(const Factor& f, const Point& x) {
  EXPECT_TRUE(f.status().ok()) << f.status().message();
  Eigen::VectorXd r(f.residualDim());
  const auto p = pointers(x);
  EXPECT_TRUE(f.evaluate(p, r, {}));
  return r;
}

inline std::vector<Eigen::MatrixXd> analyticJacobians(const Factor& f, const Point& x) {
  std::vector<Eigen::MatrixXd> J;
  for (const auto& v : x) J.emplace_back(Eigen::MatrixXd::Constant(f.residualDim(), v.size(), 1e300));
  Eigen::VectorXd r(f.residualDim());
  const auto p = pointers(x);
  EXPECT_TRUE(f.evaluate(p, r, J));
  // The residual must not depend on whether Jacobians were requested.
  EXPECT_EQ((r - residualAt(f, x)).cwiseAbs().maxCoeff(), 0.0);
  return J;
}

// Central differences with a step relative to each coordinate's magnitude
// (never below `min_step`, so that round-off in large intermediate numbers,
// e.g. a 2e7 m range, stays small against the step).
inline std::vector<Eigen::MatrixXd> numericJacobians(const Factor& f, const Point& x,
                                                     double min_step = 1e-6, double rel_step = 1e-6) {
  std::vector<Eigen::MatrixXd> J;
  for (std::size_t k = 0; k < x.size(); ++k) {
    Eigen::MatrixXd Jk(f.residualDim(), x[k].size());
    for (int j = 0; j < x[k].size(); ++j) {
      const double h = std::max(min_step, rel_step * std::abs(x[k][j]));
      Point xp = x, xm = x;
      xp[k][j] += h;
      xm[k][j] -= h;
      Jk.col(j) = (residualAt(f, xp) - residualAt(f, xm)) / (xp[k][j] - xm[k][j]);
    }
    J.push_back(Jk);
  }
  return J;
}

// Max-norm of the difference relative to (1 + max-norm of the analytic one).
inline void expectJacobiansMatch(const Factor& f, const Point& x, double tol = 1e-6,
                                 double min_step = 1e-6, double rel_step = 1e-6) {
  const auto Ja = analyticJacobians(f, x);
  const auto Jn = numericJacobians(f, x, min_step, rel_step);
  ASSERT_EQ(Ja.size(), Jn.size());
  for (std::size_t k = 0; k < Ja.size(); ++k) {
    const double scale = 1.0 + Ja[k].cwiseAbs().maxCoeff();
    EXPECT_LE((Ja[k] - Jn[k]).cwiseAbs().maxCoeff(), tol * scale)
        << "key " << k << "\nanalytic\n" << Ja[k] << "\nnumeric\n" << Jn[k];
  }
}

// A receiver near Berlin, up to `spread` metres away.
inline Eigen::Vector3d receiverNearBerlin(std::mt19937& rng, double spread = 5000.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double deg = M_PI / 180.0;
  Geodetic g{52.5096 * deg, 13.3762 * deg, 40.0};
  return geodeticToEcef(g) + spread * Eigen::Vector3d(u(rng), u(rng), 0.05 * u(rng));
}

// A satellite at GNSS orbit radius (~2.66e7 m) above the local horizon of
// `receiver`, at least `min_elevation_deg` up.
inline Eigen::Vector3d satelliteAbove(std::mt19937& rng, const Eigen::Vector3d& receiver,
                                      double min_elevation_deg = 10.0) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Matrix3d R = ecefToEnuRotation(receiver);  // rows E, N, U
  for (;;) {
    const double az = 2.0 * M_PI * u(rng);
    const double el = (min_elevation_deg + (90.0 - min_elevation_deg) * u(rng)) * M_PI / 180.0;
    const Eigen::Vector3d dir_enu(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));
    const Eigen::Vector3d dir = R.transpose() * dir_enu;
    // Distance d along dir such that |receiver + d dir| = orbit radius.
    const double radius = 26.56e6;
    const double b = receiver.dot(dir);
    const double c = receiver.squaredNorm() - radius * radius;
    const double d = -b + std::sqrt(b * b - c);
    return receiver + d * dir;
  }
}

}  // namespace fixlag::test
