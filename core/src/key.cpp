#include "fixlag/core/key.hpp"

#include <cctype>

namespace fixlag {

std::string keyToString(Key key) {
  const char letter = symbolLetter(key);
  if (std::isalpha(static_cast<unsigned char>(letter))) {
    return std::string(1, letter) + std::to_string(symbolIndex(key));
  }
  return std::to_string(key);
}

}  // namespace fixlag
