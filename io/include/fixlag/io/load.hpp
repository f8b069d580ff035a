// Whole-file convenience on top of DataReader.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/issue.hpp"
#include "fixlag/common/records.hpp"

namespace fixlag::io {

struct LoadResult {
  bool ok = false;               ///< false: `error` says why (nothing usable)
  std::vector<Epoch> epochs;
  std::vector<Issue> issues;     ///< skipped lines (lenient mode)
  std::optional<Issue> error;
  ReaderStats stats;
};

/// Reads a whole measurement file into epochs. Never throws.
LoadResult loadFile(const std::string& path, const ReaderOptions& options = {});

}  // namespace fixlag::io
