#include "fixlag/factors/pseudorange_factor.hpp"

#include <cmath>
#include <string>

#include "factor_checks.hpp"
#include "fixlag/factors/pseudorange_model.hpp"

namespace fixlag {

namespace {
Result<NoiseModelPtr> pseudorangeNoise(double variance) {
  if (!detail::positiveFinite(variance))
    return detail::invalidFactor("PseudorangeFactor", "variance " + detail::shown(variance) +
                                                          " m^2; give a positive, finite variance");
  return NoiseModel::isotropic(1, std::sqrt(variance));
}

// Why the layout or measurement cannot be used, or empty.
std::string commonProblem(const GnssStateLayout& layout, const Eigen::Vector3d& satellite, double rho) {
  if (!layout.valid())
    return "PseudorangeFactor: the state layout is invalid; give a layout with position and clock";
  if (!satellite.allFinite() || !std::isfinite(rho))
    return "PseudorangeFactor: the satellite position or the pseudorange is not finite; give "
           "finite numbers";
  return {};
}
}  // namespace

PseudorangeFactor::PseudorangeFactor(Key state, const GnssStateLayout& layout,
                                     const Eigen::Vector3d& satellite, double pseudorange,
                                     double variance, int isb_index, RobustKernelPtr kernel)
    : Factor({state}, pseudorangeNoise(variance), std::move(kernel)),
      layout_(layout),
      satellite_(satellite),
      pseudorange_(pseudorange),
      isb_index_(isb_index) {
  if (std::string why = commonProblem(layout, satellite, pseudorange); !why.empty()) invalidate(why);
  if (isb_index < -1 || (isb_index >= 0 && (!layout.isbInState() || isb_index >= layout.n_isb)))
    invalidate("PseudorangeFactor: ISB index " + std::to_string(isb_index) +
               " is not inside the epoch state; give -1 (no ISB) or an index below the layout's "
               "n_isb with the ISBs in the state");
}

PseudorangeFactor::PseudorangeFactor(Key state, Key isb_key, const GnssStateLayout& layout,
                                     const Eigen::Vector3d& satellite, double pseudorange,
                                     double variance, int isb_index, RobustKernelPtr kernel)
    : Factor({state, isb_key}, pseudorangeNoise(variance), std::move(kernel)),
      layout_(layout),
      satellite_(satellite),
      pseudorange_(pseudorange),
      isb_index_(isb_index) {
  if (std::string why = commonProblem(layout, satellite, pseudorange); !why.empty()) invalidate(why);
  if (isb_index < 0 || isb_index >= layout.n_isb)
    invalidate("PseudorangeFactor: ISB index " + std::to_string(isb_index) +
               " is outside the ISB variable; give an index in [0, n_isb)");
  if (state == isb_key)
    invalidate("PseudorangeFactor: the state and ISB keys coincide; give the ISB variable its own key");
}

bool PseudorangeFactor::evaluate(std::span<const double* const> x,
                                 Eigen::Ref<Eigen::VectorXd> residual,
                                 std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  const bool separate = hasIsbKey();
  const bool ok = separate ? detail::shapesMatch(x, residual, jacobians, 1, {layout_.dim, layout_.n_isb})
                           : detail::shapesMatch(x, residual, jacobians, 1, {layout_.dim});
  if (!ok) return false;
  const double* s = x[0];
  const Eigen::Vector3d p(s[layout_.position], s[layout_.position + 1], s[layout_.position + 2]);
  const double clock = s[layout_.clock];
  double isb = 0;
  if (separate)
    isb = x[1][isb_index_];
  else if (isb_index_ >= 0)
    isb = s[layout_.isb + isb_index_];
  if (!p.allFinite() || !std::isfinite(clock) || !std::isfinite(isb)) return false;

  Eigen::Vector3d grad;
  const double range = sagnacRange(satellite_, p, jacobians.empty() ? nullptr : &grad);
  if (!std::isfinite(range)) return false;
  residual[0] = range + clock + isb - pseudorange_;

  if (!jacobians.empty()) {
    Eigen::MatrixXd& J = jacobians[0];
    J.setZero();
    J.block<1, 3>(0, layout_.position) = grad.transpose();
    J(0, layout_.clock) = 1.0;
    if (separate) {
      jacobians[1].setZero();
      jacobians[1](0, isb_index_) = 1.0;
    } else if (isb_index_ >= 0) {
      J(0, layout_.isb + isb_index_) = 1.0;
    }
  }
  return true;
}

}  // namespace fixlag
