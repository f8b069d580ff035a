#include "fixlag/gnss/correlated_error_inflation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace fixlag::gnss {

Status CorrelatedErrorOptions::validate() const {
  auto positive = [](const char* name, double v) -> Status {
    if (std::isfinite(v) && v > 0) return Status::success();
    return Status::invalidArgument(std::string("CorrelatedErrorOptions::") + name + " must be > 0 and finite; got " +
                                   std::to_string(v));
  };
  if (Status s = positive("time_constant_s", time_constant_s); !s.ok()) return s;
  if (Status s = positive("threshold", threshold); !s.ok()) return s;
  if (Status s = positive("max_gap_s", max_gap_s); !s.ok()) return s;
  if (min_lines < 2)
    return Status::invalidArgument("CorrelatedErrorOptions::min_lines must be >= 2; got " + std::to_string(min_lines));
  return Status::success();
}

const std::vector<double>& CorrelatedErrorInflation::update(double time, const std::vector<int>& satellites,
                                                            const std::vector<double>& innovations_m,
                                                            const std::vector<double>& variances_m2) {
  const std::size_t n = satellites.size();
  factors_.assign(n, 1.0);
  if (!options_.enabled || innovations_m.size() != n || variances_m2.size() != n) return factors_;
  scratch_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(innovations_m[i]) && variances_m2[i] > 0) scratch_.push_back(innovations_m[i]);
  if (static_cast<int>(scratch_.size()) < options_.min_lines) return factors_;
  // The common part (the predicted clock's error) is the same on every line.
  const std::size_t mid = scratch_.size() / 2;
  std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(mid), scratch_.end());
  double common = scratch_[mid];
  if (scratch_.size() % 2 == 0) {
    const double below = *std::max_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(mid));
    common = 0.5 * (common + below);
  }
  z2_.assign(n, std::numeric_limits<double>::quiet_NaN());
  scratch_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(innovations_m[i]) || !(variances_m2[i] > 0)) continue;
    const double w = (innovations_m[i] - common) / std::sqrt(variances_m2[i]);
    auto [it, fresh] = tracks_.try_emplace(satellites[i]);
    Track& t = it->second;
    const double dt = time - t.last_time;
    if (fresh || !(dt > 0) || dt > options_.max_gap_s) {
      t.mean = w;
      t.variance = 1.0;
      t.age = 0;
    } else {
      const double a = std::min(1.0, dt / options_.time_constant_s);
      t.mean = (1 - a) * t.mean + a * w;
      t.variance = (1 - a) * (1 - a) * t.variance + a * a;
      t.age += dt;
    }
    t.last_time = time;
    // A single large innovation is the robust kernel's business; the test
    // is on persistence, so a track needs one time constant of history.
    if (t.age + 1e-9 < options_.time_constant_s) continue;
    z2_[i] = t.mean * t.mean / t.variance;
    scratch_.push_back(z2_[i]);
  }
  if (static_cast<int>(scratch_.size()) < options_.min_lines) return factors_;
  // A prediction that is off (the IMU drifting) moves every satellite's
  // average: what all lines share is the prediction's, not the lines'. The
  // median of z² over the epoch, against χ²₁'s median (0.455), says by how
  // much; only what stands out beyond it is the line's own.
  const std::size_t half = scratch_.size() / 2;
  std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(half), scratch_.end());
  const double shared = std::max(1.0, scratch_[half] / 0.4549364);
  for (std::size_t i = 0; i < n; ++i) {
    const double z2 = z2_[i] / shared;
    if (z2 > options_.threshold) {  // false for NaN
      factors_[i] = z2;
      ++inflated_;
    }
  }
  return factors_;
}

}  // namespace fixlag::gnss
