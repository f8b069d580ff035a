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

#include "fixlag/core/robust_kernel.hpp"
#include "fixlag/kernels/kernel_descriptor.hpp"
#include "fixlag/kernels/kernel_params.hpp"
#include "fixlag/kernels/switchable_factor.hpp"

namespace fixlag {

/// Success, or what went wrong in words a user can act on.
struct KernelStatus {
  bool ok = true;
  std::string message;
  static KernelStatus failure(std::string why) { return {false, std::move(why)}; }
  explicit operator bool() const { return ok; }
};

/// A created kernel with everything a problem builder needs.
struct KernelInstance {
  std::shared_ptr<const KernelDescriptor> descriptor;
  KernelParams params;       ///< every parameter, defaults filled in
  RobustKernelPtr kernel;    ///< the kernel to give factors; null when needsSwitchVariable()
  SwitchParameters switch_parameters;  ///< γ and σ_Ξ when needsSwitchVariable()

  bool needsSwitchVariable() const { return descriptor && descriptor->needsSwitchVariable(); }
  const std::string& name() const { return descriptor->name; }
};

/// Either an instance or the reason there is none.
struct KernelResult {
  std::optional<KernelInstance> instance;
  std::string error;
  bool ok() const { return instance.has_value(); }
};

/// What a factory returns: the kernel, or an error text (bad parameter value).
/// A factory may also throw; the registry catches and reports it.
struct KernelCreation {
  RobustKernelPtr kernel;
  std::string error;
};
using KernelFactory = std::function<KernelCreation(const KernelParams&)>;

class KernelRegistry {
 public:
  /// An empty registry.
  KernelRegistry() = default;
  /// l2, huber, cauchy, dcs, tukey, geman-mcclure, welsch and switch. The
  /// kernels shipped as plug-ins (maxmix, adaptive) are added by
  /// makeDefaultKernelRegistry() in fixlag/plugins/default_registry.hpp.
  static KernelRegistry withBuiltins();

  /// Registers a kernel. Refused (registry unchanged) for an invalid or
  /// duplicate name, a parameter list that does not make sense, a factory
  /// that fails at the defaults, or a kernel failing the conformance check.
  KernelStatus add(KernelDescriptor descriptor, KernelFactory factory);

  /// Creates from a spec (`cauchy`, `huber:k=2.0`, `maxmix:w=0.9,0.1:s=1,10`).
  /// Never throws.
  KernelResult tryCreate(std::string_view spec) const noexcept;
  /// As tryCreate, but throws std::invalid_argument with the error text.
  KernelInstance create(std::string_view spec) const;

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
  KernelResult instantiate(const Entry& entry, const KernelParams& params, bool check_finite) const;
  std::map<std::string, Entry, std::less<>> entries_;
};

}  // namespace fixlag
