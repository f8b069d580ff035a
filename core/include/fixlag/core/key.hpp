// Keys name variables. A key is a plain 64-bit number; symbol() packs a
// letter and an index into one so that keys read well in messages.
#pragma once

#include <cstdint>
#include <string>

namespace fixlag {

using Key = std::uint64_t;

/// Key made of a letter (the variable's kind, 'x' for a state, 's' for a
/// switch, ...) and an index (the epoch, the measurement number, ...).
constexpr Key symbol(char letter, std::uint64_t index) {
  return (static_cast<Key>(static_cast<unsigned char>(letter)) << 56) |
         (index & 0x00FFFFFFFFFFFFFFull);
}
constexpr char symbolLetter(Key key) { return static_cast<char>(key >> 56); }
constexpr std::uint64_t symbolIndex(Key key) { return key & 0x00FFFFFFFFFFFFFFull; }

/// "x12" for symbol('x', 12); the plain number for keys made otherwise.
std::string keyToString(Key key);

}  // namespace fixlag
