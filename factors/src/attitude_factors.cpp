#include "fixlag/factors/attitude_factors.hpp"

#include <cmath>

#include "factor_checks.hpp"
#include "fixlag/core/manifold.hpp"

namespace fixlag {

namespace {
Result<NoiseModelPtr> attitudeNoise(const Eigen::Vector3d& sigma) {
  for (int i = 0; i < 3; ++i)
    if (!detail::positiveFinite(sigma[i]))
      return detail::invalidFactor("AttitudePriorFactor", "sigma " + detail::shown(sigma[i]) +
                                                              " rad; give positive, finite sigmas");
  return NoiseModel::diagonal(sigma);
}
Result<NoiseModelPtr> zeroRotationNoise(double sigma) {
  if (!detail::positiveFinite(sigma))
    return detail::invalidFactor("ZeroRotationFactor", "sigma " + detail::shown(sigma) +
                                                           " rad; give a positive, finite sigma");
  return NoiseModel::isotropic(3, sigma);
}
}  // namespace

AttitudePriorFactor::AttitudePriorFactor(Key attitude, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& sigma)
    : Factor({attitude}, attitudeNoise(sigma)), prior_(rotation) {
  const double orth = (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!rotation.allFinite() || !(orth < 1e-6) || !(rotation.determinant() > 0))
    invalidate("AttitudePriorFactor: the prior is not a rotation matrix; give an orthonormal matrix with "
               "determinant +1");
}

bool AttitudePriorFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                                   std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  if (!detail::shapesMatch(x, residual, jacobians, 3, {3})) return false;
  if (!manifold::isValid(VariableType::so3(), x[0])) return false;
  const Eigen::Matrix3d R = manifold::quaternionToMatrix(x[0]);
  const Eigen::Vector3d r = manifold::logSO3(prior_.transpose() * R);
  residual = r;
  if (!residual.allFinite()) return false;
  if (!jacobians.empty()) jacobians[0] = manifold::rightJacobianInverseSO3(r);
  return true;
}

ZeroRotationFactor::ZeroRotationFactor(Key attitude_i, Key attitude_j, double sigma)
    : Factor({attitude_i, attitude_j}, zeroRotationNoise(sigma)) {
  if (attitude_i == attitude_j)
    invalidate("ZeroRotationFactor: both keys are the same; give the attitudes of two epochs");
}

bool ZeroRotationFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                                  std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  if (!detail::shapesMatch(x, residual, jacobians, 3, {3, 3})) return false;
  const VariableType so3 = VariableType::so3();
  if (!manifold::isValid(so3, x[0]) || !manifold::isValid(so3, x[1])) return false;
  Eigen::Vector3d r;
  manifold::local(so3, x[0], x[1], r.data());
  residual = r;
  if (!residual.allFinite()) return false;
  if (!jacobians.empty()) {
    jacobians[0] = manifold::localJacobianWrtX(so3, x[0], x[1]);
    jacobians[1] = manifold::localJacobianWrtY(so3, x[0], x[1]);
  }
  return true;
}

}  // namespace fixlag
