// Back-substitution from the roots, δ_F = R⁻¹(d − S δ_S), descending only
// where a clique was re-eliminated or a separator value moved by more than
// its wildfire threshold; hands each moved variable to the relinearization
// policy. Changes only the variables' δ and what they last sent below.
#include <algorithm>
#include <limits>

#include <Eigen/Core>

#include "bayes_tree_smoother.hpp"

namespace fixlag::bayes_tree {

// R x = rhs in place; the frontal sizes of one epoch (1 to 9) through
// fixed-size types, which unroll (the dynamic solve costs several times more).
template <int N>
void BayesTreeSmoother::solveUpperFixed(const Eigen::Ref<const Eigen::MatrixXd>& R, double* x) {
  const Eigen::Map<const Eigen::Matrix<double, N, N>> Rm(R.data());
  Eigen::Map<Eigen::Matrix<double, N, 1>> xm(x);
  Rm.template triangularView<Eigen::Upper>().solveInPlace(xm);
}
template <class Vector>
void BayesTreeSmoother::solveUpper(const Eigen::Ref<const Eigen::MatrixXd>& R, Vector&& x) {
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
  frozen_before_ = options_.relinearize_horizon > 0 ? update_newest_time_ - options_.relinearize_horizon
                                                    : -std::numeric_limits<double>::infinity();
  leaving_before_ = update_newest_time_ - options_.lag;
  invalidateSolved();
  const std::uint64_t stamp = ++scratch_stamp_;
  const double wildfire = options_.wildfire_threshold;
  std::vector<int>& stack = bs_stack_;
  stack.assign(roots_.begin(), roots_.end());
  ++scratch_stamp_;
  const std::uint64_t checked = scratch_stamp_;
  while (!stack.empty()) {
    const int c = stack.back();
    stack.pop_back();
    Clique& q = cliques_[c];
    bool recompute = q.stamp == pass_;
    // Below the horizon nothing is relinearized or re-weighted any more:
    // the cliques there (and below them, all older) are solved on demand.
    if (!recompute && frozen(q)) continue;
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
    rhs = q.d.view();
    int o = 0;
    for (int v : q.separator) {
      const int dv = vars_[v].type.dim;
      rhs.noalias() -= q.S.view().middleCols(o, dv) * vars_[v].delta;
      o += dv;
    }
    solveUpper(q.R.view(), rhs);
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

namespace fixlag::bayes_tree {

// Frozen: older than the horizon, but not leaving the window with this
// update (those are solved for what marginalization reports, where a frozen
// chain above them does not hide them: always when lag <= horizon).
bool BayesTreeSmoother::frozen(const Clique& q) const {
  for (int v : q.frontals)
    if (vars_[v].is_static || !(vars_[v].time < frozen_before_) || vars_[v].time < leaving_before_) return false;
  return true;
}

// δ of a variable as a full back-substitution would give it: its own for a
// clique back-substitution keeps up to date, else solved down the path of
// frozen cliques from the nearest up-to-date ancestor (cached until the
// next change of the window).
const Eigen::VectorXd& BayesTreeSmoother::exactDelta(int v) const {
  const Variable& x = vars_[v];
  if (x.clique < 0 || !frozen(cliques_[x.clique])) return x.delta;
  if (x.solved_stamp != solve_stamp_) solveFrozenPath(x.clique);
  return x.solved;
}

void BayesTreeSmoother::solveFrozenPath(int c) const {
  solve_path_.clear();
  for (; c >= 0 && frozen(cliques_[c]) && vars_[cliques_[c].frontals.front()].solved_stamp != solve_stamp_;
       c = cliques_[c].parent)
    solve_path_.push_back(c);
  for (auto it = solve_path_.rbegin(); it != solve_path_.rend(); ++it) {
    const Clique& q = cliques_[*it];
    if (solve_rhs_.size() < q.frontal_dim) solve_rhs_.resize(q.frontal_dim);
    auto rhs = solve_rhs_.head(q.frontal_dim);
    rhs = q.d.view();
    int o = 0;
    for (int w : q.separator) {
      const int dw = vars_[w].type.dim;
      const Variable& y = vars_[w];
      // Separators sit in ancestors: solved above on this path, or kept up
      // to date by back-substitution.
      const Eigen::VectorXd& dy = y.solved_stamp == solve_stamp_ ? y.solved : y.delta;
      rhs.noalias() -= q.S.view().middleCols(o, dw) * dy;
      o += dw;
    }
    solveUpper(q.R.view(), rhs);
    o = 0;
    for (int f : q.frontals) {
      const Variable& y = vars_[f];
      y.solved = rhs.segment(o, y.type.dim);
      y.solved_stamp = solve_stamp_;
      o += y.type.dim;
    }
  }
}

}  // namespace fixlag::bayes_tree
