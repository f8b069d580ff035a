// Helpers the gnss option checks share: a number as a message shows it, and
// the "positive and finite" test. Private to the gnss library.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace fixlag::gnss::detail {

/// `v` for a message: shortest form that reads back ("0.95", "-1", "nan", "inf").
inline std::string number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  for (int precision = 1; precision < 17; ++precision) {
    char shorter[32];
    std::snprintf(shorter, sizeof shorter, "%.*g", precision, v);
    if (std::strtod(shorter, nullptr) == v) return shorter;
  }
  return buf;
}

inline bool finitePositive(double v) { return std::isfinite(v) && v > 0; }

}  // namespace fixlag::gnss::detail
