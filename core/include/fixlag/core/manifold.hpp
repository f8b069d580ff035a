// Manifold operations, all in one place: every variable lives on one of these
// manifolds; the solver works in its tangent space.
//
//   retract(x, d) = x ⊕ d    local(x, y) = y ⊖ x    retract(x, local(x, y)) = y
//
// Vector(n): ambient and tangent dimension n, ⊕ is +.
// SO3: stored as a unit quaternion (w, x, y, z) (ambient 4, tangent 3);
//      x ⊕ d = x · Exp(d) (right perturbation), local(x, y) = Log(x⁻¹ y).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace fixlag {

enum class ManifoldKind { kVector, kSO3 };

/// The manifold a variable lives on.
struct VariableType {
  ManifoldKind kind = ManifoldKind::kVector;
  int dim = 0;  ///< tangent dimension (3 for SO3)

  static VariableType vector(int n) { return {ManifoldKind::kVector, n}; }
  static VariableType so3() { return {ManifoldKind::kSO3, 3}; }
  int ambientDim() const { return kind == ManifoldKind::kSO3 ? 4 : dim; }
  bool operator==(const VariableType&) const = default;
};

namespace manifold {

/// y = x ⊕ d. `x` and `y` hold type.ambientDim() numbers, `d` type.dim.
void retract(const VariableType& type, const double* x, const double* d, double* y);
/// d = y ⊖ x, the tangent vector at x that leads to y.
void local(const VariableType& type, const double* x, const double* y, double* d);
/// Identity element (zero vector, identity rotation).
Eigen::VectorXd identity(const VariableType& type);
/// True when the ambient numbers are a valid element (finite; unit quaternion).
bool isValid(const VariableType& type, const double* x);

// --- SO(3) ---------------------------------------------------------------
Eigen::Matrix3d hat(const Eigen::Vector3d& w);
/// Exponential map, rotation vector to rotation matrix.
Eigen::Matrix3d expSO3(const Eigen::Vector3d& w);
/// Logarithm, rotation matrix to rotation vector (|w| <= π).
Eigen::Vector3d logSO3(const Eigen::Matrix3d& R);
/// Right Jacobian Jr(w): Exp(w + dw) ≈ Exp(w) Exp(Jr(w) dw).
Eigen::Matrix3d rightJacobianSO3(const Eigen::Vector3d& w);
/// Inverse of the right Jacobian: Log(Exp(w) Exp(dw)) ≈ w + Jr⁻¹(w) dw.
Eigen::Matrix3d rightJacobianInverseSO3(const Eigen::Vector3d& w);
/// Unit quaternion (w, x, y, z) <-> rotation matrix.
Eigen::Matrix3d quaternionToMatrix(const double* q);
void matrixToQuaternion(const Eigen::Matrix3d& R, double* q);

/// Jacobian of local(x, y) with respect to the tangent at y (SO3: Jr⁻¹(local)).
Eigen::MatrixXd localJacobianWrtY(const VariableType& type, const double* x, const double* y);
/// Jacobian of local(x, y) with respect to the tangent at x (SO3: -Jl⁻¹ = -Jr⁻¹(-local)).
Eigen::MatrixXd localJacobianWrtX(const VariableType& type, const double* x, const double* y);

}  // namespace manifold
}  // namespace fixlag
