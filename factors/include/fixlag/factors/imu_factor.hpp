// Preintegrated IMU factor between epochs i and j for the gnss-imu problem,
// with gravitation and earth rotation modelled in ECEF.
//
// Written in the inertial frame that coincides with ECEF at t_i: with
// E = Exp(ω_ie Δt) (earth rotation over the interval) and Ω = [ω_ie]×,
//   p_I(t_j) = E p_j,   v_I = E (v + Ω p)   (inertial position and velocity),
// so that the exact kinematics give, with ΔR, Δv, Δp bias-corrected,
//   r_φ = Log(ΔRᵀ R_iᵀ E R_j)
//   r_v = R_iᵀ (E (v_j + Ω p_j) - (v_i + Ω p_i) - G_v) - Δv
//   r_p = R_iᵀ (E p_j - p_i - (v_i + Ω p_i) Δt - G_p) - Δp
// where G_v = (Δt I + Δt²/2 Ω) g and G_p = (Δt²/2 I + Δt³/6 Ω) g integrate the
// gravitation g (gravitation.hpp) as it turns with the earth, to first order
// in ω_ie Δt. g is evaluated once, at a reference position given at
// construction (its gradient is ~3e-6 s⁻² per metre, so a predicted position
// is plenty). Biases are taken at epoch i; their random walk is a separate
// factor (RandomWalkFactor). Residual order [r_φ, r_v, r_p], covariance that
// of the preintegration.
//
// Keys: attitude_i (SO3, body to ECEF), state_i (vector, layout with
// position, velocity, accel_bias, gyro_bias), attitude_j, state_j.
//
// Re-integration (optional, ImuReintegration): when the bias of state_i is
// further than a threshold from the preintegration's, the first-order
// correction is replaced by integrating the kept samples again
// (ImuPreintegration::keepSteps) at that bias snapped to a grid of half the
// threshold; the residual stays a function of the state alone (the same
// state always gives the same numbers), the last re-integration is cached.
// The noise model stays the original preintegration's.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "fixlag/core/factor.hpp"
#include "fixlag/factors/gnss_state.hpp"
#include "fixlag/factors/imu_preintegration.hpp"

namespace fixlag {

struct ImuReintegration {
  double accel_bias = 0.05;  ///< m/s², |b_a − b̄_a| beyond which the samples are integrated again
  double gyro_bias = 2e-3;   ///< rad/s
};

class ImuFactor final : public Factor {
 public:
  /// An unsuitable layout, an empty preintegration or a covariance that is
  /// not positive definite make the factor invalid (status()).
  ImuFactor(Key attitude_i, Key state_i, Key attitude_j, Key state_j, const GnssStateLayout& layout,
            const ImuPreintegration& preintegration, const Eigen::Vector3d& gravity_reference,
            std::optional<ImuReintegration> reintegration = std::nullopt);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  const ImuPreintegration& preintegration() const { return pim_; }
  /// Re-integrations done so far (evaluations that missed the cache).
  long reintegrations() const { return reintegrations_; }

 private:
  /// The preintegration the residual at these biases uses.
  const ImuPreintegration& preintegrationAt(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const;
  GnssStateLayout layout_;
  ImuPreintegration pim_;
  Eigen::Vector3d gravitation_;
  std::optional<ImuReintegration> reintegration_;
  mutable std::optional<ImuPreintegration> cached_;  ///< the last re-integration
  mutable long reintegrations_ = 0;
};

/// A navigation state (attitude body to ECEF, ECEF position and velocity).
struct ImuNavState {
  Eigen::Matrix3d attitude = Eigen::Matrix3d::Identity();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
};

/// The state at j for which ImuFactor's residual is zero, given the state and
/// biases at i: the strapdown prediction with the same gravitation and earth
/// rotation model (gravitation at `gravity_reference`). The initial guess of
/// gnss-imu's next epoch.
ImuNavState predictWithImu(const ImuPreintegration& pim, const ImuNavState& at_i, const Eigen::Vector3d& accel_bias,
                           const Eigen::Vector3d& gyro_bias, const Eigen::Vector3d& gravity_reference);

}  // namespace fixlag
