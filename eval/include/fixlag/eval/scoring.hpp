// Scoring against ground truth: the one definition of a position error that
// every output of the evaluation layer uses (the runner's error statistics,
// trajectory.csv's error columns, the sweep's per-epoch errors).
#pragma once

#include <Eigen/Core>

namespace fixlag::eval {

/// The error of an estimate against a truth point, both ECEF (m), in the
/// local East-North-Up frame at the truth point (the frame does not depend on
/// the estimate, so two estimates of one epoch are scored alike).
struct TruthError {
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();  ///< estimate - truth: east, north, up, m
  double horizontal_m = 0;  ///< |(east, north)|
  double spatial_m = 0;     ///< |(east, north, up)|, the 3D error
};

TruthError truthError(const Eigen::Vector3d& estimate_ecef, const Eigen::Vector3d& truth_ecef);

}  // namespace fixlag::eval
