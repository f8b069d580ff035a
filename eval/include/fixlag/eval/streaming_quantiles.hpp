// Order statistics of a stream of non-negative numbers (errors, latencies,
// counts) in memory that does not grow with the stream.
//
// The first `exact_capacity` values are kept as they are, so a short run
// (a test, the bundled drive) gets exactly what sorting every value gives:
// quantiles by linear interpolation at position q·(n−1), as
// io::quantileSorted. Past that the values go into a histogram of
// logarithmic bins whose width is `relative_resolution` of the value, so a
// quantile is then within that relative error of the exact one. Count, mean,
// root mean square, minimum and maximum stay exact throughout.
//
// All storage is taken by the first add(): what a long run holds after its
// first epoch is what it holds at the end.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/io/summary_writer.hpp"

namespace fixlag::eval {

struct StreamingQuantilesOptions {
  std::size_t exact_capacity = 4096;  ///< values kept exactly before the histogram takes over
  double relative_resolution = 1e-3;  ///< histogram bin width relative to the value, in (0, 0.1]
  /// Values below `smallest` (zero included) share one bin that stands for
  /// their mean; values above `largest` one that stands for theirs.
  double smallest = 1e-6;
  double largest = 1e9;
  Status validate() const;
};

class StreamingQuantiles {
 public:
  /// Options must validate(); invalid ones fall back to the defaults.
  explicit StreamingQuantiles(const StreamingQuantilesOptions& options = {});

  /// Ignores non-finite values; negative ones count as below `smallest`.
  void add(double value);

  std::size_t count() const { return count_; }
  bool empty() const { return count_ == 0; }
  /// Exact; NaN when empty.
  double mean() const;
  double rms() const;
  double min() const;
  double max() const;
  /// q in [0, 1] (clamped); NaN when empty. Exact while count() <=
  /// exact_capacity, else within relative_resolution of the exact value.
  double quantile(double q) const;
  /// True once the histogram holds the values (quantiles approximate).
  bool approximate() const { return histogram_; }

 private:
  std::size_t binOf(double v) const;
  double valueOfBin(std::size_t bin) const;
  double valueAtRank(std::size_t rank) const;  ///< histogram mode, 0-based
  void toHistogram();
  std::vector<double> sorted() const;  ///< the exact values, sorted

  StreamingQuantilesOptions options_;
  double log_step_ = 0;  ///< log(1 + relative_resolution)
  std::size_t n_bins_ = 0;
  std::vector<double> exact_;        ///< while not approximate()
  std::vector<std::uint32_t> bins_;  ///< [0]: below smallest, [n-1]: above largest
  bool histogram_ = false;
  double below_sum_ = 0, above_sum_ = 0;
  std::size_t count_ = 0;
  double sum_ = 0, sum_sq_ = 0, min_ = 0, max_ = 0;
};

/// The summary of a run's error kind (median, p95, mean, RMSE, max) from
/// its stream; nullopt when empty.
std::optional<io::ErrorStats> errorStats(const StreamingQuantiles& q);

}  // namespace fixlag::eval
