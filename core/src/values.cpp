#include "fixlag/core/values.hpp"

#include <cassert>

namespace fixlag {

void Values::insert(Key key, VariableType type, Eigen::VectorXd value) {
  map_[key] = Entry{type, std::move(value)};
}

const Values::Entry* Values::find(Key key) const {
  auto it = map_.find(key);
  return it == map_.end() ? nullptr : &it->second;
}

Values::Entry* Values::find(Key key) {
  auto it = map_.find(key);
  return it == map_.end() ? nullptr : &it->second;
}

const Eigen::VectorXd& Values::at(Key key) const {
  const Entry* e = find(key);
  assert(e && "Values::at: the key is not present (use find())");
  return e->value;
}

const VariableType& Values::type(Key key) const {
  const Entry* e = find(key);
  assert(e && "Values::type: the key is not present (use find())");
  return e->type;
}

std::vector<Key> Values::keys() const {
  std::vector<Key> out;
  out.reserve(map_.size());
  for (const auto& [k, v] : map_) out.push_back(k);
  return out;
}

}  // namespace fixlag
