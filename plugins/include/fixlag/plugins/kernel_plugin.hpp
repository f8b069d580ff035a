// The C++ convenience layer for plug-in authors. Header-only: a plug-in needs
// nothing from fixlag's libraries. Write a class
//
//   class FairKernel : public fixlag::plugin::KernelPlugin {
//    public:
//     static fixlag::plugin::PluginInfo info();                 // description, parameters, ...
//     explicit FairKernel(const fixlag::plugin::Parameters& p); // may throw std::invalid_argument
//     double rho(double e) const override;
//     double derivative(double e) const override;
//     double weight(double e) const override;
//   };
//   FIXLAG_KERNEL_PLUGIN(FairKernel, "fair")
//
// The macro generates the C entry point; every call into the class goes
// through a trampoline that turns exceptions and non-finite values into ABI
// status codes, so nothing C++ crosses the library boundary.
#pragma once

#include <cmath>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "fixlag/plugins/kernel_abi.h"

namespace fixlag::plugin {

struct ParameterSpec {
  std::string name;
  std::vector<double> defaults;  ///< one value for a scalar parameter
  std::string description;
  bool is_list = false;
};

struct PluginInfo {
  std::string description;
  std::vector<ParameterSpec> parameters;
  std::string version = "1.0";
  std::string licence = "MIT";
  uint32_t family = FIXLAG_KERNEL_FAMILY_M_ESTIMATOR;
  uint32_t flags = FIXLAG_KERNEL_FLAG_SYMMETRIC;
};

/// Parameter values by name, as the loader passed them (defaults filled in).
class Parameters {
 public:
  Parameters(const PluginInfo& info, const fixlag_kernel_value_v1* values, size_t count) {
    for (size_t i = 0; i < count && i < info.parameters.size(); ++i)
      entries_.push_back({info.parameters[i].name,
                          std::vector<double>(values[i].values, values[i].values + values[i].count)});
  }
  const std::vector<double>& list(const std::string& name) const {
    for (const auto& e : entries_)
      if (e.name == name) return e.values;
    throw std::invalid_argument("parameter '" + name + "' not passed");
  }
  double scalar(const std::string& name) const {
    const auto& v = list(name);
    if (v.empty()) throw std::invalid_argument("parameter '" + name + "' has no value");
    return v.front();
  }

 private:
  struct Entry {
    std::string name;
    std::vector<double> values;
  };
  std::vector<Entry> entries_;
};

class KernelPlugin {
 public:
  virtual ~KernelPlugin() = default;
  virtual double rho(double e) const = 0;
  virtual double derivative(double e) const = 0;
  /// ρ'(e)/e; override where a closed form is better behaved near 0.
  virtual double weight(double e) const { return std::abs(e) < 1e-12 ? 1.0 : derivative(e) / e; }
};

namespace detail {

inline void writeError(char* buffer, size_t size, const char* text) {
  if (!buffer || size == 0) return;
  std::strncpy(buffer, text, size - 1);
  buffer[size - 1] = '\0';
}

template <class Kernel>
struct Adapter {
  static const PluginInfo& info() {
    static const PluginInfo kInfo = Kernel::info();
    return kInfo;
  }

  static int create(const fixlag_kernel_value_v1* values, size_t count, void** state, char* error,
                    size_t error_size) noexcept {
    try {
      if (!state) return FIXLAG_KERNEL_INTERNAL_ERROR;
      *state = new Kernel(Parameters(info(), values, count));
      return FIXLAG_KERNEL_OK;
    } catch (const std::invalid_argument& ex) {
      writeError(error, error_size, ex.what());
      return FIXLAG_KERNEL_BAD_PARAMETER;
    } catch (const std::exception& ex) {
      writeError(error, error_size, ex.what());
      return FIXLAG_KERNEL_INTERNAL_ERROR;
    } catch (...) {
      writeError(error, error_size, "unknown exception in the kernel's constructor");
      return FIXLAG_KERNEL_INTERNAL_ERROR;
    }
  }
  static void destroy(void* state) noexcept { delete static_cast<Kernel*>(state); }

  template <class F>
  static int invoke(const void* state, double* out, F&& f) noexcept {
    try {
      if (!state || !out) return FIXLAG_KERNEL_INTERNAL_ERROR;
      *out = f(*static_cast<const Kernel*>(state));
      return std::isfinite(*out) ? FIXLAG_KERNEL_OK : FIXLAG_KERNEL_NUMERIC_ERROR;
    } catch (...) {
      return FIXLAG_KERNEL_INTERNAL_ERROR;
    }
  }
  static int rho(const void* s, double e, double* out) noexcept {
    return invoke(s, out, [e](const Kernel& k) { return k.rho(e); });
  }
  static int derivative(const void* s, double e, double* out) noexcept {
    return invoke(s, out, [e](const Kernel& k) { return k.derivative(e); });
  }
  static int weight(const void* s, double e, double* out) noexcept {
    return invoke(s, out, [e](const Kernel& k) { return k.weight(e); });
  }

  static const fixlag_kernel_descriptor_v1* descriptor(const char* name) noexcept {
    // Static C views of the C++ info: built once, alive until the process ends.
    struct Storage {
      std::vector<fixlag_kernel_parameter_v1> parameters;
      fixlag_kernel_descriptor_v1 descriptor{};
      explicit Storage(const char* kernel_name) {
        const PluginInfo& i = info();
        for (const auto& p : i.parameters)
          parameters.push_back({p.name.c_str(), p.defaults.data(), p.defaults.size(),
                                p.description.c_str(), p.is_list ? 1 : 0});
        descriptor.abi_version = FIXLAG_KERNEL_ABI_VERSION;
        descriptor.api_version = FIXLAG_KERNEL_API_VERSION;
        descriptor.name = kernel_name;
        descriptor.version = i.version.c_str();
        descriptor.licence = i.licence.c_str();
        descriptor.description = i.description.c_str();
        descriptor.family = i.family;
        descriptor.flags = i.flags;
        descriptor.parameters = parameters.data();
        descriptor.parameter_count = parameters.size();
        descriptor.create = &Adapter::create;
        descriptor.destroy = &Adapter::destroy;
        descriptor.rho = &Adapter::rho;
        descriptor.derivative = &Adapter::derivative;
        descriptor.weight = &Adapter::weight;
      }
    };
    try {
      static const Storage kStorage(name);
      return &kStorage.descriptor;
    } catch (...) {
      return nullptr;
    }
  }
};

}  // namespace detail
}  // namespace fixlag::plugin

/// Generates the plug-in's C entry point for `ClassName`, registered as `name`.
#define FIXLAG_KERNEL_PLUGIN(ClassName, name)                                                   \
  extern "C" FIXLAG_PLUGIN_EXPORT const fixlag_kernel_descriptor_v1* fixlag_kernel_plugin_v1(void) { \
    return ::fixlag::plugin::detail::Adapter<ClassName>::descriptor(name);                       \
  }
