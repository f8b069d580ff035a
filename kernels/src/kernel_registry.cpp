#include "fixlag/kernels/kernel_registry.hpp"

#include <cmath>
#include <exception>
#include <stdexcept>

#include "fixlag/kernels/conformance.hpp"

namespace fixlag {
namespace {

bool validName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_')) return false;
  return true;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

KernelParams defaults(const KernelDescriptor& d) {
  KernelParams params;
  for (const auto& p : d.parameters) params.set(p.name, p.default_value);
  return params;
}

}  // namespace

KernelResult KernelRegistry::instantiate(const Entry& entry, const KernelParams& params, bool check_finite) const {
  const KernelDescriptor& d = *entry.descriptor;
  KernelResult result;
  KernelCreation created;
  try {
    created = entry.factory(params);
  } catch (const std::exception& ex) {
    created.error = ex.what();
  } catch (...) {
    created.error = "the kernel's factory threw an unknown exception";
  }
  if (!created.error.empty()) {
    // Factories of plug-ins already name the kernel ("logistic (plug-in ...): ...").
    const bool prefixed = created.error.rfind(d.name + ":", 0) == 0 || created.error.rfind(d.name + " (", 0) == 0;
    result.error = prefixed ? created.error : d.name + ": " + created.error;
    return result;
  }
  KernelInstance instance;
  instance.descriptor = entry.descriptor;
  instance.params = params;
  if (d.needsSwitchVariable()) {
    instance.switch_parameters.gamma = params.has("gamma") ? params.scalar("gamma") : 1.0;
    instance.switch_parameters.sigma = params.has("sigma") ? params.scalar("sigma") : 1.0;
  } else {
    if (!created.kernel) {
      result.error = d.name + ": the kernel's factory returned no kernel";
      return result;
    }
    if (auto why = check_finite ? checkKernelFinite(*created.kernel) : std::nullopt) {
      result.error = d.name + " (" + d.origin + "): " + *why;
      return result;
    }
    instance.kernel = std::move(created.kernel);
  }
  result.instance = std::move(instance);
  return result;
}

KernelStatus KernelRegistry::add(KernelDescriptor descriptor, KernelFactory factory) {
  const std::string who = "kernel '" + descriptor.name + "' (" + descriptor.origin + ")";
  if (!validName(descriptor.name))
    return KernelStatus::failure(who + ": invalid name; use lower-case letters, digits, '-' and '_'");
  if (const auto it = entries_.find(descriptor.name); it != entries_.end())
    return KernelStatus::failure(who + ": a kernel named '" + descriptor.name +
                                 "' is already registered (from " + it->second.descriptor->origin + ")");
  if (!factory) return KernelStatus::failure(who + ": no factory");
  for (std::size_t i = 0; i < descriptor.parameters.size(); ++i) {
    const auto& p = descriptor.parameters[i];
    if (!validName(p.name) || p.default_value.empty())
      return KernelStatus::failure(who + ": parameter '" + p.name + "' needs a valid name and a default");
    for (std::size_t j = 0; j < i; ++j)
      if (descriptor.parameters[j].name == p.name)
        return KernelStatus::failure(who + ": parameter '" + p.name + "' declared twice");
  }
  Entry entry{std::make_shared<const KernelDescriptor>(std::move(descriptor)), std::move(factory)};
  const KernelDescriptor& d = *entry.descriptor;
  // The full conformance check below includes the finiteness one.
  const KernelResult at_defaults = instantiate(entry, defaults(d), false);
  if (!at_defaults.ok())
    return KernelStatus::failure(who + " refused: it cannot be created at its defaults: " + at_defaults.error);
  if (!d.needsSwitchVariable()) {
    if (auto why = checkKernelConformance(*at_defaults.instance->kernel, d.flags))
      return KernelStatus::failure(who + " refused by the conformance check: " + *why);
  }
  entries_.emplace(d.name, std::move(entry));
  return {};
}

KernelResult KernelRegistry::tryCreate(std::string_view spec_text) const noexcept {
  KernelResult result;
  try {
    std::string error;
    const auto spec = parseKernelSpec(spec_text, &error);
    if (!spec) {
      result.error = error;
      return result;
    }
    const auto it = entries_.find(spec->name);
    if (it == entries_.end()) {
      result.error = "unknown kernel '" + spec->name + "'; known: " + joined(names());
      return result;
    }
    const KernelDescriptor& d = *it->second.descriptor;
    KernelParams params = defaults(d);
    for (const auto& [name, values] : spec->parameters) {
      const KernelParameter* p = d.findParameter(name);
      if (!p) {
        result.error = d.name + ": parameter '" + name + "' unknown; " +
                       (d.parameters.empty() ? d.name + " takes no parameters"
                                             : d.name + " takes " + describeParameters(d));
        return result;
      }
      if (!p->is_list && values.size() != p->default_value.size()) {
        result.error = d.name + ": parameter '" + name + "' takes " +
                       std::to_string(p->default_value.size()) + " value(s), got " +
                       std::to_string(values.size());
        return result;
      }
      for (double v : values) {
        if (std::isnan(v)) {
          result.error = d.name + ": parameter '" + name + "' is NaN";
          return result;
        }
      }
      params.set(name, values);
    }
    return instantiate(it->second, params, true);
  } catch (const std::exception& ex) {
    result.instance.reset();
    result.error = std::string("kernel spec '") + std::string(spec_text) + "': " + ex.what();
  } catch (...) {
    result.instance.reset();
    result.error = "kernel spec '" + std::string(spec_text) + "': unexpected failure";
  }
  return result;
}

KernelInstance KernelRegistry::create(std::string_view spec) const {
  KernelResult r = tryCreate(spec);
  if (!r.ok()) throw std::invalid_argument(r.error);
  return std::move(*r.instance);
}

const KernelDescriptor* KernelRegistry::find(std::string_view name) const {
  const auto it = entries_.find(name);
  return it == entries_.end() ? nullptr : it->second.descriptor.get();
}

std::vector<std::string> KernelRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& [name, unused] : entries_) out.push_back(name);
  return out;
}

std::vector<std::shared_ptr<const KernelDescriptor>> KernelRegistry::descriptors() const {
  std::vector<std::shared_ptr<const KernelDescriptor>> out;
  for (const auto& [name, entry] : entries_) out.push_back(entry.descriptor);
  return out;
}

}  // namespace fixlag
