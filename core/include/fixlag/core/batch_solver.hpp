// Batch non-linear least squares over a whole graph: Gauss-Newton or
// Levenberg-Marquardt, sparse Cholesky (SuiteSparse CHOLMOD) on the normal
// equations. The reference the incremental smoother is tested against, and
// the engine of the batch fixed-lag smoother (makeBatchSmoother()).
#pragma once

#include <string>

#include "fixlag/core/factor_graph.hpp"
#include "fixlag/core/values.hpp"

namespace fixlag {

struct BatchSolverOptions {
  enum class Method { kGaussNewton, kLevenbergMarquardt };
  Method method = Method::kGaussNewton;
  int max_iterations = 50;
  /// Stop when the largest tangent step is below this.
  double step_tolerance = 1e-10;
  /// Stop when the relative cost decrease is below this.
  double relative_cost_tolerance = 1e-14;
  double initial_lambda = 1e-4;  ///< Levenberg-Marquardt only
};

struct BatchSolverSummary {
  bool success = false;
  std::string message;
  int iterations = 0;
  double initial_cost = 0;
  double final_cost = 0;
};

/// Solves in place: `values` holds the initial guess on entry, the solution on
/// return. Never throws; failures (missing keys, an invalid factor, singular
/// system) are in the summary, and leave `values` as they were.
BatchSolverSummary solveBatch(const FactorGraph& graph, Values& values,
                              const BatchSolverOptions& options = {});

/// Marginal covariance of `key` at `values` (dense; for tests and reports).
/// Returns an empty matrix on failure.
Eigen::MatrixXd batchMarginalCovariance(const FactorGraph& graph, const Values& values, Key key);

}  // namespace fixlag
