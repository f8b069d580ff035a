#include "fixlag/core/batch_solver.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>

#include "sparse_cholesky.hpp"

namespace fixlag {
namespace detail {

Key VariableIndex::keyOfColumn(int column) const {
  auto it = std::upper_bound(offsets.begin(), offsets.end(), column);
  const auto i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - offsets.begin() - 1));
  return keys.empty() ? Key{0} : keys[i];
}

bool buildIndex(const FactorGraph& graph, const Values& values, VariableIndex& index,
                Key* missing) {
  index = VariableIndex{};
  for (const auto& f : graph)
    for (Key k : f->keys()) index.keys.push_back(k);
  std::sort(index.keys.begin(), index.keys.end());
  index.keys.erase(std::unique(index.keys.begin(), index.keys.end()), index.keys.end());
  for (std::size_t i = 0; i < index.keys.size(); ++i) {
    const Values::Entry* e = values.find(index.keys[i]);
    if (!e) {
      if (missing) *missing = index.keys[i];
      return false;
    }
    index.types.push_back(e->type);
    index.offsets.push_back(index.dim);
    index.position[index.keys[i]] = static_cast<int>(i);
    index.dim += e->type.dim;
  }
  return true;
}

LinearizeStatus linearize(const FactorGraph& graph, const Values& values,
                          const VariableIndex& index, NormalEquations& out, Key* bad_key) {
  std::vector<Eigen::Triplet<double>> triplets;
  out.g = Eigen::VectorXd::Zero(index.dim);
  out.cost = 0;
  std::vector<const double*> x;
  std::vector<Eigen::MatrixXd> J;
  std::vector<int> off;
  for (const auto& f : graph) {
    const auto& keys = f->keys();
    x.clear();
    off.clear();
    J.resize(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const Values::Entry* e = values.find(keys[i]);
      auto it = index.position.find(keys[i]);
      if (!e || it == index.position.end()) {
        if (bad_key) *bad_key = keys[i];
        return LinearizeStatus::kMissingKey;
      }
      x.push_back(e->value.data());
      off.push_back(index.offsets[static_cast<std::size_t>(it->second)]);
      J[i].setZero(f->residualDim(), e->type.dim);
    }
    Eigen::VectorXd r(f->residualDim());
    const bool ok = f->whitened(x, r, J);
    bool finite = ok && r.allFinite();
    for (const auto& Ji : J) finite = finite && Ji.allFinite();
    if (!finite) {
      if (bad_key) *bad_key = keys.front();
      return LinearizeStatus::kNonFinite;
    }
    const double norm = r.norm();
    double w = 1.0;
    if (f->kernel()) {
      const double arg = kernelArgument(*f->kernel(), r);
      out.cost += f->kernel()->rho(arg);
      w = f->kernel()->weight(arg);
      if (!std::isfinite(w) || w < 0) {
        if (bad_key) *bad_key = keys.front();
        return LinearizeStatus::kNonFinite;
      }
    } else {
      out.cost += 0.5 * norm * norm;
    }
    // IRLS: JᵀwJ and −Jᵀw e.
    for (std::size_t a = 0; a < keys.size(); ++a) {
      out.g.segment(off[a], J[a].cols()) -= w * (J[a].transpose() * r);
      for (std::size_t b = 0; b < keys.size(); ++b) {
        if (off[a] > off[b]) continue;  // upper triangle only
        const Eigen::MatrixXd block = w * (J[a].transpose() * J[b]);
        for (int i = 0; i < block.rows(); ++i)
          for (int j = 0; j < block.cols(); ++j) {
            const int row = off[a] + i, col = off[b] + j;
            if (row <= col) triplets.emplace_back(row, col, block(i, j));
          }
      }
    }
  }
  out.H.resize(index.dim, index.dim);
  out.H.setFromTriplets(triplets.begin(), triplets.end());  // sums duplicates
  out.H.makeCompressed();
  return std::isfinite(out.cost) ? LinearizeStatus::kOk : LinearizeStatus::kNonFinite;
}

