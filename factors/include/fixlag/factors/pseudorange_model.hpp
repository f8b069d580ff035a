// The pseudorange measurement model of bench/PROBLEM.md as plain functions,
// shared by PseudorangeFactor and the single-epoch fix:
//   pred = |s - p| + (ω_E / c)(s_x p_y - s_y p_x) + b + isb
// with s the satellite at transmission and p the receiver, both ECEF.
#pragma once

#include <Eigen/Core>

namespace fixlag {

/// Geometric range plus the Sagnac (earth rotation during propagation) term,
/// |s - p| + (ω_E / c)(s_x p_y - s_y p_x). When `d_dp` is given it receives
/// the gradient with respect to p. NaN when s and p coincide.
double sagnacRange(const Eigen::Vector3d& satellite, const Eigen::Vector3d& receiver,
                   Eigen::Vector3d* d_dp = nullptr);

/// Predicted pseudorange: sagnacRange + receiver clock + inter-system bias
/// (0 for the reference constellation). All in metres.
double predictPseudorange(const Eigen::Vector3d& satellite, const Eigen::Vector3d& receiver,
                          double clock, double isb = 0.0);

}  // namespace fixlag
