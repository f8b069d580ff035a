#include "fixlag/gnss/robust_pseudorange.hpp"

#include <cmath>
#include <exception>
#include <string>

#include "fixlag/gnss/backsubstitution.hpp"
#include "fixlag/gnss/relinearization.hpp"
#include "fixlag/gnss/zenith_wet_delay.hpp"
#include "fixlag/kernels/switchable_factor.hpp"
#include "option_checks.hpp"

namespace fixlag::gnss {
namespace {

using detail::number;

// Everything the PseudorangeFactor constructors refuse, checked before one is
// built, so that nothing is constructed (and nothing thrown) on bad input.
Status checkTarget(const PseudorangeTarget& t, const Eigen::Vector3d& satellite, double pseudorange,
                   double variance) {
  if (!(variance > 0) || !std::isfinite(variance))
    return Status::invalidArgument("pseudorange variance must be positive and finite (m^2); got " +
                                   number(variance));
  if (!satellite.allFinite()) return Status::invalidArgument("satellite position must be finite (ECEF m)");
  if (!std::isfinite(pseudorange))
    return Status::invalidArgument("pseudorange must be finite (m); got " + number(pseudorange));
  if (!t.layout.valid())
    return Status::invalidArgument(
        "state layout is invalid: position (3) and clock must lie inside the state dimension " +
        std::to_string(t.layout.dim));
  if (t.attitude_key != 0 && (t.attitude_key == t.state || t.attitude_key == t.isb_key))
    return Status::invalidArgument("attitude_key " + keyToString(t.attitude_key) +
                                   " is the state's or the ISB's key; give the attitude variable its own key");
  if (!t.lever_arm.allFinite()) return Status::invalidArgument("lever arm must be finite (body frame m)");
  if (t.wet_delay_key != 0 && (t.wet_delay_key == t.state || t.wet_delay_key == t.isb_key ||
                               t.wet_delay_key == t.attitude_key))
    return Status::invalidArgument("wet_delay_key " + keyToString(t.wet_delay_key) +
                                   " is the state's, the ISB's or the attitude's key; give the wet delay its own key");
  if (t.wet_delay_key != 0 && !(t.wet_mapping > 0 && std::isfinite(t.wet_mapping)))
    return Status::invalidArgument("wet_mapping must be positive and finite; got " + number(t.wet_mapping));
  if (t.isb_key != 0) {
    if (t.isb_index < 0 || t.isb_index >= t.layout.n_isb)
      return Status::invalidArgument("isb_index " + std::to_string(t.isb_index) +
                                     " is outside the ISB variable; it must be in [0, layout.n_isb = " +
                                     std::to_string(t.layout.n_isb) + ")");
    if (t.isb_key == t.state)
      return Status::invalidArgument("isb_key equals the state key " + keyToString(t.state) +
                                     "; give the static ISB variable its own key");
  } else if (t.isb_index < -1 ||
             (t.isb_index >= 0 && (!t.layout.isbInState() || t.isb_index >= t.layout.n_isb))) {
    return Status::invalidArgument(
        "isb_index " + std::to_string(t.isb_index) +
        " is not an ISB inside the epoch state; use -1 for the reference constellation, an index below "
        "layout.n_isb with layout.isb >= 0, or set isb_key to the static ISB variable");
  }
  return Status::success();
}

Result<FactorPtr> makeFactor(const PseudorangeTarget& t, const Eigen::Vector3d& satellite, double pseudorange,
                             double variance, RobustKernelPtr kernel) {
  try {
    const bool wet = t.wet_delay_key != 0;
    RobustKernelPtr range_kernel = wet ? nullptr : kernel;
    std::shared_ptr<const PseudorangeFactor> f =
        t.attitude_key != 0
            ? std::make_shared<PseudorangeFactor>(t.state, t.isb_key, t.attitude_key, t.lever_arm, t.layout, satellite,
                                                  pseudorange, variance, t.isb_index, range_kernel)
        : t.isb_key != 0 ? std::make_shared<PseudorangeFactor>(t.state, t.isb_key, t.layout, satellite, pseudorange,
                                                             variance, t.isb_index, range_kernel)
                       : std::make_shared<PseudorangeFactor>(t.state, t.layout, satellite, pseudorange, variance,
                                                             t.isb_index, range_kernel);
    // The factor's own checks: the one place that knows everything it refuses.
    if (!f->status().ok()) return f->status();
    if (!wet) return FactorPtr(f);
    FactorPtr w = std::make_shared<WetDelayPseudorangeFactor>(f, t.wet_delay_key, t.wet_mapping, std::move(kernel));
    if (!w->status().ok()) return w->status();
    return w;
  } catch (const std::exception& e) {
    // Only reachable if the factor refuses what checkTarget let through.
    return Status::internal(std::string("pseudorange factor refused checked input: ") + e.what());
  }
}

}  // namespace

Result<AddedPseudorange> addPseudorange(UpdateRequest& request, const PseudorangeTarget& target,
                                        const Eigen::Vector3d& satellite, double pseudorange,
                                        double variance, RobustKernelPtr kernel) {
  if (Status s = checkTarget(target, satellite, pseudorange, variance); !s.ok()) return s;
  auto factor = makeFactor(target, satellite, pseudorange, variance, std::move(kernel));
  if (!factor.ok()) return factor.status();
  AddedPseudorange added;
  added.factor = *factor;
  added.request_index = request.factors.size();
  request.addFactor(added.factor);
  return added;
}

Result<AddedPseudorange> addPseudorange(UpdateRequest& request, const PseudorangeTarget& target,
                                        const Eigen::Vector3d& satellite, double pseudorange,
                                        double variance, const KernelInstance& kernel, Key switch_key) {
  if (!kernel.needsSwitchVariable())
    return addPseudorange(request, target, satellite, pseudorange, variance, kernel.kernel);

  if (Status s = checkTarget(target, satellite, pseudorange, variance); !s.ok()) return s;
  const SwitchParameters& sp = kernel.switch_parameters;
  const std::string kname = kernel.descriptor ? kernel.descriptor->name : std::string("switch");
  if (switch_key == 0)
    return Status::invalidArgument("kernel '" + kname +
                                   "' needs a switch variable: pass a non-zero switch_key");
  if (switch_key == target.state || (target.isb_key != 0 && switch_key == target.isb_key) ||
      (target.attitude_key != 0 && switch_key == target.attitude_key) ||
      (target.wet_delay_key != 0 && switch_key == target.wet_delay_key))
    return Status::invalidArgument("switch_key " + keyToString(switch_key) +
                                   " is one of the pseudorange's own keys; give the switch its own key");
  if (!std::isfinite(sp.gamma))
    return Status::invalidArgument("switch prior gamma must be finite; got " + number(sp.gamma));
  if (!(sp.sigma > 0) || !std::isfinite(sp.sigma))
    return Status::invalidArgument("switch prior sigma must be positive and finite; got " + number(sp.sigma));
  if (!std::isfinite(target.time))
    return Status::invalidArgument("target.time must be finite (the switch variable's time); got " +
                                   number(target.time));

  // The switch is the robustness: the wrapped factor carries no kernel.
  auto factor = makeFactor(target, satellite, pseudorange, variance, nullptr);
  if (!factor.ok()) return factor.status();
  FactorPtr switchable, prior;
  try {
    switchable = std::make_shared<SwitchableFactor>(*factor, switch_key);
    prior = std::make_shared<SwitchPriorFactor>(switch_key, sp);
  } catch (const std::exception& e) {
    return Status::internal(std::string("switch factors refused checked input: ") + e.what());
  }

  if (!switchable->status().ok()) return switchable->status();
  if (!prior->status().ok()) return prior->status();

  AddedPseudorange added;
  added.factor = *factor;
  added.switch_key = switch_key;
  request.addVector(switch_key, Eigen::VectorXd::Constant(1, sp.gamma), target.time);
  request.variables.back().relinearize_threshold = Eigen::VectorXd::Constant(1, relinearization::kSwitch);
  request.variables.back().wildfire_threshold = Eigen::VectorXd::Constant(1, backsubstitution::kSwitch);
  added.request_index = request.factors.size();
  request.addFactor(std::move(switchable));
  request.addFactor(std::move(prior));
  return added;
}

}  // namespace fixlag::gnss
