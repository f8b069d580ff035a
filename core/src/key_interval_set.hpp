// A set of keys kept as sorted closed intervals [first, last] of consecutive
// keys: the keys that left a window, which come in runs (x0, x1, ...; one
// run per letter of symbol()), so that every key ever marginalized is
// remembered in a few intervals however long the smoother runs.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "fixlag/core/key.hpp"

namespace fixlag::detail {

class KeyIntervalSet {
 public:
  bool contains(Key k) const {
    auto it = upperBound(k);
    return it != runs_.begin() && std::prev(it)->last >= k;
  }
  /// Room for n more inserts that cannot allocate (each adds at most one run).
  void reserve(std::size_t n) {
    // Geometric: a key pattern that adds a run per update must not copy the
    // whole set every update.
    if (runs_.capacity() < runs_.size() + n) runs_.reserve(std::max(2 * runs_.capacity(), runs_.size() + n));
  }
  /// Never throws once reserve() made room.
  void insert(Key k) {
    auto it = upperBound(k);  // first run starting after k
    if (it != runs_.begin()) {
      auto prev = std::prev(it);
      if (prev->last >= k) return;
      if (prev->last + 1 == k) {  // extends the run before
        prev->last = k;
        if (it != runs_.end() && it->first == k + 1) {  // and joins the next
          prev->last = it->last;
          runs_.erase(it);
        }
        return;
      }
    }
    if (it != runs_.end() && it->first == k + 1) {
      it->first = k;
      return;
    }
    runs_.insert(it, Run{k, k});
  }
  std::size_t runs() const { return runs_.size(); }
  void clear() { runs_.clear(); }

 private:
  struct Run {
    Key first, last;
  };
  std::vector<Run>::iterator upperBound(Key k) {
    return std::upper_bound(runs_.begin(), runs_.end(), k, [](Key a, const Run& r) { return a < r.first; });
  }
  std::vector<Run>::const_iterator upperBound(Key k) const {
    return std::upper_bound(runs_.begin(), runs_.end(), k, [](Key a, const Run& r) { return a < r.first; });
  }
  std::vector<Run> runs_;
};

}  // namespace fixlag::detail
