// Problem gnss-odo of bench/PROBLEM.md (the smartLoc set-up): per epoch a
// state x_k = [p(3) ECEF m, ψ heading rad, b clock m, d drift m/s], linked by
// the odometry factor (body velocity), the yaw-rate factor and the clock
// factor; one static 1-D ISB variable per non-reference constellation, added
// with a prior N(0, 10²) when the constellation first appears.
//
// Choices PROBLEM.md leaves open:
//  - ψ_0 = 0 with σ = π: at epoch 0 nothing causal tells the heading (the
//    odometry gives speed and turn rate only); the GNSS positions of the
//    following epochs determine it through the odometry factor.
//  - R (ECEF→ENU) at the epoch-0 robust fix.
//  - Odometry between epochs: the records with time in (t_prev, t_k] averaged
//    (velocities, turn rates and variances). When there are none, the last
//    record is held; before any record, a weak stand-in (0 ± 30 m/s, 0 ± 3 rad/s)
//    keeps the window determined.
//  - Initial guess: p + Δ Rᵀ R_z(ψ) v_meas, ψ + Δ ω_z, b + Δ d, d.
#pragma once

#include "fixlag/gnss/problem.hpp"

namespace fixlag::gnss {

/// Fails (invalid argument) for options ProblemOptions::validate() refuses.
Result<std::unique_ptr<Problem>> makeGnssOdoProblem(const ProblemOptions& options);

}  // namespace fixlag::gnss
