#include "fixlag/core/manifold.hpp"

#include <cmath>

namespace fixlag::manifold {

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return W;
}

Eigen::Matrix3d expSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d W = hat(w);
  if (theta2 < 1e-16) return Eigen::Matrix3d::Identity() + W + 0.5 * W * W;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() + (std::sin(theta) / theta) * W +
         ((1.0 - std::cos(theta)) / theta2) * W * W;
}

Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  // v = 2 sin θ · axis from the antisymmetric part; θ from atan2, which stays
  // well conditioned where acos of a trace near −1 does not.
  const Eigen::Vector3d v(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double s2 = v.norm();  // 2 sin θ
  const double c2 = R.trace() - 1.0;  // 2 cos θ
  const double theta = std::atan2(s2, c2);
  if (theta < 1e-8) return 0.5 * v;
  if (theta < M_PI - 1e-3) return (theta / s2) * v;
  // Near π sin θ vanishes: the axis comes from the symmetric part,
  // (R + Rᵀ)/2 = cos θ I + (1 − cos θ) a aᵀ; the sign from v.
  const double c = std::cos(theta);
  const Eigen::Matrix3d aat = (0.5 * (R + R.transpose()) - c * Eigen::Matrix3d::Identity()) / (1.0 - c);
  int i = 0;
  aat.diagonal().maxCoeff(&i);
  Eigen::Vector3d axis = aat.col(i) / std::sqrt(std::max(aat(i, i), 1e-300));
  axis.normalize();
  if (axis.dot(v) < 0) axis = -axis;
  return theta * axis;
}

Eigen::Matrix3d rightJacobianSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d W = hat(w);
  if (theta2 < 1e-12) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() - ((1.0 - std::cos(theta)) / theta2) * W +
         ((theta - std::sin(theta)) / (theta2 * theta)) * W * W;
}

Eigen::Matrix3d rightJacobianInverseSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d W = hat(w);
  if (theta2 < 1e-12) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 12.0;
  const double theta = std::sqrt(theta2);
  const double k = 1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() + 0.5 * W + k * W * W;
}

Eigen::Matrix3d quaternionToMatrix(const double* q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

void matrixToQuaternion(const Eigen::Matrix3d& R, double* q) {
  Eigen::Quaterniond quat(R);
  quat.normalize();
  if (quat.w() < 0) quat.coeffs() *= -1.0;  // one representative of ±q
  q[0] = quat.w();
  q[1] = quat.x();
  q[2] = quat.y();
  q[3] = quat.z();
}

void retract(const VariableType& type, const double* x, const double* d, double* y) {
  if (type.kind == ManifoldKind::kVector) {
    for (int i = 0; i < type.dim; ++i) y[i] = x[i] + d[i];
    return;
  }
  const Eigen::Matrix3d R = quaternionToMatrix(x) * expSO3(Eigen::Vector3d(d[0], d[1], d[2]));
  matrixToQuaternion(R, y);
}

void local(const VariableType& type, const double* x, const double* y, double* d) {
  if (type.kind == ManifoldKind::kVector) {
    for (int i = 0; i < type.dim; ++i) d[i] = y[i] - x[i];
    return;
  }
  const Eigen::Vector3d w = logSO3(quaternionToMatrix(x).transpose() * quaternionToMatrix(y));
  d[0] = w[0];
  d[1] = w[1];
  d[2] = w[2];
}

Eigen::VectorXd identity(const VariableType& type) {
  if (type.kind == ManifoldKind::kVector) return Eigen::VectorXd::Zero(type.dim);
  Eigen::VectorXd q(4);
  q << 1, 0, 0, 0;
  return q;
}

bool isValid(const VariableType& type, const double* x) {
  const int n = type.ambientDim();
  double norm2 = 0;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(x[i])) return false;
    norm2 += x[i] * x[i];
  }
  if (type.kind == ManifoldKind::kSO3) return std::abs(norm2 - 1.0) < 1e-6;
  return true;
}

Eigen::MatrixXd localJacobianWrtY(const VariableType& type, const double* x, const double* y) {
  if (type.kind == ManifoldKind::kVector) return Eigen::MatrixXd::Identity(type.dim, type.dim);
  Eigen::Vector3d w;
  local(type, x, y, w.data());
  return rightJacobianInverseSO3(w);
}

Eigen::MatrixXd localJacobianWrtX(const VariableType& type, const double* x, const double* y) {
  if (type.kind == ManifoldKind::kVector) return -Eigen::MatrixXd::Identity(type.dim, type.dim);
  Eigen::Vector3d w;
  local(type, x, y, w.data());
  // Log((x Exp(dx))⁻¹ y) = Log(Exp(-dx) Exp(w)) ≈ w - Jl⁻¹(w) dx, Jl⁻¹(w) = Jr⁻¹(-w).
  return -rightJacobianInverseSO3(-w);
}

}  // namespace fixlag::manifold
