// Small checks shared by the factors' evaluate() (private to the module).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <initializer_list>
#include <span>

namespace fixlag::detail {

inline bool allFinite(const double* x, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

/// The caller's buffers have the shapes evaluate() expects: one pointer per
/// key, the residual's size, and (when requested) one Jacobian per key with
/// `rows` rows and `cols[i]` columns.
inline bool shapesMatch(std::span<const double* const> x, const Eigen::Ref<Eigen::VectorXd>& residual,
                        std::span<Eigen::MatrixXd> jacobians, int rows,
                        std::initializer_list<int> cols) {
  if (x.size() != cols.size() || residual.size() != rows) return false;
  for (const double* p : x)
    if (p == nullptr) return false;
  if (jacobians.empty()) return true;
  if (jacobians.size() != cols.size()) return false;
  std::size_t i = 0;
  for (int c : cols) {
    if (jacobians[i].rows() != rows || jacobians[i].cols() != c) return false;
    ++i;
  }
  return true;
}

}  // namespace fixlag::detail
