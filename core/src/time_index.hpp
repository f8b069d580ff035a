// The window's non-static variables ordered by (time, slot): one sorted
// vector whose front is consumed by marginalization and whose back grows
// with each epoch, so that a warm window inserts and erases without
// allocating (a node-based set allocates a node per variable).
#pragma once

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

namespace fixlag::detail {

class TimeIndex {
 public:
  using Entry = std::pair<double, int>;  // (time, variable slot)

  bool empty() const { return head_ == items_.size(); }
  const Entry* begin() const { return items_.data() + head_; }
  const Entry* end() const { return items_.data() + items_.size(); }
  const Entry& newest() const { return items_.back(); }

  /// Allocates only when the vector must grow (strong guarantee): the
  /// consumed prefix is reclaimed first, whichever way the entry goes in
  /// (variables of one epoch come in slot order, not always ascending).
  void insert(const Entry& e) {
    compactIfFull();
    if (items_.empty() || items_.back() < e) {  // the usual case: a new epoch
      items_.push_back(e);
      return;
    }
    const auto it = std::lower_bound(items_.begin() + static_cast<std::ptrdiff_t>(head_), items_.end(), e);
    if (it != items_.end() && *it == e) return;
    items_.insert(it, e);
  }
  /// Never throws.
  void erase(const Entry& e) noexcept {
    const auto first = items_.begin() + static_cast<std::ptrdiff_t>(head_);
    const auto it = std::lower_bound(first, items_.end(), e);
    if (it == items_.end() || *it != e) return;
    if (it == first) {
      ++head_;  // marginalization: the oldest leave first
      if (empty()) clear();
    } else {
      items_.erase(it);
    }
  }
  void clear() noexcept {
    items_.clear();
    head_ = 0;
  }

 private:
  // Moves the live entries to the front when the consumed prefix is as long
  // as they are, before a push_back would grow the vector.
  void compactIfFull() noexcept {
    if (items_.size() < items_.capacity() || head_ == 0) return;
    items_.erase(items_.begin(), items_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
  std::vector<Entry> items_;
  std::size_t head_ = 0;
};

}  // namespace fixlag::detail
