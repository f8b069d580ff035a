// In-motion heading alignment by trajectory matching. After a standstill
// the tilt is known (levelling) and the velocity is zero, so the IMU alone,
// integrated from the standstill with any guessed heading, draws the shape
// of the first metres of the drive exactly up to one rotation about the
// vertical (and a few decimetres of bias drift). The GNSS positions of the
// same epochs draw it with their own errors. The heading correction is the
// rotation that best lays the dead-reckoned track onto the GNSS one: a 2-D
// Procrustes fit with a free offset, re-weighted so that a few epochs far
// off (NLOS) do not turn it. It uses every epoch of the baseline, not one
// epoch's velocity: in a street canyon the constant-velocity model's
// velocity at 3 m/s was 40-55° off in heading (docs/imu.md).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fixlag/common/status.hpp"

namespace fixlag::gnss {

struct HeadingFitOptions {
  /// Huber constant of the re-weighting, in robust σ (1.4826 × median |r|).
  double huber_k = 1.5;
  int iterations = 5;  ///< re-weighting passes after the least-squares one
  /// Epochs per independent error: GNSS position errors persist (multipath
  /// episodes, NLOS), so n epochs count as n / this for the angle's σ.
  double correlated_epochs = 10.0;
  /// Smallest spread (m, RMS of the dead-reckoned points about their
  /// weighted mean) a fit is made with: below it the angle is undetermined.
  double min_spread_m = 2.0;

  /// Ok, or what to change.
  Status validate() const;
};

struct HeadingFit {
  bool ok = false;
  /// Rotation (rad, counter-clockwise seen from above, i.e. about the local
  /// up axis) that turns the dead-reckoned track onto the GNSS one.
  double angle = 0;
  double sigma = 0;                           ///< rad, from the residuals' robust scatter
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();  ///< m, gnss ≈ R(angle)·dead_reckoned + offset
  double residual_sigma_m = 0;                ///< robust σ of the residuals, m
};

/// Fits gnss_k ≈ R(angle) dead_reckoned_k + offset over pairs of horizontal
/// points (east, north; any common origin). Not ok with fewer than 3 pairs,
/// unequal lengths, a non-finite point or a spread below min_spread_m.
HeadingFit fitHeading(const std::vector<Eigen::Vector2d>& dead_reckoned, const std::vector<Eigen::Vector2d>& gnss,
                      const HeadingFitOptions& options = {});

/// The fit over the newest stretch of a track that is consistent with
/// itself: the pairs from the oldest one whose dead-reckoned point lies
/// within `baseline_m` of the newest, fitted whole and in two halves (by
/// index); ok only when both halves fit and their angles differ by at most
/// `consistency_rad`. A track whose start is biased (a standstill settled
/// metres off that the motion then pulls out of) bends its GNSS side
/// there, so that its halves disagree until the stretch has moved past it.
HeadingFit fitConsistentHeading(const std::vector<Eigen::Vector2d>& dead_reckoned,
                                const std::vector<Eigen::Vector2d>& gnss, double baseline_m, double consistency_rad,
                                const HeadingFitOptions& options = {});

}  // namespace fixlag::gnss
