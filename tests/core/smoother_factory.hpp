// The two fixed-lag smoothers, for tests parametrized over both.
#pragma once

#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "fixlag/core/smoother.hpp"

namespace fixlag::test {

struct SmootherFactory {
  std::string name;
  std::function<std::unique_ptr<Smoother>(const SmootherOptions&)> make;
};

// Readable test names in ctest instead of a byte dump.
inline void PrintTo(const SmootherFactory& f, std::ostream* os) { *os << f.name; }

inline SmootherFactory incrementalFactory() {
  return {"Incremental", [](const SmootherOptions& o) { return makeIncrementalSmoother(o).value(); }};
}
inline SmootherFactory batchFactory() {
  return {"Batch", [](const SmootherOptions& o) { return makeBatchSmoother(o).value(); }};
}

}  // namespace fixlag::test
