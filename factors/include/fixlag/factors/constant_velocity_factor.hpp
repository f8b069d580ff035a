// The gnss-cv motion model between epochs k-1 and k (Δ = t_k - t_{k-1}), as one
// factor with a full covariance over the whole residual
//   r = [p_k - p_{k-1} - Δ v_{k-1};  v_k - v_{k-1};            (white-noise acceleration)
//        b_k - b_{k-1} - Δ d_{k-1};  d_k - d_{k-1};            (clock, clock_noise.hpp)
//        i_k - i_{k-1}]                                        (ISB random walk)
// Residual order: position (3), velocity (3), bias, drift, ISBs (n_isb).
#pragma once

#include <Eigen/Core>

#include "fixlag/core/factor.hpp"
#include "fixlag/factors/clock_noise.hpp"
#include "fixlag/factors/gnss_state.hpp"

namespace fixlag {

struct ConstantVelocityNoise {
  double q_acceleration = 1.0;  ///< q_a, m²/s³ per axis
  ClockNoise clock;             ///< q_b = 0.1 m²/s, q_d = 0.01 m²/s³
  double q_isb = 1e-4;          ///< m²/s
};

class ConstantVelocityFactor final : public Factor {
 public:
  /// Keys are the epoch states k-1 and k, both with `layout` (needs position,
  /// velocity, clock, drift; the ISBs inside the state if layout.n_isb > 0).
  /// dt <= 0 or an unsuitable layout make the factor invalid (status()).
  ConstantVelocityFactor(Key previous, Key current, const GnssStateLayout& layout, double dt,
                         const ConstantVelocityNoise& noise = {});

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  /// Covariance of the residual (8 + n_isb square): per axis
  /// q_a [[Δ³/3, Δ²/2], [Δ²/2, Δ]], the clock block, q_isb Δ on the ISBs.
  static Eigen::MatrixXd covariance(double dt, int n_isb, const ConstantVelocityNoise& noise = {});

  double dt() const { return dt_; }

 private:
  GnssStateLayout layout_;
  double dt_;
};

}  // namespace fixlag
