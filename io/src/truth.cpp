#include "fixlag/io/truth.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

#include "fixlag/io/data_reader.hpp"

namespace fixlag::io {

Truth::Truth(std::vector<PointRecord> points) : points_(std::move(points)) {
  std::stable_sort(points_.begin(), points_.end(),
                   [](const PointRecord& a, const PointRecord& b) { return a.time < b.time; });
}

Truth Truth::stationary(const PointRecord& position) {
  Truth truth({position});
  truth.stationary_ = true;
  return truth;
}

const PointRecord* Truth::nearest(double t, double tolerance) const {
  if (points_.empty() || !std::isfinite(t)) return nullptr;
  if (stationary_) return &points_.front();
  const auto it = std::lower_bound(points_.begin(), points_.end(), t,
                                   [](const PointRecord& p, double v) { return p.time < v; });
  const PointRecord* best = nullptr;
  double best_dt = tolerance;
  // The nearest is the first at or after t, or the one before it.
  if (it != points_.end() && std::abs(it->time - t) <= best_dt) {
    best = &*it;
    best_dt = std::abs(it->time - t);
  }
  if (it != points_.begin()) {
    const auto prev = std::prev(it);
    if (std::abs(prev->time - t) <= best_dt) best = &*prev;
  }
  return best;
}

Result<LoadedTruth> loadTruth(const std::string& path, const ReaderOptions& options) {
  try {
    LoadedTruth result;
    DataReader reader(path, options);
    std::vector<PointRecord> points;
    Record r;
    ReadStatus status;
    while ((status = reader.next(r)) == ReadStatus::kOk) {
      if (const auto* p = std::get_if<PointRecord>(&r)) {
        points.push_back(*p);
      } else {
        ++result.other_records;
      }
    }
    if (status != ReadStatus::kEndOfInput)
      return reader.error() ? reader.error()->toStatus() : Status::internal(path + ": the reader stopped without an error");
    result.truth = Truth(std::move(points));
    result.issues = reader.issues();
    return result;
  } catch (const std::exception& e) {  // allocation failure and the like
    return Status::internal(Issue{path, 0, "", 0, std::string("internal error: ") + e.what()}.toString());
  }
}

}  // namespace fixlag::io
