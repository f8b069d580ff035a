// Values: the value of each variable, by key, with the manifold it lives on.
// Kept apart from factors (factors only name keys).
#pragma once

#include <Eigen/Core>
#include <unordered_map>
#include <vector>

#include "fixlag/core/key.hpp"
#include "fixlag/core/manifold.hpp"

namespace fixlag {

class Values {
 public:
  struct Entry {
    VariableType type;
    Eigen::VectorXd value;  ///< ambient numbers
  };

  /// Inserts or replaces.
  void insert(Key key, VariableType type, Eigen::VectorXd value);
  void insertVector(Key key, const Eigen::VectorXd& value) {
    insert(key, VariableType::vector(static_cast<int>(value.size())), value);
  }
  bool contains(Key key) const { return map_.count(key) != 0; }
  /// nullptr when absent: the query for a key that may be missing.
  const Entry* find(Key key) const;
  Entry* find(Key key);
  /// The value / type of a key that is present. Precondition: contains(key)
  /// (asserted in debug builds; use find() when the key may be absent).
  /// Never throws.
  const Eigen::VectorXd& at(Key key) const;
  const VariableType& type(Key key) const;
  std::size_t size() const { return map_.size(); }
  std::vector<Key> keys() const;
  void erase(Key key) { map_.erase(key); }

  const std::unordered_map<Key, Entry>& entries() const { return map_; }

 private:
  std::unordered_map<Key, Entry> map_;
};

}  // namespace fixlag