namespace {

void retractAll(const VariableIndex& index, const Values& from, const Eigen::VectorXd& delta,
                Values& to) {
  to = from;
  for (std::size_t i = 0; i < index.keys.size(); ++i) {
    Values::Entry* e = to.find(index.keys[i]);
    const Values::Entry* src = from.find(index.keys[i]);
    manifold::retract(e->type, src->value.data(), delta.data() + index.offsets[i], e->value.data());
  }
}

// Adds d·max(largest diagonal, 1) to every diagonal entry (the pattern has
// every diagonal entry already: each variable's own JᵀJ block is stored).
Eigen::SparseMatrix<double> withDiagonal(const Eigen::SparseMatrix<double>& H, double relative,
                                         bool marquardt) {
  Eigen::SparseMatrix<double> D(H.rows(), H.cols());
  const Eigen::VectorXd diag = H.diagonal();
  const double scale = std::max(diag.cwiseAbs().maxCoeff(), 1.0);
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < H.rows(); ++i) {
    // Marquardt scales by the diagonal, with a floor so that zero columns move.
    const double v = marquardt ? relative * std::max(diag[i], 1e-9 * scale) : relative * scale;
    t.emplace_back(i, i, v);
  }
  D.setFromTriplets(t.begin(), t.end());
  Eigen::SparseMatrix<double> out = H + D;
  out.makeCompressed();
  return out;
}

BatchDetail fail(BatchDetail d, BatchDetail::Failure why, std::string message) {
  d.failure = why;
  d.summary.success = false;
  d.summary.message = std::move(message);
  return d;
}

BatchDetail solveImpl(const FactorGraph& graph, Values& values, const BatchSolverOptions& options,
                      double pivot_tolerance, double damping) {
  BatchDetail out;
  using F = BatchDetail::Failure;
  for (std::size_t i = 0; i < graph.size(); ++i) {
    const FactorPtr& f = graph[i];
    if (!f) return fail(out, F::kInternal, "the graph holds a null factor");
    if (!f->status().ok()) {
      out.involved = f->keys();
      return fail(out, F::kInvalidFactor,
                  "factor " + std::to_string(i) + " of the graph is invalid: " + f->status().message());
    }
  }
  VariableIndex index;
  Key bad = 0;
  if (!buildIndex(graph, values, index, &bad)) {
    out.involved = {bad};
    return fail(out, F::kMissingKey, "no value for variable " + keyToString(bad));
  }
  if (index.dim == 0) {
    out.summary.success = true;
    out.summary.message = "nothing to solve";
    return out;
  }

  NormalEquations ne;
  auto lin = linearize(graph, values, index, ne, &bad);
  if (lin != LinearizeStatus::kOk) {
    out.involved = {bad};
    return fail(out, lin == LinearizeStatus::kMissingKey ? F::kMissingKey : F::kNonFinite,
                "a factor on " + keyToString(bad) + " cannot be evaluated (non-finite)");
  }
  out.summary.initial_cost = ne.cost;
  out.summary.final_cost = ne.cost;

  const bool lm = options.method == BatchSolverOptions::Method::kLevenbergMarquardt;
  double lambda = options.initial_lambda;
  SparseCholesky chol;
  Values trial;
  bool converged = false;
  for (int iter = 0; iter < options.max_iterations && !converged; ++iter) {
    out.summary.iterations = iter + 1;
    // Solve (H + damping) δ = g; LM retries with larger λ until the cost drops.
    bool accepted = false;
    while (!accepted) {
      Eigen::SparseMatrix<double> A = lm ? withDiagonal(ne.H, lambda, true) : ne.H;
      if (out.damped) A = withDiagonal(A, damping, false);
      auto st = chol.factorize(A, pivot_tolerance);
      if (st == SparseCholesky::Status::kNotPositiveDefinite) {
        if (lm && lambda < 1e10) {
          lambda *= 10;
          continue;
        }
        if (!lm && damping > 0 && !out.damped) {
          out.damped = true;
          continue;
        }
        const Key k = index.keyOfColumn(chol.failingColumn());
        out.involved = {k};
        return fail(out, F::kRankDeficient,
                    "the system is rank deficient at variable " + keyToString(k) +
                        " (too few measurements and no prior)");
      }
      if (st != SparseCholesky::Status::kOk) return fail(out, F::kInternal, chol.message());
      Eigen::MatrixXd delta;
      if (!chol.solve(ne.g, delta)) return fail(out, F::kInternal, "CHOLMOD solve failed");
      const double step = delta.cwiseAbs().maxCoeff();
      retractAll(index, values, delta.col(0), trial);
      NormalEquations next;
      const auto next_status = linearize(graph, trial, index, next, &bad);
      const bool finite = next_status == LinearizeStatus::kOk;
      if (lm && (!finite || next.cost > ne.cost)) {
        // Rejected: more damping, unless the step is already negligible.
        if (step < options.step_tolerance || lambda > 1e10) {
          converged = true;
          break;
        }
        lambda *= 10;
        continue;
      }
      if (!finite) {
        out.involved = {bad};
        return fail(out, F::kNonFinite,
                    "a factor on " + keyToString(bad) + " became non-finite during the solve");
      }
      accepted = true;
      const double old_cost = ne.cost;
      values = trial;
      ne = std::move(next);
      out.summary.final_cost = ne.cost;
      if (lm) lambda = std::max(lambda / 10, 1e-12);
      const double decrease = old_cost - ne.cost;
      if (step < options.step_tolerance ||
          std::abs(decrease) <= options.relative_cost_tolerance * std::max(old_cost, 1e-300) ||
          ne.cost == 0.0)
        converged = true;
    }
  }
  out.summary.success = converged;
  out.summary.message = converged ? "converged" : "reached max_iterations without converging";
  if (!converged) out.failure = F::kNotConverged;
  return out;
}

}  // namespace

