#include "fixlag/factors/isb_random_walk_factor.hpp"

#include <cmath>

#include "factor_checks.hpp"

namespace fixlag {

namespace {
Result<NoiseModelPtr> isbNoise(const GnssStateLayout& layout, double dt, double q_isb) {
  if (!layout.valid() || !layout.isbInState() || layout.n_isb < 1)
    return detail::invalidFactor("IsbRandomWalkFactor", "the layout has no ISB inside the epoch "
                                                        "state; give a layout with n_isb >= 1 "
                                                        "ISBs in the state");
  if (!detail::positiveFinite(dt) || !detail::positiveFinite(q_isb))
    return detail::invalidFactor("IsbRandomWalkFactor", "dt " + detail::shown(dt) + " s, q_isb " +
                                                            detail::shown(q_isb) +
                                                            "; give both positive and finite");
  return NoiseModel::isotropic(layout.n_isb, std::sqrt(q_isb * dt));
}
}  // namespace

IsbRandomWalkFactor::IsbRandomWalkFactor(Key previous, Key current, const GnssStateLayout& layout,
                                         double dt, double q_isb)
    : Factor({previous, current}, isbNoise(layout, dt, q_isb)), layout_(layout) {
  if (previous == current)
    invalidate("IsbRandomWalkFactor: previous and current key coincide; give two different epochs");
}

bool IsbRandomWalkFactor::evaluate(std::span<const double* const> x,
                                   Eigen::Ref<Eigen::VectorXd> residual,
                                   std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  const int n = layout_.n_isb;
  if (!detail::shapesMatch(x, residual, jacobians, n, {layout_.dim, layout_.dim})) return false;
  if (!detail::allFinite(x[0] + layout_.isb, n) || !detail::allFinite(x[1] + layout_.isb, n))
    return false;
  for (int i = 0; i < n; ++i) residual[i] = x[1][layout_.isb + i] - x[0][layout_.isb + i];
  if (!jacobians.empty()) {
    jacobians[0].setZero();
    jacobians[1].setZero();
    for (int i = 0; i < n; ++i) {
      jacobians[0](i, layout_.isb + i) = -1.0;
      jacobians[1](i, layout_.isb + i) = 1.0;
    }
  }
  return true;
}

}  // namespace fixlag
