// Records what an update changes (a factor's linearization before it is
// marked dirty) and undoes it: one failed iteration alone, or the whole
// refused update (new slots, linearization points, factor linearizations,
// queues), leaving the estimates bit for bit as they were. Decides nothing
// else.
#include "bayes_tree_smoother.hpp"

namespace fixlag::bayes_tree {

void BayesTreeSmoother::journalFactor(int fi) {
  const FactorSlot& s = factors_[fi];
  Journal::FactorChange& c = journal_.factors.add();
  c.factor = fi;
  c.A = s.A;
  c.b = s.b;
  c.weight = s.weight;
  c.dirty = s.dirty;
}

void BayesTreeSmoother::rollbackIteration() {
  for (auto it = journal_.factors.rbegin(); it != journal_.factors.rend(); ++it) {
    FactorSlot& s = factors_[it->factor];
    s.A = it->A;
    s.b = it->b;
    s.weight = it->weight;
    s.dirty = it->dirty;
  }
  for (auto it = journal_.thetas.rbegin(); it != journal_.thetas.rend(); ++it) {
    vars_[it->var].theta = it->theta;
    vars_[it->var].delta = it->delta;
    vars_[it->var].delta_sent.setConstant(kUnknownDelta);
  }
  journal_.factors.clear();
  journal_.thetas.clear();
}

void BayesTreeSmoother::rollbackAll() {
  rollbackIteration();
  for (int fi : journal_.added_factors)
    if (factors_[fi].alive) removeFactor(fi);
  for (int v : journal_.added_vars) {
    if (!vars_[v].alive) continue;
    by_time_.erase({vars_[v].time, v});
    var_by_key_.erase(vars_[v].key);
    vars_.release(v);
  }
  unassigned_.clear();
  extra_marked_.clear();
  relin_queue_ = journal_.relin_queue;
  reweight_queue_ = journal_.reweight_queue;
  for (int v : relin_queue_)
    if (vars_[v].alive) vars_[v].relin_queued = true;
  for (int fi : reweight_queue_)
    if (factors_[fi].alive) factors_[fi].reweight_queued = true;
  ++pass_;
}

void BayesTreeSmoother::safeRollback() noexcept {
  try {
    rollbackAll();
  } catch (...) {
  }
}

}  // namespace fixlag::bayes_tree
