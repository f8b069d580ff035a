// An index from 64-bit keys (variable keys, factor ids) to slot numbers in
// one flat table: open addressing with linear probing and backward-shift
// deletion, so that inserting and erasing allocate nothing while the number
// of entries stays within the table's capacity (a warm window), where a
// node-based map allocates a node per insert.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace fixlag::detail {

class FlatIndex {
 public:
  /// The slot stored for `key`, or -1.
  int find(std::uint64_t key) const {
    if (table_.empty()) return -1;
    for (std::size_t i = home(key);; i = next(i)) {
      const Entry& e = table_[i];
      if (e.value < 0) return -1;
      if (e.key == key) return e.value;
    }
  }
  /// Stores `value` (>= 0) for `key`, replacing what was there. Allocates
  /// only to grow the table, before changing anything (strong guarantee).
  void assign(std::uint64_t key, int value) {
    if (2 * (size_ + 1) > table_.size()) grow();
    for (std::size_t i = home(key);; i = next(i)) {
      Entry& e = table_[i];
      if (e.value < 0) {
        e = {key, value};
        ++size_;
        return;
      }
      if (e.key == key) {
        e.value = value;
        return;
      }
    }
  }
  /// Removes `key` if present; never throws.
  void erase(std::uint64_t key) noexcept {
    if (table_.empty()) return;
    std::size_t i = home(key);
    while (table_[i].value >= 0 && table_[i].key != key) i = next(i);
    if (table_[i].value < 0) return;
    // Shift later entries of the probe run back into the hole, so that no
    // tombstones accumulate and find() stops at the first empty slot.
    std::size_t hole = i;
    for (std::size_t j = next(i); table_[j].value >= 0; j = next(j)) {
      const std::size_t h = home(table_[j].key);
      // j may fill the hole if its home is not cyclically within (hole, j].
      const bool movable = hole <= j ? (h <= hole || h > j) : (h <= hole && h > j);
      if (movable) {
        table_[hole] = table_[j];
        hole = j;
      }
    }
    table_[hole].value = -1;
    --size_;
  }
  void clear() noexcept {
    for (Entry& e : table_) e.value = -1;
    size_ = 0;
  }
  std::size_t size() const { return size_; }

 private:
  struct Entry {
    std::uint64_t key = 0;
    int value = -1;  // -1: empty
  };
  std::size_t home(std::uint64_t key) const {
    // Keys are often consecutive (symbol indices, ids): mix the bits.
    std::uint64_t h = key * 0x9E3779B97F4A7C15ull;
    return static_cast<std::size_t>(h >> 17) & (table_.size() - 1);
  }
  std::size_t next(std::size_t i) const { return (i + 1) & (table_.size() - 1); }
  void grow() {
    std::vector<Entry> bigger(table_.empty() ? 64 : 2 * table_.size());
    std::vector<Entry> old;
    old.swap(table_);
    table_.swap(bigger);  // noexcept from here on
    size_ = 0;
    for (const Entry& e : old)
      if (e.value >= 0) {
        for (std::size_t i = home(e.key);; i = next(i))
          if (table_[i].value < 0) {
            table_[i] = e;
            ++size_;
            break;
          }
      }
  }
  std::vector<Entry> table_;
  std::size_t size_ = 0;
};

}  // namespace fixlag::detail
