// Elimination orderings for the Bayes tree (private to core).
#pragma once

#include <cstddef>
#include <vector>

namespace fixlag::detail {

/// Rows of integers whose storage survives being emptied and shrunk:
/// reset(n) leaves n empty rows and keeps every row allocated so far (each
/// with room for at least kMinRow entries, so that a row re-filled with a
/// few more than last time does not grow), so a warm update re-fills them
/// without allocating.
class NestedRows {
 public:
  static constexpr std::size_t kMinRow = 32;
  void reset(std::size_t n) {
    if (rows_.size() < n) rows_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      rows_[i].clear();
      if (rows_[i].capacity() < kMinRow) rows_[i].reserve(kMinRow);
    }
    size_ = n;
  }
  std::size_t size() const { return size_; }
  std::vector<int>& operator[](std::size_t i) { return rows_[i]; }
  const std::vector<int>& operator[](std::size_t i) const { return rows_[i]; }
  const std::vector<int>* begin() const { return rows_.data(); }
  const std::vector<int>* end() const { return rows_.data() + size_; }

 private:
  std::vector<std::vector<int>> rows_;
  std::size_t size_ = 0;
};

/// Fill-reducing ordering of `num_vars` variables, constrained by groups:
/// every variable of group g is eliminated before any of a larger group (the
/// oldest epochs first, the newest last, so that the newest sit at the root).
/// `structures` lists the variables each factor (or cached separator factor)
/// touches. Uses CCOLAMD, except where no choice changes the fill (at most
/// two variables, or at most two a group), and falls back to sorting by
/// group if CCOLAMD refuses the input; that sort keeps the given order within
/// a group. The workspace keeps its storage between calls (no allocation
/// once it has seen a problem of the size).
class ConstrainedOrdering {
 public:
  /// The variables in elimination order (valid until the next call).
  const std::vector<int>& compute(int num_vars, const NestedRows& structures, const std::vector<int>& groups);

 private:
  const std::vector<int>& sortedByGroup(int n, const std::vector<int>& groups);
  std::vector<int> order_, sorted_, count_, A_, p_, fill_, distinct_, cmember_;
};

}  // namespace fixlag::detail