BatchDetail solveBatchDetailed(const FactorGraph& graph, Values& values,
                               const BatchSolverOptions& options, double pivot_tolerance,
                               double damping) {
  try {
    return solveImpl(graph, values, options, pivot_tolerance, damping);
  } catch (const std::exception& e) {
    BatchDetail d;
    return fail(d, BatchDetail::Failure::kInternal, std::string("internal error: ") + e.what());
  } catch (...) {
    BatchDetail d;
    return fail(d, BatchDetail::Failure::kInternal, "internal error");
  }
}

}  // namespace detail

BatchSolverSummary solveBatch(const FactorGraph& graph, Values& values,
                              const BatchSolverOptions& options) {
  return detail::solveBatchDetailed(graph, values, options, 1e-12, 0.0).summary;
}

namespace detail {

Eigen::MatrixXd marginalCovarianceOrThrow(const FactorGraph& graph, const Values& values, Key key) {
  VariableIndex index;
  if (!buildIndex(graph, values, index, nullptr)) return {};
  auto it = index.position.find(key);
  if (it == index.position.end()) return {};
  NormalEquations ne;
  if (linearize(graph, values, index, ne, nullptr) != LinearizeStatus::kOk) return {};
  SparseCholesky chol;
  if (chol.factorize(ne.H, 1e-12) != SparseCholesky::Status::kOk) return {};
  const auto i = static_cast<std::size_t>(it->second);
  const int d = index.types[i].dim;
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(index.dim, d);
  E.middleRows(index.offsets[i], d).setIdentity();
  Eigen::MatrixXd X;
  if (!chol.solve(E, X)) return {};
  Eigen::MatrixXd cov = X.middleRows(index.offsets[i], d);
  return 0.5 * (cov + cov.transpose());
}

}  // namespace detail

Eigen::MatrixXd batchMarginalCovariance(const FactorGraph& graph, const Values& values, Key key) {
  try {
    return detail::marginalCovarianceOrThrow(graph, values, key);
  } catch (...) {
    return {};
  }
}

}  // namespace fixlag
