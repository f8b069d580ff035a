// KernelRegistry: kernels by name, created from a spec string as a user
// writes it (`huber:k=2.0`). An ordinary object: the CLI and each test make
// their own; nothing is global. Every kernel passes the conformance check
// (conformance.hpp) at its default parameters before it is accepted.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fixlag/common/status.hpp"
#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/kernels/kernel_descriptor.hpp"
#include "fixlag/kernels/kernel_params.hpp"
#include "fixlag/kernels/switchable_factor.hpp"

namespace fixlag {

/// A created kernel with everything a problem builder needs.
struct KernelInstance {
  std::shared_ptr<const KernelDescriptor> descriptor;
  KernelParams params;       ///< every parameter, defaults filled in
  RobustKernelPtr kernel;    ///< the kernel to give factors; null when needsSwitchVariable()
  SwitchParameters switch_parameters;  ///< γ and σ_Ξ when needsSwitchVariable()

  bool needsSwitchVariable() const { return descriptor && descriptor->needsSwitchVariable(); }
  const std::string& name() const { return descriptor->name; }
};

/// Makes a kernel from parameters with every default filled in: the kernel,
/// or a failed Status whose message says which value is wrong and why
/// ("k must be a positive finite number"; the registry puts the kernel's
/// name in front unless the message starts with it). A switchable kernel's
/// factory only checks its parameters and returns a null kernel. A factory
/// must not throw; the registry turns one that does into a failure.
using KernelFactory = std::function<Result<RobustKernelPtr>(const KernelParams&)>;

class KernelRegistry {
 public:
  /// An empty registry.
  KernelRegistry() = default;
  /// A registry holding the built-ins (addBuiltins()). The kernels shipped as
  /// plug-ins (maxmix, adaptive) are added by makeDefaultKernelRegistry() in
  /// fixlag/plugins/plugin_loader.hpp.
  static KernelRegistry withBuiltins();

  /// Adds l2, huber, cauchy, dcs, tukey, geman-mcclure, welsch, skew and
  /// switch through add(), so the built-ins pass the same checks as a
  /// plug-in. A built-in that is refused is a bug of fixlag's: the others are
  /// still added and the first refusal comes back as an internal error
  /// (withBuiltins() asserts that there is none).
  Status addBuiltins();

  /// Registers a kernel. Refused (invalid argument, registry unchanged) for
  /// an invalid or duplicate name, a parameter list that does not make sense,
  /// a factory that fails at the defaults, or a kernel failing the
  /// conformance check; the message names the kernel and its origin.
  Status add(KernelDescriptor descriptor, KernelFactory factory);

  /// Creates from a spec (`cauchy`, `huber:k=2.0`, `maxmix:w=0.9,0.1:s=1,10`).
  /// Fails with not found for an unknown name (the message lists the known
  /// ones) and invalid argument for bad syntax or a bad parameter value.
  Result<KernelInstance> create(std::string_view spec) const noexcept;

  bool contains(std::string_view name) const { return find(name) != nullptr; }
  const KernelDescriptor* find(std::string_view name) const;
  /// Sorted by name.
  std::vector<std::string> names() const;
  std::vector<std::shared_ptr<const KernelDescriptor>> descriptors() const;
  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    std::shared_ptr<const KernelDescriptor> descriptor;
    KernelFactory factory;
  };
  Result<KernelInstance> instantiate(const Entry& entry, const KernelParams& params, bool check_finite) const;
  std::map<std::string, Entry, std::less<>> entries_;
};

}  // namespace fixlag
