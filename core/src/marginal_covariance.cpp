// The marginal covariance of one variable, computed down the path from its
// root clique through the cliques' conditionals. Reads the tree only; the
// newest variable sits in a root, so its covariance costs one small inverse.
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "bayes_tree_smoother.hpp"

namespace fixlag::bayes_tree {

// Marginal covariance of a variable: from the root clique down the path,
// Σ_F = R⁻¹R⁻ᵀ + (R⁻¹S) Σ_S (R⁻¹S)ᵀ.
void BayesTreeSmoother::covarianceInto(int v, Eigen::MatrixXd& out) const {
  const Clique& own = cliques_[vars_[v].clique];
  if (own.parent >= 0) {
    out = covarianceOf(v);
    return;
  }
  // In a root, Σ = R⁻¹R⁻ᵀ, and the rows of R⁻¹ from v's offset on involve
  // only the trailing block T of R (upper triangular): Σ_vv is the leading
  // block of T⁻¹T⁻ᵀ. The newest state is eliminated last, so T is small.
  int o = 0;
  for (int f : own.frontals) {
    if (f == v) break;
    o += vars_[f].type.dim;
  }
  const int n = own.frontal_dim - o, d = vars_[v].type.dim;
  auto Tinv = cov_scratch_.reshape(n, n);
  Tinv.setIdentity();
  own.R.view().bottomRightCorner(n, n).triangularView<Eigen::Upper>().solveInPlace(Tinv);
  out.resize(d, d);
  out.noalias() = Tinv.topRows(d) * Tinv.topRows(d).transpose();
}

Eigen::MatrixXd BayesTreeSmoother::covarianceOf(int v) const {
  const Clique& own = cliques_[vars_[v].clique];
  if (own.parent < 0) {
    Eigen::MatrixXd out;
    covarianceInto(v, out);
    return out;
  }
  std::vector<int> path;
  for (int c = vars_[v].clique; c >= 0; c = cliques_[c].parent) path.push_back(c);
  // Joint covariance of the current clique's [frontals, separator].
  std::vector<int> joint_vars;
  Eigen::MatrixXd joint;
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    const Clique& q = cliques_[*it];
    const int nf = q.frontal_dim, ns = q.sep_dim;
    const Eigen::MatrixXd Rinv =
        q.R.view().triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nf, nf));
    Eigen::MatrixXd Sigma_S(ns, ns);
    if (ns > 0) {
      // Pick the separator's block out of the parent's joint covariance.
      std::vector<std::pair<int, int>> where;  // offset in joint, dim
      for (int sv : q.separator) {
        int o = 0;
        for (int jv : joint_vars) {
          if (jv == sv) break;
          o += vars_[jv].type.dim;
        }
        where.push_back({o, vars_[sv].type.dim});
      }
      int oi = 0;
      for (auto [ai, di] : where) {
        int oj = 0;
        for (auto [aj, dj] : where) {
          Sigma_S.block(oi, oj, di, dj) = joint.block(ai, aj, di, dj);
          oj += dj;
        }
        oi += di;
      }
    }
    Eigen::MatrixXd next(nf + ns, nf + ns);
    if (ns > 0) {
      const Eigen::MatrixXd K = Rinv * q.S.view();  // δ_F = R⁻¹d − K δ_S
      next.topLeftCorner(nf, nf) = Rinv * Rinv.transpose() + K * Sigma_S * K.transpose();
      next.topRightCorner(nf, ns) = -K * Sigma_S;
      next.bottomLeftCorner(ns, nf) = next.topRightCorner(nf, ns).transpose();
      next.bottomRightCorner(ns, ns) = Sigma_S;
    } else {
      next = Rinv * Rinv.transpose();
    }
    joint.swap(next);
    joint_vars.assign(q.frontals.begin(), q.frontals.end());
    joint_vars.insert(joint_vars.end(), q.separator.begin(), q.separator.end());
  }
  int o = 0;
  for (int jv : joint_vars) {
    if (jv == v) break;
    o += vars_[jv].type.dim;
  }
  const int d = vars_[v].type.dim;
  return joint.block(o, o, d, d);
}

}  // namespace fixlag::bayes_tree
