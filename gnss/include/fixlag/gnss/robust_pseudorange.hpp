// The front door for adding one pseudorange to an UpdateRequest with a
// kernel picked by name (KernelRegistry::create): whatever that kernel
// needs, a kernel on the factor or a switch variable with its switchable
// wrapper and prior, is added in one call. The reference problems add every
// pseudorange through it, so an embedder's graph is built the same way.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>

#include "fixlag/common/status.hpp"
#include "fixlag/core/smoother.hpp"
#include "fixlag/factors/gnss_state.hpp"
#include "fixlag/factors/pseudorange_factor.hpp"
#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag::gnss {

/// Where a pseudorange enters the graph.
struct PseudorangeTarget {
  Key state = 0;            ///< the epoch state variable
  GnssStateLayout layout;   ///< where position, clock (and ISBs) sit in it
  int isb_index = -1;       ///< -1: the clock-reference constellation
  Key isb_key = 0;          ///< 0: the ISB (if any) is inside the state; else the static ISB variable
  double time = 0;          ///< the epoch's time (a switch variable gets it)
  /// Non-zero: the antenna is at p + R·lever_arm with R this attitude
  /// variable (SO3, body to ECEF; gnss-imu), lever_arm in the body frame (m).
  Key attitude_key = 0;
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();
  /// Non-zero: the residual zenith wet delay variable (1-D) enters as
  /// wet_mapping · T (zenith_wet_delay.hpp: a WetDelayPseudorangeFactor
  /// wraps the pseudorange factor and carries the kernel).
  Key wet_delay_key = 0;
  double wet_mapping = 0;
};

/// What addPseudorange added to the request.
struct AddedPseudorange {
  /// The pseudorange factor (with the kernel, or the one a switch wraps): a
  /// PseudorangeFactor, or with target.wet_delay_key its WetDelayPseudorangeFactor.
  FactorPtr factor;
  std::size_t request_index = 0;  ///< index in request.factors of the factor that carries the robustness
  Key switch_key = 0;             ///< the switch variable, 0 without one
};

/// Adds one pseudorange with `kernel` (from KernelRegistry::create / makeDefaultKernelRegistry):
/// the kernel on the factor, or, when kernel.needsSwitchVariable(), a new switch variable
/// `switch_key` with its prior and a SwitchableFactor. Never throws; on invalid input the
/// request is unchanged and the Status says what is wrong.
///
/// With a switch: the variable `switch_key` (1-D, initial value γ, at target.time, with the
/// relinearization::kSwitch and backsubstitution::kSwitch thresholds), then
/// SwitchableFactor(factor, switch_key) (at request_index), then SwitchPriorFactor(switch_key).
/// Without: the factor alone, with kernel.kernel (nullptr: plain least squares).
Result<AddedPseudorange> addPseudorange(UpdateRequest& request, const PseudorangeTarget& target,
                                        const Eigen::Vector3d& satellite, double pseudorange,
                                        double variance, const KernelInstance& kernel, Key switch_key);

/// Same with a kernel object (nullptr: plain least squares), never a switch variable.
Result<AddedPseudorange> addPseudorange(UpdateRequest& request, const PseudorangeTarget& target,
                                        const Eigen::Vector3d& satellite, double pseudorange,
                                        double variance, RobustKernelPtr kernel);

}  // namespace fixlag::gnss
