// Records what an update changes and undoes it: one failed iteration alone,
// or the whole update (new slots, variables, factor linearizations, queues,
// the re-eliminated cliques and their links), leaving the window bit for bit
// as it was. Recording may allocate (while warming up) and so may throw;
// undoing and finishing never allocate and never throw. Decides nothing
// else.
#include <algorithm>

#include <Eigen/Core>

#include "bayes_tree_smoother.hpp"

namespace fixlag::bayes_tree {

void BayesTreeSmoother::journalVariable(int v) {
  Variable& x = vars_[v];
  if (x.journal_stamp == update_serial_) return;
  const std::size_t at = journal_.values.append(x.theta.data(), static_cast<std::size_t>(x.theta.size()));
  journal_.values.append(x.delta.data(), static_cast<std::size_t>(x.delta.size()));
  journal_.values.append(x.delta_sent.data(), static_cast<std::size_t>(x.delta_sent.size()));
  journal_.variables.push_back({v, at});
  x.journal_stamp = update_serial_;
}

namespace {

std::size_t appendLinearization(ValueBuffer& buf, const FactorSlot& s) {
  const std::size_t at = buf.append(s.A.data(), static_cast<std::size_t>(s.A.size()));
  buf.append(s.b.data(), static_cast<std::size_t>(s.b.size()));
  buf.append(s.residual.data(), static_cast<std::size_t>(s.residual.size()));
  buf.append(s.jacobian.data(), static_cast<std::size_t>(s.jacobian.size()));
  return at;
}

// Sizes never change after addFactor(), so these copies allocate nothing.
void restoreLinearization(FactorSlot& s, const Journal::FactorBefore& f, const double* p) noexcept {
  s.A = Eigen::Map<const Eigen::MatrixXd>(p, s.A.rows(), s.A.cols());
  p += s.A.size();
  s.b = Eigen::Map<const Eigen::VectorXd>(p, s.b.size());
  p += s.b.size();
  s.residual = Eigen::Map<const Eigen::VectorXd>(p, s.residual.size());
  p += s.residual.size();
  s.jacobian = Eigen::Map<const Eigen::MatrixXd>(p, s.jacobian.rows(), s.jacobian.cols());
  for (std::size_t i = 0; i < s.jacobian_blocks.size(); ++i)
    s.jacobian_blocks[i] = s.jacobian.middleCols(s.offsets[i], s.jacobian_blocks[i].cols());
  s.weight = f.weight;
  s.dirty = f.dirty;
  // What was restored is the evaluation at the restored θ, unless the factor
  // was waiting for one.
  s.evaluated_at_theta = !f.dirty;
}

}  // namespace

// Before a factor is marked dirty (it is then relinearized).
void BayesTreeSmoother::journalFactor(int fi) {
  FactorSlot& s = factors_[fi];
  if (s.journal_stamp != update_serial_) {
    journal_.factors_before.push_back({fi, appendLinearization(journal_.values, s), s.weight, s.dirty});
    s.journal_stamp = update_serial_;
  }
  journal_.factors.push_back({fi, appendLinearization(journal_.iteration_values, s), s.weight, s.dirty});
}

void BayesTreeSmoother::journalTheta(int v) {
  const Variable& x = vars_[v];
  const std::size_t at = journal_.iteration_values.append(x.theta.data(), static_cast<std::size_t>(x.theta.size()));
  journal_.iteration_values.append(x.delta.data(), static_cast<std::size_t>(x.delta.size()));
  journal_.thetas.push_back({v, at});
}

// Before commit() changes the tree: what it will overwrite. Reserving
// first makes the commit itself unable to fail half way.
void BayesTreeSmoother::journalCommit(const Staged& st) {
  if (!journal_.tree_changed) {
    journal_.roots = roots_;
    journal_.order_counter = order_counter_;
    journal_.tree_changed = true;
  }
  for (int c : st.detached) journal_.retired_cliques.push_back(c);
  for (int c : st.created) journal_.created_cliques.push_back(c);
  for (int o : st.orphans) journal_.orphan_parents.push_back({o, cliques_[o].parent, 0});
  for (int v : st.vars) journal_.var_placements.push_back({v, vars_[v].clique, vars_[v].order});
  for (int c : st.created)
    for (int fi : cliques_[c].factors) journal_.factor_placements.push_back({fi, factors_[fi].clique, 0});
  roots_.reserve(roots_.size() + st.roots.size());
}

void BayesTreeSmoother::rollbackIteration() noexcept {
  const ValueBuffer& buf = journal_.iteration_values;
  for (auto it = journal_.factors.rbegin(); it != journal_.factors.rend(); ++it) {
    restoreLinearization(factors_[it->factor], *it, buf.at(it->at));
    touchLinearization(factors_[it->factor]);
  }
  for (auto it = journal_.thetas.rbegin(); it != journal_.thetas.rend(); ++it) {
    Variable& x = vars_[it->var];
    const double* p = buf.at(it->at);
    x.theta = Eigen::Map<const Eigen::VectorXd>(p, x.theta.size());
    x.delta = Eigen::Map<const Eigen::VectorXd>(p + x.theta.size(), x.delta.size());
    x.delta_sent.setConstant(kUnknownDelta);
  }
  journal_.clearIteration();
}

void BayesTreeSmoother::rollbackTree() noexcept {
  if (!journal_.tree_changed) return;
  // Newest records first, so that what stays is the oldest: the state
  // before the update.
  for (auto it = journal_.factor_placements.rbegin(); it != journal_.factor_placements.rend(); ++it)
    factors_[it->slot].clique = it->clique;
  for (auto it = journal_.var_placements.rbegin(); it != journal_.var_placements.rend(); ++it) {
    vars_[it->slot].clique = it->clique;
    vars_[it->slot].order = it->order;
  }
  for (auto it = journal_.orphan_parents.rbegin(); it != journal_.orphan_parents.rend(); ++it)
    cliques_[it->slot].parent = it->clique;
  // A clique created by one iteration may have been retired by the next:
  // created ones go, whatever became of them.
  for (int c : journal_.created_cliques)
    if (cliques_[c].alive) cliques_.release(c);
  roots_.swap(journal_.roots);
  order_counter_ = journal_.order_counter;
  journal_.retired_cliques.clear();
  journal_.created_cliques.clear();
  journal_.tree_changed = false;
}

void BayesTreeSmoother::rollbackAll() noexcept {
  rollbackIteration();
  rollbackTree();
  for (auto it = journal_.variables.rbegin(); it != journal_.variables.rend(); ++it) {
    Variable& x = vars_[it->var];
    const double* p = journal_.values.at(it->at);
    const auto na = x.theta.size(), nd = x.delta.size();
    x.theta = Eigen::Map<const Eigen::VectorXd>(p, na);
    x.delta = Eigen::Map<const Eigen::VectorXd>(p + na, nd);
    x.delta_sent = Eigen::Map<const Eigen::VectorXd>(p + na + nd, nd);
    x.journal_stamp = 0;
  }
  for (auto it = journal_.factors_before.rbegin(); it != journal_.factors_before.rend(); ++it) {
    FactorSlot& s = factors_[it->factor];
    restoreLinearization(s, *it, journal_.values.at(it->at));
    touchLinearization(s);
    s.journal_stamp = 0;
  }
  for (auto it = journal_.added_factors.rbegin(); it != journal_.added_factors.rend(); ++it)
    if (factors_[*it].alive) removeFactor(*it);
  for (auto it = journal_.added_vars.rbegin(); it != journal_.added_vars.rend(); ++it) {
    const int v = *it;
    if (!vars_[v].alive) continue;
    by_time_.erase({vars_[v].time, v});
    var_by_key_.erase(vars_[v].key);
    vars_.release(v);
  }
  unassigned_.clear();
  extra_marked_.clear();
  // Queue flags of what this update queued, then the queues as they were.
  for (int v : relin_queue_)
    if (vars_[v].alive) vars_[v].relin_queued = false;
  for (int fi : reweight_queue_)
    if (factors_[fi].alive) factors_[fi].reweight_queued = false;
  relin_queue_.swap(journal_.relin_queue);
  reweight_queue_.swap(journal_.reweight_queue);
  for (int v : relin_queue_)
    if (vars_[v].alive) vars_[v].relin_queued = true;
  for (int fi : reweight_queue_)
    if (factors_[fi].alive) factors_[fi].reweight_queued = true;
  next_factor_id_ = journal_.next_factor_id;
  newest_time_ = journal_.newest_time;
  journal_.reset();
  invalidateSolved();
  ++pass_;
}

// A successful update: the retired cliques go.
void BayesTreeSmoother::finishUpdate() noexcept {
  for (int c : journal_.retired_cliques)
    if (cliques_[c].alive) cliques_.release(c);
  journal_.retired_cliques.clear();
  journal_.created_cliques.clear();
  journal_.tree_changed = false;
}

}  // namespace fixlag::bayes_tree
