#include "fixlag/core/key.hpp"

#include <cctype>

namespace fixlag {

std::string keyToString(Key key) {
  const char letter = symbolLetter(key);
  if (!std::isalpha(static_cast<unsigned char>(letter))) return std::to_string(key);
  std::string out = std::to_string(symbolIndex(key));
  out.insert(out.begin(), letter);
  return out;
}

}  // namespace fixlag
