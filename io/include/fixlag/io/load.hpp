// Whole-file convenience on top of DataReader.
#pragma once

#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/io/data_reader.hpp"
#include "fixlag/io/issue.hpp"
#include "fixlag/common/records.hpp"

namespace fixlag::io {

/// A whole measurement file, read.
struct LoadedData {
  std::vector<Epoch> epochs;
  std::vector<Issue> issues;     ///< skipped lines (lenient mode)
  ReaderStats stats;
};

/// Reads a whole measurement file into epochs. Never throws. Fails with the
/// reader's error as Issue::toStatus() gives it (file, line and field in the
/// message): an I/O error for a file that cannot be read, a parse error for
/// the first bad line in strict mode.
Result<LoadedData> loadFile(const std::string& path, const ReaderOptions& options = {});

}  // namespace fixlag::io
