#include "fixlag/eval/streaming_quantiles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fixlag/io/summary_writer.hpp"

namespace fixlag::eval {

Status StreamingQuantilesOptions::validate() const {
  if (exact_capacity < 1) return Status::invalidArgument("StreamingQuantilesOptions: exact_capacity must be >= 1");
  if (!(relative_resolution > 0 && relative_resolution <= 0.1))
    return Status::invalidArgument("StreamingQuantilesOptions: relative_resolution must be in (0, 0.1]");
  if (!(smallest > 0 && largest > smallest && std::isfinite(largest)))
    return Status::invalidArgument("StreamingQuantilesOptions: need 0 < smallest < largest < inf");
  if (std::log(largest / smallest) / std::log1p(relative_resolution) > 1e7)
    return Status::invalidArgument(
        "StreamingQuantilesOptions: more than 1e7 bins; narrow [smallest, largest] or coarsen the resolution");
  return Status::success();
}

StreamingQuantiles::StreamingQuantiles(const StreamingQuantilesOptions& options)
    : options_(options.validate().ok() ? options : StreamingQuantilesOptions{}) {
  log_step_ = std::log1p(options_.relative_resolution);
  n_bins_ = static_cast<std::size_t>(std::ceil(std::log(options_.largest / options_.smallest) / log_step_)) + 2;
}

std::size_t StreamingQuantiles::binOf(double v) const {
  if (!(v >= options_.smallest)) return 0;
  if (v > options_.largest) return n_bins_ - 1;
  const auto b = static_cast<std::size_t>(std::log(v / options_.smallest) / log_step_) + 1;
  return std::min(b, n_bins_ - 2);
}

// Bin b >= 1 holds [smallest·s^(b−1), smallest·s^b) with s = 1 + resolution:
// its geometric centre is within resolution/2 of anything in it.
double StreamingQuantiles::valueOfBin(std::size_t bin) const {
  if (bin == 0) return below_sum_ / double(bins_[0]);
  if (bin == n_bins_ - 1) return above_sum_ / double(bins_[n_bins_ - 1]);
  return options_.smallest * std::exp((double(bin) - 0.5) * log_step_);
}

void StreamingQuantiles::add(double value) {
  if (!std::isfinite(value)) return;
  if (bins_.empty()) {  // all storage at once, on the first value
    exact_.reserve(options_.exact_capacity);
    bins_.assign(n_bins_, 0);
  }
  if (count_ == 0) min_ = max_ = value;
  ++count_;
  sum_ += value;
  sum_sq_ += value * value;
  min_ = std::min(min_, value);
  max_ = std::max(max_, value);
  if (!histogram_) {
    if (exact_.size() < options_.exact_capacity) {
      exact_.push_back(value);  // within the capacity reserved: no allocation
      return;
    }
    toHistogram();
  }
  const std::size_t b = binOf(value);
  if (b == 0) below_sum_ += value;
  if (b == n_bins_ - 1) above_sum_ += value;
  ++bins_[b];
}

void StreamingQuantiles::toHistogram() {
  histogram_ = true;
  for (double v : exact_) {
    const std::size_t b = binOf(v);
    if (b == 0) below_sum_ += v;
    if (b == n_bins_ - 1) above_sum_ += v;
    ++bins_[b];
  }
  exact_.clear();  // keeps its capacity: no memory returned mid-run
}

// While exact, the sums are taken over the sorted values, as
// io::computeErrorStats takes them: the same bits as sorting every value.
double StreamingQuantiles::mean() const {
  if (count_ == 0) return std::nan("");
  if (histogram_) return sum_ / double(count_);
  double sum = 0;
  for (double v : sorted()) sum += v;
  return sum / double(count_);
}

double StreamingQuantiles::rms() const {
  if (count_ == 0) return std::nan("");
  if (histogram_) return std::sqrt(sum_sq_ / double(count_));
  double sum_sq = 0;
  for (double v : sorted()) sum_sq += v * v;
  return std::sqrt(sum_sq / double(count_));
}

std::vector<double> StreamingQuantiles::sorted() const {
  std::vector<double> v = exact_;
  std::sort(v.begin(), v.end());
  return v;
}
double StreamingQuantiles::min() const { return count_ ? min_ : std::nan(""); }
double StreamingQuantiles::max() const { return count_ ? max_ : std::nan(""); }

double StreamingQuantiles::valueAtRank(std::size_t rank) const {
  if (rank == 0) return min_;
  if (rank + 1 >= count_) return max_;
  std::size_t seen = 0;
  for (std::size_t b = 0; b < n_bins_; ++b) {
    seen += bins_[b];
    if (seen > rank) return std::clamp(valueOfBin(b), min_, max_);
  }
  return max_;
}

double StreamingQuantiles::quantile(double q) const {
  if (count_ == 0) return std::nan("");
  if (!histogram_) return io::quantileSorted(sorted(), q);
  const double pos = std::clamp(q, 0.0, 1.0) * double(count_ - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const double a = valueAtRank(lo);
  if (pos == double(lo)) return a;
  return a + (pos - double(lo)) * (valueAtRank(lo + 1) - a);
}

std::optional<io::ErrorStats> errorStats(const StreamingQuantiles& q) {
  if (q.empty()) return std::nullopt;
  io::ErrorStats s;
  s.count = q.count();
  s.median = q.quantile(0.5);
  s.mean = q.mean();
  s.rmse = q.rms();
  s.p95 = q.quantile(0.95);
  s.max = q.max();
  return s;
}

}  // namespace fixlag::eval
