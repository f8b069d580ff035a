// Problem gnss-cv of bench/PROBLEM.md: per epoch a state x_k = [p(3), v(3), b, d]
// (ECEF m, m/s, clock m, drift m/s) linked by the constant-velocity factor,
// one factor per pseudorange.
//
// ISBs: one 1-D variable per epoch and non-reference constellation, i_k^c,
// chained by the random walk i_k − i_{k−1} (variance 1e-4 Δ). Separate
// variables instead of slots inside x_k because a constellation may appear
// late: its chain simply starts at the epoch where it first appears, with a
// prior N(median of its residuals against the predicted state, 1000²); the
// state dimension never changes. The motion covariance is block diagonal in
// (p, v), (b, d) and the ISBs, so this is the same model as ISBs inside x_k.
// Epoch 0: priors from the robust single-epoch fix (σ_p 100 m, σ_b 1000 m,
// σ_ISB 1000 m), v = 0 (σ 10 m/s), d = 0 (σ 100 m/s).
#pragma once

#include <optional>
#include <vector>

#include "fixlag/gnss/problem.hpp"

namespace fixlag::gnss {

/// Fails (invalid argument) for options ProblemOptions::validate() refuses.
Result<std::unique_ptr<Problem>> makeGnssCvProblem(const ProblemOptions& options);

}  // namespace fixlag::gnss
