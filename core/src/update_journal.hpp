// The undo journal of one update: everything an update changes in the window
// (new slots, variables' linearization points and solutions, factors'
// linearizations, the queues, the tree's cliques and links), recorded before
// each change so that an update that fails at any point (a refused factor, a
// singular system, an exception from a factor or an allocation) can be
// undone exactly. Values are kept in flat buffers that keep their storage
// across updates, so journalling allocates nothing once warm.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace fixlag::bayes_tree {

// Numbers copied out of the window, appended one record after another.
class ValueBuffer {
 public:
  /// Appends n numbers, returns where they start.
  std::size_t append(const double* p, std::size_t n) {
    const std::size_t at = values_.size();
    values_.insert(values_.end(), p, p + n);
    return at;
  }
  const double* at(std::size_t offset) const { return values_.data() + offset; }
  void clear() { values_.clear(); }

 private:
  std::vector<double> values_;
};

struct Journal {
  // A variable as it was before the update first changed it: θ (ambient),
  // δ and δ_sent (tangent), at `at` in `values`, in that order.
  struct VariableBefore {
    int var;
    std::size_t at;
  };
  // A factor's linearization as it was before it was marked dirty: H
  // (total_dim²), g (total_dim), its residual and Jacobian at θ (which the
  // re-weighting test extrapolates from), at `at` in the update's `values`
  // (first change of the update) or in `iteration_values` (this iteration's).
  struct FactorBefore {
    int factor;
    std::size_t at;
    double weight;
    bool dirty;
  };
  // A relinearized variable's θ (ambient) then δ (tangent), before this
  // iteration moved it, at `at` in `iteration_values`.
  struct ThetaBefore {
    int var;
    std::size_t at;
  };
  struct Placement {  // where a variable or factor sat in the tree
    int slot;
    int clique;
    std::uint64_t order;
  };

  // The whole update.
  std::vector<int> added_vars;
  std::vector<int> added_factors;  // also the marginal priors being built
  std::vector<VariableBefore> variables;
  std::vector<FactorBefore> factors_before;
  ValueBuffer values;
  std::vector<int> relin_queue;
  std::vector<int> reweight_queue;
  // The tree: cliques detached by a commit stay allocated (retired) until
  // the update ends; created ones are released on undo.
  std::vector<int> retired_cliques;
  std::vector<int> created_cliques;
  std::vector<Placement> orphan_parents;  // slot = clique, clique = its old parent
  std::vector<Placement> var_placements;
  std::vector<Placement> factor_placements;
  std::vector<int> roots;
  bool tree_changed = false;
  std::uint64_t order_counter = 0;
  std::uint64_t next_factor_id = 0;
  double newest_time = 0;

  // The current iteration only (undone alone when a later iteration fails).
  std::vector<ThetaBefore> thetas;
  std::vector<FactorBefore> factors;
  ValueBuffer iteration_values;

  /// Empty, keeping the storage.
  void reset() {
    added_vars.clear();
    added_factors.clear();
    variables.clear();
    factors_before.clear();
    values.clear();
    relin_queue.clear();
    reweight_queue.clear();
    retired_cliques.clear();
    created_cliques.clear();
    orphan_parents.clear();
    var_placements.clear();
    factor_placements.clear();
    roots.clear();
    tree_changed = false;
    clearIteration();
  }
  void clearIteration() {
    thetas.clear();
    factors.clear();
    iteration_values.clear();
  }
};

}  // namespace fixlag::bayes_tree
