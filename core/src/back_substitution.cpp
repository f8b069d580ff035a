// Back-substitution from the roots, δ_F = R⁻¹(d − S δ_S), descending only
// where a clique was re-eliminated or a separator value moved by more than
// its wildfire threshold; hands each moved variable to the relinearization
// policy. Changes only the variables' δ and what they last sent below.
#include <algorithm>

#include <Eigen/Core>

#include "bayes_tree_smoother.hpp"

namespace fixlag::bayes_tree {

// R x = rhs in place; the frontal sizes of one epoch (1 to 9) through
// fixed-size types, which unroll (the dynamic solve costs several times more).
template <int N>
void BayesTreeSmoother::solveUpperFixed(const Eigen::MatrixXd& R, double* x) {
  const Eigen::Map<const Eigen::Matrix<double, N, N>> Rm(R.data());
  Eigen::Map<Eigen::Matrix<double, N, 1>> xm(x);
  Rm.template triangularView<Eigen::Upper>().solveInPlace(xm);
}
template <class Vector>
void BayesTreeSmoother::solveUpper(const Eigen::MatrixXd& R, Vector&& x) {
  switch (R.rows()) {
    case 1: x[0] /= R(0, 0); break;
    case 2: solveUpperFixed<2>(R, x.data()); break;
    case 3: solveUpperFixed<3>(R, x.data()); break;
    case 4: solveUpperFixed<4>(R, x.data()); break;
    case 5: solveUpperFixed<5>(R, x.data()); break;
    case 6: solveUpperFixed<6>(R, x.data()); break;
    case 7: solveUpperFixed<7>(R, x.data()); break;
    case 8: solveUpperFixed<8>(R, x.data()); break;
    case 9: solveUpperFixed<9>(R, x.data()); break;
    default: R.triangularView<Eigen::Upper>().solveInPlace(x); break;
  }
}

void BayesTreeSmoother::backSubstitute(UpdateStats& stats) {
  const std::uint64_t stamp = ++scratch_stamp_;
  const double wildfire = options_.wildfire_threshold;
  std::vector<int> stack(roots_.begin(), roots_.end());
  ++scratch_stamp_;
  const std::uint64_t checked = scratch_stamp_;
  while (!stack.empty()) {
    const int c = stack.back();
    stack.pop_back();
    Clique& q = cliques_[c];
    bool recompute = q.stamp == pass_;
    if (!recompute)
      for (int v : q.separator)
        if (vars_[v].changed_stamp == stamp) {
          recompute = true;
          break;
        }
    if (!recompute) continue;
    ++stats.cliques_backsubstituted;
    // A slice of one buffer: clique sizes alternate, and resizing a vector
    // to each would allocate once a clique.
    if (rhs_.size() < q.frontal_dim) rhs_.resize(std::max<Eigen::Index>(q.frontal_dim, 2 * rhs_.size()));
    auto rhs = rhs_.head(q.frontal_dim);
    rhs = q.d;
    int o = 0;
    for (int v : q.separator) {
      const int dv = vars_[v].type.dim;
      rhs.noalias() -= q.S.middleCols(o, dv) * vars_[v].delta;
      o += dv;
    }
    solveUpper(q.R, rhs);
    o = 0;
    for (int v : q.frontals) {
      journalVariable(v);
      Variable& x = vars_[v];
      const int dv = x.type.dim;
      x.delta = rhs.segment(o, dv);
      o += dv;
      // wildfire_threshold <= 0 solves the whole window every update. The
      // test is written so that an unknown (infinite) delta_sent counts.
      const bool changed =
          wildfire <= 0 || !((x.delta - x.delta_sent).cwiseAbs().array() <= x.wildfire.array()).all();
      if (changed) {
        x.changed_stamp = stamp;
        x.delta_sent = x.delta;
      }
      if (changed || q.stamp == pass_) afterDeltaChange(v, checked, stats);
    }
    for (int child : q.children) stack.push_back(child);
  }
}

}  // namespace fixlag::bayes_tree
