#include "fixlag/factors/pseudorange_factor.hpp"

#include <cmath>
#include <string>

#include "factor_checks.hpp"
#include "fixlag/core/manifold.hpp"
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

std::vector<Key> keysWithAttitude(Key state, Key isb_key, Key attitude) {
  if (isb_key != 0) return {state, isb_key, attitude};
  return {state, attitude};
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
  separate_isb_ = true;
}

PseudorangeFactor::PseudorangeFactor(Key state, Key isb_key, Key attitude, const Eigen::Vector3d& lever_arm,
                                     const GnssStateLayout& layout, const Eigen::Vector3d& satellite,
                                     double pseudorange, double variance, int isb_index, RobustKernelPtr kernel)
    : Factor(keysWithAttitude(state, isb_key, attitude), pseudorangeNoise(variance), std::move(kernel)),
      layout_(layout),
      satellite_(satellite),
      pseudorange_(pseudorange),
      isb_index_(isb_index),
      separate_isb_(isb_key != 0),
      has_attitude_(true),
      lever_arm_(lever_arm) {
  if (std::string why = commonProblem(layout, satellite, pseudorange); !why.empty()) invalidate(why);
  if (separate_isb_ && (isb_index < 0 || isb_index >= layout.n_isb))
    invalidate("PseudorangeFactor: ISB index " + std::to_string(isb_index) +
               " is outside the ISB variable; give an index in [0, n_isb)");
  if (!separate_isb_ && (isb_index < -1 || (isb_index >= 0 && (!layout.isbInState() || isb_index >= layout.n_isb))))
    invalidate("PseudorangeFactor: ISB index " + std::to_string(isb_index) +
               " is not inside the epoch state; give -1 (no ISB) or an index below the layout's n_isb");
  if (!lever_arm.allFinite())
    invalidate("PseudorangeFactor: the lever arm is not finite; give the antenna's body-frame offset in metres");
  if (attitude == state || (separate_isb_ && (attitude == isb_key || state == isb_key)))
    invalidate("PseudorangeFactor: the state, ISB and attitude keys must differ; give each variable its own key");
}

bool PseudorangeFactor::evaluate(std::span<const double* const> x,
                                 Eigen::Ref<Eigen::VectorXd> residual,
                                 std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  const bool separate = hasIsbKey();
  bool ok = false;
  if (has_attitude_)
    ok = separate ? detail::shapesMatch(x, residual, jacobians, 1, {layout_.dim, layout_.n_isb, 3})
                  : detail::shapesMatch(x, residual, jacobians, 1, {layout_.dim, 3});
  else
    ok = separate ? detail::shapesMatch(x, residual, jacobians, 1, {layout_.dim, layout_.n_isb})
                  : detail::shapesMatch(x, residual, jacobians, 1, {layout_.dim});
  if (!ok) return false;
  const double* s = x[0];
  Eigen::Vector3d p(s[layout_.position], s[layout_.position + 1], s[layout_.position + 2]);
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (has_attitude_) {
    const double* q = x[x.size() - 1];
    if (!manifold::isValid(VariableType::so3(), q)) return false;
    R = manifold::quaternionToMatrix(q);
    p += R * lever_arm_;  // the antenna
  }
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
    // d(R Exp(δ) l)/dδ = -R [l]×
    if (has_attitude_) jacobians[jacobians.size() - 1] = -grad.transpose() * R * manifold::hat(lever_arm_);
  }
  return true;
}

}  // namespace fixlag
