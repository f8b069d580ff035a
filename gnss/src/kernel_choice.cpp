#include "fixlag/gnss/kernel_choice.hpp"

namespace fixlag::gnss {

KernelDecision chooseKernel(const KernelInstance& configured, const KernelProposals& proposals) {
  if (proposals.lock_in_recovery) return {KernelRegime::kLockInRecovery, proposals.lock_in_recovery};
  if (proposals.clean_regime) return {KernelRegime::kCleanRegime, proposals.clean_regime};
  if (proposals.start_window) return {KernelRegime::kStartWindow, proposals.start_window};
  if (configured.needsSwitchVariable()) return {KernelRegime::kSwitch, nullptr};
  return {KernelRegime::kConfigured, configured.kernel};
}

}  // namespace fixlag::gnss
