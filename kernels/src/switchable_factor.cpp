#include "fixlag/kernels/switchable_factor.hpp"

#include <algorithm>
#include <string>

namespace fixlag {
namespace {

// The inner keys and the switch key (only the switch key without an inner
// factor: the constructor then marks the factor invalid).
std::vector<Key> appendKey(const FactorPtr& inner, Key switch_key) {
  std::vector<Key> keys = inner ? inner->keys() : std::vector<Key>{};
  keys.push_back(switch_key);
  return keys;
}

// Argument evaluation order is unspecified, so this checks for null itself.
Result<NoiseModelPtr> unitNoise(const FactorPtr& inner) {
  if (!inner)
    return Status::invalidArgument("SwitchableFactor: the inner factor is null; give the factor "
                                   "to switch");
  return NoiseModel::isotropic(inner->residualDim(), 1.0);
}

Result<NoiseModelPtr> switchPriorNoise(const SwitchParameters& parameters) {
  Result<NoiseModelPtr> m = NoiseModel::isotropic(1, parameters.sigma);
  if (!m) return m.status().withContext("SwitchPriorFactor: the switch prior's sigma");
  return m;
}

}  // namespace

double switchScale(double s) { return std::clamp(s, 0.0, 1.0); }
double switchScaleDerivative(double s) { return (s >= 0.0 && s <= 1.0) ? 1.0 : 0.0; }

SwitchableFactor::SwitchableFactor(FactorPtr inner, Key switch_key)
    : Factor(appendKey(inner, switch_key), unitNoise(inner)),
      inner_(std::move(inner)) {
  if (!inner_) return;  // invalid already (unitNoise)
  if (!inner_->status().ok()) {
    invalidate("SwitchableFactor: the inner factor is invalid (" + inner_->status().message() +
               "); give a valid inner factor");
    return;
  }
  if (inner_->kernel())
    invalidate("SwitchableFactor: the inner factor has the robust kernel '" +
               inner_->kernel()->name() + "'; build it without one, the switch is its robustness");
  const std::vector<Key>& inner_keys = inner_->keys();
  if (std::find(inner_keys.begin(), inner_keys.end(), switch_key) != inner_keys.end())
    invalidate("SwitchableFactor: the switch key " + keyToString(switch_key) +
               " is one of the inner factor's keys; give the switch its own key");
}

bool SwitchableFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                                std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok()) return false;
  const std::size_t n = inner_->keys().size();
  if (x.size() != n + 1) return false;
  const std::span<Eigen::MatrixXd> inner_jacobians =
      jacobians.empty() ? std::span<Eigen::MatrixXd>{} : jacobians.first(n);
  if (!inner_->whitened(x.first(n), residual, inner_jacobians)) return false;
  const double s = x[n][0];
  const double psi = switchScale(s);
  if (!jacobians.empty()) {
    jacobians[n].col(0) = switchScaleDerivative(s) * residual;
    for (auto& J : inner_jacobians) J *= psi;
  }
  residual *= psi;
  return true;
}

SwitchPriorFactor::SwitchPriorFactor(Key switch_key, const SwitchParameters& parameters)
    : Factor({switch_key}, switchPriorNoise(parameters)), gamma_(parameters.gamma) {}

bool SwitchPriorFactor::evaluate(std::span<const double* const> x, Eigen::Ref<Eigen::VectorXd> residual,
                                 std::span<Eigen::MatrixXd> jacobians) const {
  if (!status().ok() || x.size() != 1) return false;
  residual[0] = x[0][0] - gamma_;
  if (!jacobians.empty()) jacobians[0](0, 0) = 1.0;
  return true;
}

void addSwitchableFactor(UpdateRequest& request, FactorPtr inner, Key switch_key, double time,
                         const SwitchParameters& parameters) {
  request.addVector(switch_key, Eigen::VectorXd::Constant(1, parameters.gamma), time);
  request.addFactor(std::make_shared<SwitchableFactor>(std::move(inner), switch_key));
  request.addFactor(std::make_shared<SwitchPriorFactor>(switch_key, parameters));
}

}  // namespace fixlag
