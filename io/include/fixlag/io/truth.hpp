// Ground truth (`point3` files) with nearest-in-time lookup.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/io/issue.hpp"
#include "fixlag/common/records.hpp"

namespace fixlag::io {

class Truth {
 public:
  Truth() = default;
  /// Points in any order; they are sorted by time.
  explicit Truth(std::vector<PointRecord> points);
  /// A static receiver's truth: `position` (time ignored) at every time.
  static Truth stationary(const PointRecord& position);

  /// The point nearest in time to t if it lies within `tolerance` seconds
  /// (stationary(): the one point, for every finite t).
  const PointRecord* nearest(double t, double tolerance = 1e-3) const;

  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  const std::vector<PointRecord>& points() const { return points_; }

 private:
  std::vector<PointRecord> points_;
  bool stationary_ = false;
};

/// A ground-truth file, read.
struct LoadedTruth {
  Truth truth;
  std::vector<Issue> issues;  ///< skipped lines (lenient mode)
  long other_records = 0;     ///< non-point3 records found in the file (ignored)
};

/// Reads the `point3` lines of a file. Never throws. Fails as loadFile() does
/// (load.hpp): the reader's error as Issue::toStatus() gives it.
Result<LoadedTruth> loadTruth(const std::string& path, const ReaderOptions& options = {});

}  // namespace fixlag::io
