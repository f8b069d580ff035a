// Receiver clock jumps. Receivers steer their clock in whole milliseconds, so
// between two epochs every pseudorange can jump by k·c·1 ms ≈ k·299792.458 m.
// The detector compares an epoch's pseudoranges with the prediction of the
// motion model: when the median residual is within a tolerance of a non-zero
// multiple of c·1 ms, that multiple is a clock jump. It is removed from the
// pseudoranges (a running correction) instead of being absorbed by the clock
// state, so the smoother sees a continuous clock and the estimate is exactly
// what it would be without the jump. A large median that is no ms multiple is
// reported as a discontinuity: the problem then weakens that clock step.
#pragma once

#include <span>

namespace fixlag::gnss {

/// c·1 ms in metres.
inline constexpr double kClockJumpUnit = 299792.458;

struct ClockJumpOptions {
  /// |median − k·c·1 ms| below this (m) makes it a jump of k ms.
  double ms_tolerance = 0.05 * kClockJumpUnit;
  /// After removing the jump, a median beyond this (m) is a discontinuity.
  double discontinuity = 1000.0;
};

struct ClockJumpCheck {
  int jump_ms = 0;            ///< whole-ms jump found (0: none)
  double remaining_m = 0;     ///< median residual after removing the jump
  bool discontinuity = false; ///< |remaining_m| > options.discontinuity
};

/// `residuals`: ρ − predicted pseudorange of each usable measurement (m).
/// Empty input: no jump.
ClockJumpCheck checkClockJump(std::span<const double> residuals, const ClockJumpOptions& options = {});

}  // namespace fixlag::gnss
