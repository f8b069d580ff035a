// The residual zenith wet delay as a state (the paper's T_z,d): what the a
// priori troposphere (Saastamoinen with a standard atmosphere, atmosphere.hpp)
// leaves of the wet delay, one scalar per epoch, a random walk between
// epochs, entering every pseudorange as m_w(el) T with Chao's wet mapping
// function. An option of the problems (ProblemOptions::wet_delay).
#pragma once

#include <memory>

#include "fixlag/common/status.hpp"
#include "fixlag/core/factor.hpp"

namespace fixlag::gnss {

/// Chao's wet mapping function, 1 / (sin e + 0.00035 / (tan e + 0.017)), e
/// the elevation (rad), clamped to at least `min_elevation` (rad) so that a
/// range without a known elevation (0) gets a finite factor.
double wetMapping(double elevation, double min_elevation = 0.05);

struct ZenithWetDelayOptions {
  bool enabled = false;
  double initial_sigma_m = 0.3;          ///< prior of the first epoch's residual ZWD (mean 0), m
  double random_walk_m2_per_s = 1e-8;    ///< its random walk, m²/s (1e-8: 6 mm/√h)
  double min_elevation_deg = 3;          ///< the mapping's elevation clamp

  /// Says which value is out of range.
  Status validate() const;
};

/// A pseudorange factor with the wet delay: residual = inner residual +
/// mapping · T, T component 0 of the 1-D variable `wet_delay` (the last
/// key). `inner` is a Gaussian factor of one residual (no kernel; the
/// wrapper carries `kernel`) whose keys do not include `wet_delay`;
/// otherwise the factor is invalid (status()).
class WetDelayPseudorangeFactor final : public Factor {
 public:
  WetDelayPseudorangeFactor(FactorPtr inner, Key wet_delay, double mapping, RobustKernelPtr kernel = nullptr);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  const FactorPtr& inner() const { return inner_; }
  double mapping() const { return mapping_; }

 private:
  FactorPtr inner_;
  double mapping_;
};

}  // namespace fixlag::gnss
