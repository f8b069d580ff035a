// JSON summary of a run: error statistics and whatever else the caller adds.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace fixlag::io {

/// The statistics PROBLEM.md asks for, of a list of errors (m).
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

/// Writes `summary` pretty-printed to `path`. Returns false and sets `why`
/// when the file cannot be written. Never throws.
bool writeJsonFile(const std::string& path, const nlohmann::json& summary,
                   std::string* why = nullptr);

}  // namespace fixlag::io
