// One pseudorange: residual pred - ρ with pred from pseudorange_model.hpp,
// variance σ² from the measurement, optional robust kernel.
//
// Two key arrangements:
//  - one key (the epoch state): the reference constellation, or gnss-cv where
//    the ISBs sit inside the epoch state (layout.isb >= 0);
//  - two keys (epoch state, static ISB variable): gnss-odo, for a
//    non-reference constellation.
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

  bool evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                std::span<Eigen::MatrixXd> jacobians) const override;

  const Eigen::Vector3d& satellite() const { return satellite_; }
  double pseudorange() const { return pseudorange_; }
  /// -1 for the reference constellation.
  int isbIndex() const { return isb_index_; }
  bool hasIsbKey() const { return keys().size() == 2; }
  const GnssStateLayout& layout() const { return layout_; }

 private:
  GnssStateLayout layout_;
  Eigen::Vector3d satellite_;
  double pseudorange_;
  int isb_index_;
};

}  // namespace fixlag
