// The dense kernels of one clique's elimination, for the small blocks a
// clique has (a state of 8 to 17 numbers and its separator). Eigen's general
// products and triangular solves pack and block their operands, a set-up
// that costs more than the arithmetic at these sizes; these loops run over
// contiguous columns only (everything is column-major) and do no set-up.
// Tested against Eigen's own solves and products (tests/core/test_small_dense.cpp).
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace fixlag::detail {

// R ← the upper Cholesky factor of the symmetric A (n × n; RᵀR = A), read
// from A's upper triangle; R's strictly lower triangle is zeroed. False when
// a pivot is not positive (or not finite): R is then unspecified.
template <class Square, class Upper>
bool choleskyUpper(const Square& A, Upper&& R) {
  const Eigen::Index n = A.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    double* rj = &R.coeffRef(0, j);
    for (Eigen::Index i = 0; i <= j; ++i) {  // row i of column j: R(i, j)
      const double* ri = &R.coeff(0, i);
      double s = A.coeff(i, j);
      for (Eigen::Index k = 0; k < i; ++k) s -= ri[k] * rj[k];
      if (i < j) {
        rj[i] = s / ri[i];
      } else {
        if (!(s > 0) || !std::isfinite(s)) return false;
        rj[j] = std::sqrt(s);
      }
    }
    for (Eigen::Index i = j + 1; i < n; ++i) rj[i] = 0;
  }
  return true;
}

// X ← R⁻ᵀ X in place: forward substitution with Rᵀ, R upper triangular
// n × n with a non-zero diagonal; X is n × m.
template <class Upper, class Block>
void solveUpperTransposedInPlace(const Upper& R, Block&& X) {
  const Eigen::Index n = R.rows();
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    double* x = &X.coeffRef(0, j);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double* r = &R.coeff(0, i);  // column i of R: R(k, i), k < i, is row i of Rᵀ
      double s = x[i];
      for (Eigen::Index k = 0; k < i; ++k) s -= r[k] * x[k];
      x[i] = s / r[i];
    }
  }
}

// C ← C − SᵀS for a symmetric C (m × m) and S (n × m): each entry one dot
// product of two columns of S, the lower triangle computed and mirrored.
template <class Matrix, class Square>
void subtractGram(const Matrix& S, Square&& C) {
  const Eigen::Index n = S.rows(), m = S.cols();
  for (Eigen::Index b = 0; b < m; ++b) {
    const double* sb = &S.coeff(0, b);
    for (Eigen::Index a = b; a < m; ++a) {
      const double* sa = &S.coeff(0, a);
      double dot = 0;
      for (Eigen::Index k = 0; k < n; ++k) dot += sa[k] * sb[k];
      C.coeffRef(a, b) -= dot;
      if (a != b) C.coeffRef(b, a) = C.coeff(a, b);
    }
  }
}

// c ← c − Sᵀd for S (n × m), d (n), c (m).
template <class Matrix, class VectorIn, class VectorOut>
void subtractTransposedProduct(const Matrix& S, const VectorIn& d, VectorOut&& c) {
  const Eigen::Index n = S.rows();
  for (Eigen::Index a = 0; a < S.cols(); ++a) {
    const double* sa = &S.coeff(0, a);
    double dot = 0;
    for (Eigen::Index k = 0; k < n; ++k) dot += sa[k] * d.coeff(k);
    c.coeffRef(a) -= dot;
  }
}

}  // namespace fixlag::detail
