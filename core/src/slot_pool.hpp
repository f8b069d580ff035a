// A vector of slots with a free list: indices stay valid, freed slots are
// reused, so memory stays flat however long the smoother runs. acquire() may
// allocate (and throw); release() never does: the free list always has room
// for every slot.
#pragma once

#include <vector>

namespace fixlag::detail {

template <typename T>
class SlotPool {
 public:
  int acquire() {
    if (!free_.empty()) {
      const int i = free_.back();
      free_.pop_back();
      items_[i].alive = true;
      return i;
    }
    free_.reserve(items_.size() + 1);
    items_.emplace_back();
    items_.back().alive = true;
    return static_cast<int>(items_.size()) - 1;
  }
  void release(int i) noexcept {
    items_[i].alive = false;
    items_[i].reset();
    free_.push_back(i);
  }
  T& operator[](int i) { return items_[i]; }
  const T& operator[](int i) const { return items_[i]; }
  int capacity() const { return static_cast<int>(items_.size()); }
  int live() const { return capacity() - static_cast<int>(free_.size()); }
  void clear() {
    items_.clear();
    free_.clear();
  }

 private:
  std::vector<T> items_;
  std::vector<int> free_;
};

}  // namespace fixlag::detail
