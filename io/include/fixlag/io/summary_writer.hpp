// JSON summary of a run: error statistics and whatever else the caller adds.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/common/status.hpp"

namespace fixlag::io {

/// Summary statistics of a list of errors (m): what a run reports per error kind.
struct ErrorStats {
  std::size_t count = 0;
  double median = 0;
  double mean = 0;
  double rmse = 0;
  double p95 = 0;  ///< 95th percentile, linear interpolation between order statistics
  double max = 0;
};

/// Statistics of `values`; nullopt when empty. Non-finite values are ignored.
std::optional<ErrorStats> computeErrorStats(std::vector<double> values);

/// Quantile q in [0, 1] of sorted values: linear interpolation at position
/// q·(n−1) (the "type 7" definition of R and NumPy's default).
double quantileSorted(const std::vector<double>& sorted, double q);

nlohmann::json toJson(const ErrorStats& stats);

/// Writes `summary` pretty-printed to `path`. Fails with an I/O error naming
/// the file when it cannot be written. Never throws.
Status writeJsonFile(const std::string& path, const nlohmann::json& summary);

}  // namespace fixlag::io
