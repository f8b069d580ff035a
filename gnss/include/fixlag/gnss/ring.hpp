// A FIFO of values in one ring of storage that grows (doubling) only when
// full: once it has held its largest count, pushing and popping allocate
// nothing. For per-epoch bookkeeping on the real-time path.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace fixlag::gnss {

template <typename T>
class Ring {
 public:
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t capacity() const { return storage_.size(); }
  /// i-th value from the oldest (i < size()).
  const T& operator[](std::size_t i) const { return storage_[(head_ + i) % storage_.size()]; }
  T& operator[](std::size_t i) { return storage_[(head_ + i) % storage_.size()]; }
  const T& front() const { return (*this)[0]; }

  void push_back(T v) {
    if (size_ == storage_.size()) grow();
    storage_[(head_ + size_) % storage_.size()] = std::move(v);
    ++size_;
  }
  /// Precondition: !empty().
  void pop_front() {
    storage_[head_] = T{};  // what it holds goes now, not when overwritten
    head_ = (head_ + 1) % storage_.size();
    --size_;
  }

 private:
  void grow() {
    std::vector<T> next(storage_.empty() ? 16 : 2 * storage_.size());
    for (std::size_t i = 0; i < size_; ++i) next[i] = std::move(storage_[(head_ + i) % storage_.size()]);
    storage_ = std::move(next);
    head_ = 0;
  }

  std::vector<T> storage_;
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace fixlag::gnss
