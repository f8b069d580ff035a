#include "sparse_cholesky.hpp"

#include <cholmod.h>

#include <cmath>

namespace fixlag::detail {

struct SparseCholesky::Impl {
  cholmod_common common;
};

namespace {
cholmod_factor* asFactor(void* p) { return static_cast<cholmod_factor*>(p); }

// A cholmod_sparse view (no copy) of a compressed column-major upper triangle.
cholmod_sparse view(const Eigen::SparseMatrix<double>& U) {
  cholmod_sparse s{};
  s.nrow = static_cast<size_t>(U.rows());
  s.ncol = static_cast<size_t>(U.cols());
  s.nzmax = static_cast<size_t>(U.nonZeros());
  s.p = const_cast<int*>(U.outerIndexPtr());
  s.i = const_cast<int*>(U.innerIndexPtr());
  s.nz = nullptr;
  s.x = const_cast<double*>(U.valuePtr());
  s.z = nullptr;
  s.stype = 1;  // upper triangle stored
  s.itype = CHOLMOD_INT;
  s.xtype = CHOLMOD_REAL;
  s.dtype = CHOLMOD_DOUBLE;
  s.sorted = 1;
  s.packed = 1;
  return s;
}
}  // namespace

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {
  cholmod_start(&impl_->common);
  impl_->common.print = 0;  // failures are reported through Status, not stderr
  impl_->common.error_handler = nullptr;
  // Simplicial LDLᵀ: the pivots D are directly readable for the rank test.
  impl_->common.supernodal = CHOLMOD_SIMPLICIAL;
  impl_->common.final_ll = 0;
}

SparseCholesky::~SparseCholesky() {
  if (factor_) {
    cholmod_factor* L = asFactor(factor_);
    cholmod_free_factor(&L, &impl_->common);
  }
  cholmod_finish(&impl_->common);
}

SparseCholesky::Status SparseCholesky::factorize(const Eigen::SparseMatrix<double>& A,
                                                 double pivot_tolerance) {
  factorized_ = false;
  failing_column_ = -1;
  message_.clear();
  if (A.rows() != A.cols()) {
    message_ = "matrix is not square";
    return Status::kError;
  }
  Eigen::SparseMatrix<double> U = A.triangularView<Eigen::Upper>();
  U.makeCompressed();
  const int n = static_cast<int>(U.rows());
  if (n == 0) {
    message_ = "empty matrix";
    return Status::kError;
  }
  cholmod_common* c = &impl_->common;
  cholmod_sparse S = view(U);

  const bool same_pattern =
      factor_ && n == n_ && pattern_outer_.size() == n + 1 &&
      pattern_inner_.size() == U.nonZeros() &&
      std::equal(U.outerIndexPtr(), U.outerIndexPtr() + n + 1, pattern_outer_.data()) &&
      std::equal(U.innerIndexPtr(), U.innerIndexPtr() + U.nonZeros(), pattern_inner_.data());
  if (!same_pattern) {
    if (factor_) {
      cholmod_factor* L = asFactor(factor_);
      cholmod_free_factor(&L, c);
      factor_ = nullptr;
    }
    cholmod_factor* L = cholmod_analyze(&S, c);
    if (!L || c->status < CHOLMOD_OK) {
      if (L) cholmod_free_factor(&L, c);
      message_ = "CHOLMOD analysis failed";
      return Status::kError;
    }
    factor_ = L;
    n_ = n;
    ++analyses_;
    pattern_outer_ = Eigen::Map<const Eigen::VectorXi>(U.outerIndexPtr(), n + 1);
    pattern_inner_ = Eigen::Map<const Eigen::VectorXi>(U.innerIndexPtr(), U.nonZeros());
  }

  cholmod_factor* L = asFactor(factor_);
  const int ok = cholmod_factorize(&S, L, c);
  const int* perm = static_cast<const int*>(L->Perm);
  if (!ok || (c->status < CHOLMOD_OK)) {
    message_ = "CHOLMOD factorization failed";
    return Status::kError;
  }
  if (c->status == CHOLMOD_NOT_POSDEF && L->minor < static_cast<size_t>(n)) {
    failing_column_ = perm ? perm[L->minor] : static_cast<int>(L->minor);
    message_ = "not positive definite";
    return Status::kNotPositiveDefinite;
  }
  // Our own pivot test, relative to each column's diagonal: a pivot that is
  // only rounding noise means the column is (numerically) dependent.
  if (L->is_ll || L->is_super) {
    message_ = "unexpected CHOLMOD factor type";
    return Status::kError;
  }
  const int* Lp = static_cast<const int*>(L->p);
  const double* Lx = static_cast<const double*>(L->x);
  Eigen::VectorXd diag = U.diagonal();
  for (int j = 0; j < n; ++j) {
    const int col = perm ? perm[j] : j;
    const double d = Lx[Lp[j]];
    const double ajj = diag[col];
    if (!std::isfinite(d) || !(d > 0) || !(d > pivot_tolerance * std::abs(ajj))) {
      failing_column_ = col;
      message_ = "not positive definite";
      return Status::kNotPositiveDefinite;
    }
  }
  factorized_ = true;
  return Status::kOk;
}

bool SparseCholesky::solve(const Eigen::MatrixXd& B, Eigen::MatrixXd& X) const {
  if (!factorized() || B.rows() != n_) return false;
  cholmod_common* c = &impl_->common;
  cholmod_dense b{};
  b.nrow = static_cast<size_t>(B.rows());
  b.ncol = static_cast<size_t>(B.cols());
  b.nzmax = b.nrow * b.ncol;
  b.d = b.nrow;
  b.x = const_cast<double*>(B.data());
  b.z = nullptr;
  b.xtype = CHOLMOD_REAL;
  b.dtype = CHOLMOD_DOUBLE;
  cholmod_dense* x = cholmod_solve(CHOLMOD_A, asFactor(factor_), &b, c);
  if (!x) return false;
  X = Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(x->x), B.rows(), B.cols());
  cholmod_free_dense(&x, c);
  return X.allFinite();
}

}  // namespace fixlag::detail
