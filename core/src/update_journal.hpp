// The undo journal of one update: what an update changed in the window
// (new slots, old linearization points, old factor linearizations, the
// queues as they were), recorded before each change so that a refused
// update can be undone exactly. Its lists keep their storage across updates.
#pragma once

#include <cstddef>
#include <iterator>
#include <vector>

#include <Eigen/Core>

namespace fixlag::bayes_tree {

// A list whose cleared entries keep their storage: the journal records
// matrices of the same few sizes every update, and re-assigning an entry of
// the right size allocates nothing.
template <class T>
class ReusableList {
 public:
  ReusableList() = default;
  ReusableList(const ReusableList&) = default;
  ReusableList& operator=(const ReusableList&) = default;
  // A moved-from vector is empty while n_ would stay: no moves.
  ReusableList(ReusableList&&) = delete;
  ReusableList& operator=(ReusableList&&) = delete;

  T& add() {
    if (n_ == items_.size()) items_.emplace_back();
    return items_[n_++];
  }
  void clear() { n_ = 0; }
  std::size_t size() const { return n_; }
  T* begin() { return items_.data(); }
  T* end() { return items_.data() + n_; }
  const T* begin() const { return items_.data(); }
  const T* end() const { return items_.data() + n_; }
  std::reverse_iterator<T*> rbegin() { return std::reverse_iterator<T*>(end()); }
  std::reverse_iterator<T*> rend() { return std::reverse_iterator<T*>(begin()); }

 private:
  std::vector<T> items_;
  std::size_t n_ = 0;
};

// One entry per change to undo if an update fails.
struct Journal {
  struct ThetaChange {
    int var;
    Eigen::VectorXd theta, delta;
    bool queued;
  };
  struct FactorChange {
    int factor;
    Eigen::MatrixXd A;
    Eigen::VectorXd b;
    double weight;
    bool dirty;
  };
  std::vector<int> added_vars;
  std::vector<int> added_factors;
  ReusableList<ThetaChange> thetas;
  ReusableList<FactorChange> factors;
  std::vector<int> relin_queue;
  std::vector<int> reweight_queue;

  /// Empty, keeping the storage.
  void reset() {
    added_vars.clear();
    added_factors.clear();
    thetas.clear();
    factors.clear();
    relin_queue.clear();
    reweight_queue.clear();
  }
};

}  // namespace fixlag::bayes_tree
