#include "fixlag/gnss/clock_jump.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace fixlag::gnss {

ClockJumpCheck checkClockJump(std::span<const double> residuals, const ClockJumpOptions& options) {
  ClockJumpCheck check;
  std::vector<double> finite;
  finite.reserve(residuals.size());
  for (double r : residuals)
    if (std::isfinite(r)) finite.push_back(r);
  if (finite.empty()) return check;
  const std::size_t mid = finite.size() / 2;
  std::nth_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(mid), finite.end());
  double median = finite[mid];
  if (finite.size() % 2 == 0) {
    const double lower = *std::max_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(mid));
    median = 0.5 * (median + lower);
  }
  const double k = std::round(median / kClockJumpUnit);
  if (k != 0.0 && std::abs(median - k * kClockJumpUnit) < options.ms_tolerance) {
    check.jump_ms = static_cast<int>(k);
    check.remaining_m = median - k * kClockJumpUnit;
  } else {
    check.remaining_m = median;
  }
  check.discontinuity = std::abs(check.remaining_m) > options.discontinuity;
  return check;
}

}  // namespace fixlag::gnss
