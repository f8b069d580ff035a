// Slots with a free list: indices stay valid, freed slots are reused, so
// memory stays flat however long the smoother runs. Slots live in blocks
// that never move: growing the pool allocates one block and touches no
// existing slot (a vector would move every slot at each doubling, a
// latency spike of milliseconds while a long window fills). acquire() may
// allocate (and throw); release() never does: the free list always has
// room for every slot.
#pragma once

#include <memory>
#include <vector>

namespace fixlag::detail {

template <typename T>
class SlotPool {
 public:
  int acquire() {
    if (!free_.empty()) {
      const int i = free_.back();
      free_.pop_back();
      (*this)[i].alive = true;
      return i;
    }
    if (size_ == static_cast<int>(blocks_.size()) * kBlock) {
      free_.reserve(static_cast<std::size_t>(size_ + kBlock));
      blocks_.reserve(blocks_.size() + 1);
      blocks_.push_back(std::make_unique<T[]>(kBlock));
    }
    const int i = size_++;
    (*this)[i].alive = true;
    return i;
  }
  /// As acquire(), but takes a freed slot for which `fits(slot)` holds when
  /// there is one (the most recently freed first): a slot then comes back to
  /// the same shape of use (a pseudorange's, a state's), and its vectors and
  /// matrices need no reallocation. Without one, any freed slot (a new slot
  /// for every miss would let the pool grow without bound).
  template <typename Fits>
  int acquireFitting(const Fits& fits) {
    const std::size_t n = free_.size();
    const std::size_t lo = n > kFitWindow ? n - kFitWindow : 0;
    for (std::size_t j = n; j-- > lo;) {
      const int i = free_[j];
      if (!fits((*this)[i])) continue;
      free_[j] = free_.back();
      free_.pop_back();
      (*this)[i].alive = true;
      return i;
    }
    return acquire();
  }
  void release(int i) noexcept {
    (*this)[i].alive = false;
    (*this)[i].reset();
    free_.push_back(i);
  }
  T& operator[](int i) { return blocks_[static_cast<std::size_t>(i / kBlock)][i % kBlock]; }
  const T& operator[](int i) const { return blocks_[static_cast<std::size_t>(i / kBlock)][i % kBlock]; }
  int capacity() const { return size_; }
  int live() const { return size_ - static_cast<int>(free_.size()); }
  void clear() {
    blocks_.clear();
    free_.clear();
    size_ = 0;
  }

 private:
  static constexpr int kBlock = 256;
  static constexpr std::size_t kFitWindow = 256;  // bounds the search per acquire
  std::vector<std::unique_ptr<T[]>> blocks_;
  std::vector<int> free_;
  int size_ = 0;  // slots handed out so far (live or free)
};

}  // namespace fixlag::detail
