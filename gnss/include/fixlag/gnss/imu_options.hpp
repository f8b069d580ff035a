// Tunables of problem gnss-imu (gnss_imu_problem.hpp), part of ProblemOptions.
// Figures and their reasons: docs/imu.md.
#pragma once

#include <Eigen/Core>

#include "fixlag/common/status.hpp"
#include "fixlag/factors/imu_stream.hpp"
#include "fixlag/gnss/cn0_screen.hpp"
#include "fixlag/gnss/correlated_error_inflation.hpp"
#include "fixlag/gnss/heading_alignment.hpp"
#include "fixlag/gnss/standstill_vote.hpp"

namespace fixlag::gnss {

/// Where gnss-imu takes the initial heading from (ImuProblemOptions::heading_init).
enum class HeadingInit { kVelocity, kTrajectory };

struct ImuProblemOptions {
  /// Noise figures (for samples without variances, the bias random walks
  /// and the turn-on bias priors) and the fault limits of the sample stream;
  /// stream.noise is the consumer preset unless changed (imuNoisePreset()).
  ImuStreamOptions stream;
  /// The antenna in the body frame (x forward, y left, z up), m: the
  /// pseudoranges are taken at p + R·lever_arm, p being the IMU (the body
  /// origin, what the trajectory reports). Zero: the antenna is at the IMU
  /// (the simulator's set-up), and the pseudorange factors do not read the attitude.
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();

  // Zero-velocity detection over the samples of the last zupt_window_s:
  // stationary when the scatter of the specific force and of the angular
  // rate about their means is no more than the noise explains (the
  // ImuWindowStats scatters are about 3 at rest), and the speed estimate of
  // the previous epoch is below zupt_speed_gate_mps (the simulated IMU has no
  // vibration, so a straight drive at constant speed looks like rest to the
  // IMU alone).
  double zupt_window_s = 0.5;
  double zupt_force_scatter = 6.0;
  double zupt_rate_scatter = 6.0;
  double zupt_speed_gate_mps = 1.0;
  // ... and when the mean specific force and rate match those of a body at
  // rest in the previous epoch's attitude and biases (gravity and earth
  // rotation seen in the body frame) within these: a vehicle that starts
  // or stops accelerates, which the scatter alone misses for smooth motion
  // (and the speed gate alone would lock in: a zero-velocity factor keeps
  // the speed estimate at zero).
  double zupt_force_residual = 0.05;   ///< m/s²
  double zupt_rate_residual = 2e-3;    ///< rad/s
  double zupt_velocity_sigma = 0.01;   ///< m/s, zero-velocity factor
  double zupt_rotation_sigma = 2e-4;   ///< rad per epoch, zero-rotation factor while stopped

  // Alignment: tilt from the mean specific force at the start (σ below when
  // the start looks stationary, else the moving one), heading unknown
  // (prior σ = π) until the horizontal speed reaches heading_speed_mps, then
  // the heading of the GNSS velocity with σ = σ_v / speed, at least
  // heading_sigma_floor_rad. Until then, moving epochs are linked by the
  // gnss-cv constant-velocity model instead of the IMU factor.
  double tilt_sigma_stationary_rad = 0.02;
  double tilt_sigma_moving_rad = 0.1;
  double heading_speed_mps = 3.0;
  double heading_sigma_floor_rad = 0.03;
  // How the heading is initialized (docs/imu.md): kVelocity, the rule
  // above; kTrajectory, after a standstill, trajectory matching
  // (heading_alignment.hpp): the IMU dead-reckoned from the standstill's
  // last epoch (v = 0, tilt levelled) against the filtered positions of the
  // same epochs, the newest heading_baseline_m of it, once its two halves
  // agree within heading_consistency_rad (σ the fit's, at least
  // heading_sigma_floor_rad); the velocity rule where no standstill was
  // seen or no fit was consistent within heading_give_up_baselines
  // baselines.
  HeadingInit heading_init = HeadingInit::kVelocity;
  double heading_baseline_m = 30.0;
  double heading_consistency_rad = 0.1;
  double heading_give_up_baselines = 5.0;
  HeadingFitOptions heading_fit;

  /// Pseudorange variances inflated where a satellite's innovations
  /// against the IMU prediction persist longer than white noise does
  /// (multipath): without it the covariance is optimistic (docs/imu.md).
  CorrelatedErrorOptions correlated_errors;

  /// Pseudorange variances raised by how far a line's C/N0 lies below the
  /// direct signal's at its elevation, learned from the data (cn0_screen.hpp):
  /// reflected (NLOS) and multipath lines arrive weaker (docs/imu.md).
  Cn0ScreenOptions cn0_screen;

  /// The first standstill (heading unknown) votes on one position from all
  /// its epochs' pseudoranges (standstill_vote.hpp); an accepted vote is a
  /// position prior, so that the car moves off from the right place.
  StandstillVoteOptions standstill_vote;

  /// Ok, or the first figure out of range.
  Status validate() const;
};

}  // namespace fixlag::gnss
