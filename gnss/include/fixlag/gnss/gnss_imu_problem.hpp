// Problem gnss-imu of bench/PROBLEM.md: pseudoranges tightly coupled with a
// preintegrated IMU.
//
// Variables per epoch k: the state x_k = [p(3), v(3), b_a(3), b_g(3), b, d]
// (imu_state of gnss_state.hpp: ECEF m, m/s, accelerometer bias m/s²,
// gyroscope bias rad/s, clock m, drift m/s), added first so that it is the
// update's newest variable (its marginal covariance comes with every
// update); the attitude R_k (SO3, body to ECEF); and, as in gnss-cv, one 1-D
// ISB variable per non-reference constellation chained by the random walk
// 1e-4 Δ m² (carried through epochs without that constellation).
//
// Factors between k-1 and k: one ImuFactor from every sample in between
// (ImuSampleStream: the piecewise-linear signal through the samples, split
// exactly at the epochs), the clock factor of gnss-cv, the bias random walks
// of the IMU grade; per pseudorange the factor of gnss_problem_base (kernel
// or switch variable, robustness policies). The lever arm is zero: the data
// format carries none, and the simulator's antenna is at the IMU.
//
// Start and alignment (docs/imu.md): epoch 0 gets priors from the robust
// single-epoch fix (σ_p 100 m, σ_b 1000 m), v = 0 (σ 10 m/s), biases 0 (σ of
// the grade's turn-on bias), and the attitude levelled from the mean
// specific force of the samples up to it with the heading unknown (σ = π
// about body z). While the heading is unknown, a moving epoch is linked by
// the gnss-cv constant-velocity factor instead of the IMU factor (a wrong
// heading would turn the integrated motion away from the pseudoranges); the
// first epoch whose previous horizontal speed reaches heading_speed_mps gets
// an attitude prior with the heading of that velocity, and from then on
// every step is an ImuFactor. Stationary epochs (zero-velocity detection,
// ImuProblemOptions) get a zero-velocity and a zero-rotation factor.
//
// An epoch without pseudoranges (a GNSS gap; the runner makes them at the
// GNSS rate) is built the same way from the IMU alone. IMU faults never
// fail an epoch: refused samples are counted in EpochPlan::imu_events, and
// an interval without any sample falls back to the constant-velocity link.
#pragma once

#include <memory>
#include <optional>

#include "fixlag/gnss/problem.hpp"

namespace fixlag::gnss {

/// Fails (invalid argument) for options ProblemOptions::validate() refuses.
Result<std::unique_ptr<Problem>> makeGnssImuProblem(const ProblemOptions& options);

/// Roll, pitch, yaw (rad) of a body-to-ECEF attitude at ECEF position `p`:
/// ZYX Euler angles of the body (x forward, y left, z up) in the local
/// East-North-Up frame, yaw from East towards North, pitch positive nose
/// down, roll positive right side down (the rotations about body y and x).
Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& body_to_ecef, const Eigen::Vector3d& p);

/// Zero-velocity detection on a window of IMU samples (ImuProblemOptions):
/// the scatter test alone, or with `rest` also the test of the means
/// against the specific force and rate of a body at rest.
struct RestSignal {
  Eigen::Vector3d specific_force;  ///< body frame, incl. the accelerometer bias
  Eigen::Vector3d angular_rate;    ///< body frame, incl. the gyroscope bias
  /// Uncertainty of the two (1σ, norm): each threshold is widened by 3σ.
  double force_sigma = 0, rate_sigma = 0;
};
/// What an IMU at rest at ECEF p with attitude R (body to ECEF) and biases measures.
RestSignal restSignal(const Eigen::Matrix3d& R, const Eigen::Vector3d& p, const Eigen::Vector3d& accel_bias,
                      const Eigen::Vector3d& gyro_bias);
bool imuSaysStationary(const ImuWindowStats& stats, const ImuProblemOptions& options,
                       const std::optional<RestSignal>& rest = std::nullopt);

}  // namespace fixlag::gnss
