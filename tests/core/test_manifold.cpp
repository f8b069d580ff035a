// Manifold operations against closed forms and central finite differences.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <vector>

#include "fixlag/core/manifold.hpp"

namespace fixlag {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Central differences of a map R³ → R³ at 0.
Matrix3d numericJacobian(const std::function<Vector3d(const Vector3d&)>& f, double h = 1e-6) {
  Matrix3d J;
  for (int i = 0; i < 3; ++i) {
    Vector3d e = Vector3d::Zero();
    e[i] = h;
    J.col(i) = (f(e) - f(-e)) / (2 * h);
  }
  return J;
}

// Independent reference for Exp: Eigen's angle-axis.
Matrix3d referenceExp(const Vector3d& w) {
  const double t = w.norm();
  if (t == 0) return Matrix3d::Identity();
  return Eigen::AngleAxisd(t, w / t).toRotationMatrix();
}

Eigen::Vector4d quat(const Vector3d& w) {
  Eigen::Vector4d q;
  manifold::matrixToQuaternion(referenceExp(w), q.data());
  return q;
}

const VariableType kSO3 = VariableType::so3();

std::vector<Vector3d> sampleVectors() {
  return {Vector3d(0.3, -0.2, 0.1), Vector3d(1.2, 0.4, -0.7), Vector3d(-2.0, 1.0, 1.5),
          Vector3d(1e-9, -2e-9, 5e-10), Vector3d(0, 0, 0), Vector3d(0.0, 2.9, 0.5)};
}

TEST(Manifold, VectorRetractLocalRoundTrip) {
  const VariableType t = VariableType::vector(4);
  Eigen::Vector4d x(1, -2, 3, 0.5), d(0.1, 0.2, -0.3, 4), y, back;
  manifold::retract(t, x.data(), d.data(), y.data());
  EXPECT_TRUE(y.isApprox(x + d));
  manifold::local(t, x.data(), y.data(), back.data());
  EXPECT_TRUE(back.isApprox(d));
  EXPECT_TRUE(manifold::localJacobianWrtY(t, x.data(), y.data()).isIdentity());
  EXPECT_TRUE((-manifold::localJacobianWrtX(t, x.data(), y.data())).isIdentity());
  EXPECT_TRUE(manifold::identity(t).isZero());
}

TEST(Manifold, ExpMatchesAngleAxis) {
  for (const Vector3d& w : sampleVectors())
    EXPECT_TRUE(manifold::expSO3(w).isApprox(referenceExp(w), 1e-12)) << w.transpose();
}

TEST(Manifold, LogInvertsExpIncludingNearZeroAndPi) {
  std::vector<Vector3d> ws = sampleVectors();
  const Vector3d axis = Vector3d(1, 2, -2).normalized();
  for (double eps : {1e-3, 1e-5, 1e-7, 1e-9}) ws.push_back((M_PI - eps) * axis);
  ws.push_back(1e-12 * axis);
  for (const Vector3d& w : ws) {
    const Vector3d back = manifold::logSO3(referenceExp(w));
    EXPECT_LE((back - w).norm(), 1e-6 * std::max(1.0, w.norm())) << w.transpose();
    // Whatever sign log picks at π, it must be a rotation vector of the same
    // rotation. 1e-8 leaves room for an acos-based angle near π; the axis must
    // not carry an O(π − θ) error.
    EXPECT_TRUE(referenceExp(back).isApprox(referenceExp(w), 1e-8))
        << "w = " << w.transpose() << ", log = " << back.transpose();
    EXPECT_LE(back.norm(), M_PI + 1e-12);
  }
  // Exactly π: either ±axis is right.
  const Vector3d back = manifold::logSO3(referenceExp(M_PI * axis));
  EXPECT_NEAR(back.norm(), M_PI, 1e-7);
  EXPECT_TRUE(referenceExp(back).isApprox(referenceExp(M_PI * axis), 1e-8));
}

TEST(Manifold, QuaternionMatrixRoundTrip) {
  for (const Vector3d& w : sampleVectors()) {
    const Eigen::Vector4d q = quat(w);
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_TRUE(manifold::quaternionToMatrix(q.data()).isApprox(referenceExp(w), 1e-12));
  }
}

TEST(Manifold, SO3RetractLocalRoundTrip) {
  for (const Vector3d& a : sampleVectors())
    for (const Vector3d& d : sampleVectors()) {
      const Eigen::Vector4d x = quat(a);
      Eigen::Vector4d y;
      manifold::retract(kSO3, x.data(), d.data(), y.data());
      // Right perturbation: R_y = R_x Exp(d).
      EXPECT_TRUE(manifold::quaternionToMatrix(y.data())
                      .isApprox(referenceExp(a) * referenceExp(d), 1e-12));
      Vector3d back;
      manifold::local(kSO3, x.data(), y.data(), back.data());
      EXPECT_LE((back - d).norm(), 1e-9 * std::max(1.0, d.norm()));
      EXPECT_TRUE(manifold::isValid(kSO3, y.data()));
    }
  Eigen::Vector4d bad(1, 1, 0, 0);
  EXPECT_FALSE(manifold::isValid(kSO3, bad.data()));
}

TEST(Manifold, RightJacobianAgainstFiniteDifferences) {
  for (const Vector3d& w : sampleVectors()) {
    // Exp(w + dw) = Exp(w) Exp(Jr dw)  ⇒  Jr = ∂ Log(Exp(w)ᵀ Exp(w + dw)) / ∂dw.
    const Matrix3d Rw = referenceExp(w);
    const Matrix3d Jr_num = numericJacobian(
        [&](const Vector3d& dw) { return manifold::logSO3(Rw.transpose() * referenceExp(w + dw)); });
    EXPECT_TRUE(manifold::rightJacobianSO3(w).isApprox(Jr_num, 1e-7)) << w.transpose();
    // Log(Exp(w) Exp(dw)) = w + Jr⁻¹ dw.
    const Matrix3d Jri_num = numericJacobian(
        [&](const Vector3d& dw) { return manifold::logSO3(Rw * referenceExp(dw)); });
    EXPECT_TRUE(manifold::rightJacobianInverseSO3(w).isApprox(Jri_num, 1e-7)) << w.transpose();
    EXPECT_TRUE((manifold::rightJacobianSO3(w) * manifold::rightJacobianInverseSO3(w))
                    .isApprox(Matrix3d::Identity(), 1e-10));
  }
}

TEST(Manifold, LocalJacobiansAgainstFiniteDifferences) {
  for (const Vector3d& a : sampleVectors())
    for (const Vector3d& b : {Vector3d(0.2, 0.1, -0.3), Vector3d(-1.0, 0.5, 1.1), Vector3d(1e-8, 0, 0)}) {
      const Eigen::Vector4d x = quat(a);
      Eigen::Vector4d y;
      manifold::retract(kSO3, x.data(), b.data(), y.data());  // local(x, y) = b, well inside π
      auto localAt = [&](const Eigen::Vector4d& p, const Eigen::Vector4d& q) {
        Vector3d d;
        manifold::local(kSO3, p.data(), q.data(), d.data());
        return d;
      };
      auto moved = [&](const Eigen::Vector4d& p, const Vector3d& e) {
        Eigen::Vector4d out;
        manifold::retract(kSO3, p.data(), e.data(), out.data());
        return out;
      };
      const Matrix3d Jy_num = numericJacobian([&](const Vector3d& e) { return localAt(x, moved(y, e)); });
      const Matrix3d Jx_num = numericJacobian([&](const Vector3d& e) { return localAt(moved(x, e), y); });
      const Matrix3d Jy = manifold::localJacobianWrtY(kSO3, x.data(), y.data());
      const Matrix3d Jx = manifold::localJacobianWrtX(kSO3, x.data(), y.data());
      EXPECT_TRUE(Jy.isApprox(Jy_num, 1e-7)) << a.transpose() << " | " << b.transpose();
      EXPECT_TRUE(Jx.isApprox(Jx_num, 1e-7)) << a.transpose() << " | " << b.transpose();
    }
}

TEST(Manifold, HatIsCrossProduct) {
  const Vector3d a(1, -2, 0.5), b(0.3, 0.7, -1.1);
  EXPECT_TRUE((manifold::hat(a) * b).isApprox(a.cross(b)));
  EXPECT_TRUE(manifold::identity(kSO3).isApprox(Eigen::Vector4d(1, 0, 0, 0)));
}

}  // namespace
}  // namespace fixlag
