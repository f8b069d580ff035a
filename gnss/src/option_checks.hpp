// Helpers the gnss option checks share: a number as a message shows it, the
// "positive and finite" test and the integer lower bound. Private to the gnss library.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fixlag/common/status.hpp"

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

/// Ok when `v` >= `min`, else "<what> must be >= <min>; got <v>".
inline Status atLeast(const std::string& what, int v, int min) {
  if (v >= min) return Status::success();
  return Status::invalidArgument(what + " must be >= " + std::to_string(min) + "; got " + std::to_string(v));
}

}  // namespace fixlag::gnss::detail
