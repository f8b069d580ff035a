// One pseudorange: residual pred - ρ with pred from pseudorange_model.hpp,
// variance σ² from the measurement, optional robust kernel.
//
// Two key arrangements:
//  - one key (the epoch state): the reference constellation, or gnss-cv where
//    the ISBs sit inside the epoch state (layout.isb >= 0);
//  - two keys (epoch state, static ISB variable): gnss-odo, for a
//    non-reference constellation;
//  - with a lever arm (gnss-imu): the antenna is at p + R l, R the attitude
//    (an SO3 variable, body to ECEF, the last key) and l the antenna's
//    position in the body frame; keys (state[, ISB variable], attitude).
#pragma once

#include <Eigen/Core>

#include "fixlag/core/factor.hpp"
#include "fixlag/factors/gnss_state.hpp"

namespace fixlag {

class PseudorangeFactor final : public Factor {
 public:
  /// The ISB (if isb_index >= 0) is component layout.isb + isb_index of the
  /// epoch state; isb_index = -1 for the reference constellation. An
  /// invalid layout/index or variance <= 0 make the factor invalid (status()).
  PseudorangeFactor(Key state, const GnssStateLayout& layout, const Eigen::Vector3d& satellite,
                    double pseudorange, double variance, int isb_index = -1,
                    RobustKernelPtr kernel = nullptr);

  /// The ISB is component `isb_index` of the separate vector variable `isb_key`.
  PseudorangeFactor(Key state, Key isb_key, const GnssStateLayout& layout,
                    const Eigen::Vector3d& satellite, double pseudorange, double variance,
                    int isb_index, RobustKernelPtr kernel = nullptr);

  /// With a lever arm (body frame, m): `isb_key` 0 when the ISB is in the
  /// state (or there is none), else the ISB is component `isb_index` of it.
  PseudorangeFactor(Key state, Key isb_key, Key attitude, const Eigen::Vector3d& lever_arm,
                    const GnssStateLayout& layout, const Eigen::Vector3d& satellite, double pseudorange,
                    double variance, int isb_index, RobustKernelPtr kernel = nullptr);

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  const Eigen::Vector3d& satellite() const { return satellite_; }
  double pseudorange() const { return pseudorange_; }
  /// -1 for the reference constellation.
  int isbIndex() const { return isb_index_; }
  bool hasIsbKey() const { return separate_isb_; }
  bool hasAttitude() const { return has_attitude_; }
  const Eigen::Vector3d& leverArm() const { return lever_arm_; }
  const GnssStateLayout& layout() const { return layout_; }

 private:
  GnssStateLayout layout_;
  Eigen::Vector3d satellite_;
  double pseudorange_;
  int isb_index_;
  bool separate_isb_ = false;
  bool has_attitude_ = false;
  Eigen::Vector3d lever_arm_ = Eigen::Vector3d::Zero();
};

}  // namespace fixlag
