// Small checks shared by the factors (private to the module): the shapes and
// finiteness evaluate() needs, and the messages of an invalid construction.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <span>
#include <string>

#include "fixlag/common/status.hpp"

namespace fixlag::detail {

/// A number for a message ("-1", "0.25", "nan").
inline std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// Positive and finite (a dt, a variance, a noise density).
inline bool positiveFinite(double v) { return v > 0 && std::isfinite(v); }

/// The failure a factor's noise-model helper returns: "<factor>: <what>".
inline Status invalidFactor(const char* factor, const std::string& what) {
  return Status::invalidArgument(std::string(factor) + ": " + what);
}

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
