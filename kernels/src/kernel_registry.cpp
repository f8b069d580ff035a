#include "fixlag/kernels/kernel_registry.hpp"

#include <cmath>
#include <exception>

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

Result<KernelInstance> KernelRegistry::instantiate(const Entry& entry, const KernelParams& params,
                                                   bool check_finite) const {
  const KernelDescriptor& d = *entry.descriptor;
  Result<RobustKernelPtr> created = Status::internal("the kernel's factory did not run");
  try {
    created = entry.factory(params);
  } catch (const std::exception& ex) {
    created = Status::internal(ex.what());
  } catch (...) {
    created = Status::internal("the kernel's factory threw an unknown exception");
  }
  if (!created.ok()) {
    // Factories of plug-ins already name the kernel ("logistic (plug-in ...): ...").
    const std::string& why = created.status().message();
    const bool prefixed = why.rfind(d.name + ":", 0) == 0 || why.rfind(d.name + " (", 0) == 0;
    return prefixed ? created.status() : created.status().withContext(d.name);
  }
  KernelInstance instance;
  instance.descriptor = entry.descriptor;
  instance.params = params;
  if (d.needsSwitchVariable()) {
    instance.switch_parameters.gamma = params.has("gamma") ? params.scalar("gamma") : 1.0;
    instance.switch_parameters.sigma = params.has("sigma") ? params.scalar("sigma") : 1.0;
  } else {
    if (!*created) return Status::internal(d.name + ": the kernel's factory returned no kernel");
    if (check_finite) {
      if (Status finite = checkKernelFinite(**created); !finite) return finite.withContext(d.name + " (" + d.origin + ")");
    }
    instance.kernel = std::move(*created);
  }
  return instance;
}

Status KernelRegistry::add(KernelDescriptor descriptor, KernelFactory factory) {
  const std::string who = "kernel '" + descriptor.name + "' (" + descriptor.origin + ")";
  auto refuse = [&](const std::string& why) { return Status::invalidArgument(who + why); };
  if (!validName(descriptor.name)) return refuse(": invalid name; use lower-case letters, digits, '-' and '_'");
  if (const auto it = entries_.find(descriptor.name); it != entries_.end())
    return refuse(": a kernel named '" + descriptor.name + "' is already registered (from " +
                  it->second.descriptor->origin + ")");
  if (!factory) return refuse(": no factory");
  for (std::size_t i = 0; i < descriptor.parameters.size(); ++i) {
    const auto& p = descriptor.parameters[i];
    if (!validName(p.name) || p.default_value.empty())
      return refuse(": parameter '" + p.name + "' needs a valid name and a default");
    for (std::size_t j = 0; j < i; ++j)
      if (descriptor.parameters[j].name == p.name) return refuse(": parameter '" + p.name + "' declared twice");
  }
  Entry entry{std::make_shared<const KernelDescriptor>(std::move(descriptor)), std::move(factory)};
  const KernelDescriptor& d = *entry.descriptor;
  // The full conformance check below includes the finiteness one.
  const Result<KernelInstance> at_defaults = instantiate(entry, defaults(d), false);
  if (!at_defaults.ok())
    return refuse(" refused: it cannot be created at its defaults: " + at_defaults.status().message());
  if (!d.needsSwitchVariable()) {
    if (Status conforms = checkKernelConformance(*at_defaults->kernel, d.flags); !conforms)
      return refuse(" refused by the conformance check: " + conforms.message());
  }
  entries_.emplace(d.name, std::move(entry));
  return Status::success();
}

Result<KernelInstance> KernelRegistry::create(std::string_view spec_text) const noexcept {
  try {
    Result<KernelSpec> spec = parseKernelSpec(spec_text);
    if (!spec) return spec.status();
    const auto it = entries_.find(spec->name);
    if (it == entries_.end()) return Status::notFound("unknown kernel '" + spec->name + "'; known: " + joined(names()));
    const KernelDescriptor& d = *it->second.descriptor;
    KernelParams params = defaults(d);
    for (const auto& [name, values] : spec->parameters) {
      const KernelParameter* p = d.findParameter(name);
      if (!p)
        return Status::invalidArgument(d.name + ": parameter '" + name + "' unknown; " +
                                       (d.parameters.empty() ? d.name + " takes no parameters"
                                                             : d.name + " takes " + describeParameters(d)));
      if (!p->is_list && values.size() != p->default_value.size())
        return Status::invalidArgument(d.name + ": parameter '" + name + "' takes " +
                                       std::to_string(p->default_value.size()) + " value(s), got " +
                                       std::to_string(values.size()));
      for (double v : values)
        if (std::isnan(v)) return Status::invalidArgument(d.name + ": parameter '" + name + "' is NaN");
      params.set(name, values);
    }
    return instantiate(it->second, params, true);
  } catch (const std::exception& ex) {  // allocation failure and the like
    return Status::internal(std::string("kernel spec '") + std::string(spec_text) + "': " + ex.what());
  } catch (...) {
    return Status::internal("kernel spec '" + std::string(spec_text) + "': unexpected failure");
  }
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
