#include "fixlag/io/summary_writer.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>

namespace fixlag::io {

double quantileSorted(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::nan("");
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

std::optional<ErrorStats> computeErrorStats(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(),
                              [](double v) { return !std::isfinite(v); }),
               values.end());
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  ErrorStats s;
  s.count = values.size();
  double sum = 0, sum_sq = 0;
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  s.median = quantileSorted(values, 0.5);
  s.p95 = quantileSorted(values, 0.95);
  s.max = values.back();
  return s;
}

nlohmann::json toJson(const ErrorStats& stats) {
  return {{"count", stats.count}, {"median", stats.median}, {"mean", stats.mean},
          {"rmse", stats.rmse},   {"p95", stats.p95},       {"max", stats.max}};
}

Status writeJsonFile(const std::string& path, const nlohmann::json& summary) {
  try {
    std::ofstream out(path);
    if (!out.is_open()) return Status::ioError("cannot open " + path + " for writing");
    // Invalid UTF-8 is replaced instead of throwing; NaN and inf become null.
    out << summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    if (!out.good()) return Status::ioError("write to " + path + " failed");
    return Status::success();
  } catch (const std::exception& e) {
    return Status::ioError(e.what());
  }
}

}  // namespace fixlag::io
