// A small RAII wrapper around CHOLMOD for symmetric positive definite sparse
// systems: analyze once per sparsity pattern, factorize, solve. Private to core.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "fixlag/core/batch_solver.hpp"
#include "fixlag/core/factor_graph.hpp"

namespace fixlag::detail {

class SparseCholesky {
 public:
  enum class Status { kOk, kNotPositiveDefinite, kError };

  SparseCholesky();
  ~SparseCholesky();
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  /// Factorizes the symmetric matrix A (only its upper triangle is read, so
  /// upper-only and full storage both work). The fill-reducing analysis is
  /// redone only when the pattern differs from the previous call's.
  /// A pivot d_j ≤ pivot_tolerance · A_jj (or ≤ 0, or not finite) makes the
  /// matrix "not positive definite" at column j (see failingColumn()).
  Status factorize(const Eigen::SparseMatrix<double>& A, double pivot_tolerance = 0.0);

  /// Column (of A, not of the permuted matrix) where the factorization
  /// failed, -1 if it did not.
  int failingColumn() const { return failing_column_; }
  /// What went wrong, empty on success.
  const std::string& message() const { return message_; }
  /// How many symbolic analyses were done so far.
  int analyses() const { return analyses_; }
  bool factorized() const { return factor_ != nullptr && factorized_; }
  int rows() const { return n_; }

  /// Solves A X = B with the last successful factorization. False on failure.
  bool solve(const Eigen::MatrixXd& B, Eigen::MatrixXd& X) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  void* factor_ = nullptr;  // cholmod_factor*
  bool factorized_ = false;
  int n_ = 0;
  int failing_column_ = -1;
  int analyses_ = 0;
  std::string message_;
  // The pattern the current analysis was made for (upper triangle, CSC).
  Eigen::VectorXi pattern_outer_;
  Eigen::VectorXi pattern_inner_;
};

// --- Normal equations over a graph (batch_solver.cpp; also used by the batch
// smoother, which needs the failing variable and damping) -----------------

/// Tangent-space layout of the variables a graph touches.
struct VariableIndex {
  std::vector<Key> keys;  ///< sorted
  std::vector<VariableType> types;
  std::vector<int> offsets;
  std::unordered_map<Key, int> position;  ///< key -> index in keys
  int dim = 0;
  /// The key whose tangent block holds `column`.
  Key keyOfColumn(int column) const;
};

/// Builds the index of every key of `graph`; false (with the key) when one is
/// missing from `values`.
bool buildIndex(const FactorGraph& graph, const Values& values, VariableIndex& index,
                Key* missing);

/// H = Σ w JᵀJ (upper triangle), g = −Σ w Jᵀe, cost = Σ ρ(|e|), by IRLS with
/// w = kernel weight at |e|.
struct NormalEquations {
  Eigen::SparseMatrix<double> H;
  Eigen::VectorXd g;
  double cost = 0;
};

enum class LinearizeStatus { kOk, kMissingKey, kNonFinite };
LinearizeStatus linearize(const FactorGraph& graph, const Values& values,
                          const VariableIndex& index, NormalEquations& out, Key* bad_key);

struct BatchDetail {
  enum class Failure { kNone, kMissingKey, kInvalidFactor, kNonFinite, kRankDeficient, kNotConverged, kInternal };
  BatchSolverSummary summary;
  Failure failure = Failure::kNone;
  std::vector<Key> involved;  ///< the variable(s) the failure is about
  bool damped = false;
};

/// solveBatch with the knobs the smoother needs: a relative pivot tolerance
/// for rank deficiency, and optional diagonal damping (added as
/// damping · max(largest diagonal, 1) to every diagonal entry) used only when
/// the undamped system is rank deficient.
BatchDetail solveBatchDetailed(const FactorGraph& graph, Values& values,
                               const BatchSolverOptions& options, double pivot_tolerance,
                               double damping);

// batchMarginalCovariance() without its catch-all: an exception (a factor's,
// an allocation's) reaches the caller, which can then refuse its update
// instead of reporting no covariance.
Eigen::MatrixXd marginalCovarianceOrThrow(const FactorGraph& graph, const Values& values, Key key);

}  // namespace fixlag::detail
