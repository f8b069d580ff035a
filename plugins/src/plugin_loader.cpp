#include "fixlag/plugins/plugin_loader.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "fixlag/kernels/conformance.hpp"
#include "fixlag/plugins/kernel_abi.h"
#include "plugin_kernel.hpp"

#ifndef FIXLAG_PLUGIN_INSTALL_PATH
#define FIXLAG_PLUGIN_INSTALL_PATH ""
#endif
#ifndef FIXLAG_PLUGIN_BUILD_PATH
#define FIXLAG_PLUGIN_BUILD_PATH ""
#endif

namespace fixlag {
namespace {

namespace fs = std::filesystem;
using plugins::PluginKernel;

std::vector<std::string> splitPath(const char* text) {
  std::vector<std::string> out;
  if (!text) return out;
  std::string current;
  for (const char* p = text;; ++p) {
    if (*p == ':' || *p == '\0') {
      if (!current.empty()) out.push_back(current);
      current.clear();
      if (*p == '\0') break;
    } else {
      current += *p;
    }
  }
  return out;
}

bool nonEmpty(const char* s) { return s && *s; }

// Checks what the loader relies on before anything of the plug-in is called
// beyond its entry point.
std::string validateDescriptor(const fixlag_kernel_descriptor_v1& d) {
  if (d.abi_version != FIXLAG_KERNEL_ABI_VERSION)
    return "ABI version " + std::to_string(d.abi_version) + ", but this fixlag loads ABI version " +
           std::to_string(FIXLAG_KERNEL_ABI_VERSION) + "; rebuild the plug-in against this fixlag";
  if (d.api_version < FIXLAG_KERNEL_API_VERSION)
    return "built for kernel API version " + std::to_string(d.api_version) +
           ", older than this fixlag's " + std::to_string(FIXLAG_KERNEL_API_VERSION) +
           "; rebuild the plug-in against this fixlag";
  if (!nonEmpty(d.name)) return "the descriptor has no kernel name";
  if (!d.create || !d.destroy || !d.rho || !d.derivative || !d.weight)
    return "the descriptor's function table is incomplete";
  if (d.family != FIXLAG_KERNEL_FAMILY_M_ESTIMATOR && d.family != FIXLAG_KERNEL_FAMILY_MIXTURE)
    return "unknown kernel family " + std::to_string(d.family);
  if (d.parameter_count > 0 && !d.parameters) return "the parameter schema is missing";
  for (size_t i = 0; i < d.parameter_count; ++i) {
    const auto& p = d.parameters[i];
    if (!nonEmpty(p.name) || !p.default_values || p.default_count == 0)
      return "parameter " + std::to_string(i) + " has no name or no default";
  }
  return {};
}

KernelDescriptor toDescriptor(const fixlag_kernel_descriptor_v1& d, const std::string& path) {
  KernelDescriptor out;
  out.name = d.name;
  out.description = nonEmpty(d.description) ? d.description : "";
  out.version = nonEmpty(d.version) ? d.version : "";
  out.licence = nonEmpty(d.licence) ? d.licence : "";
  out.origin = path;
  out.family = d.family == FIXLAG_KERNEL_FAMILY_MIXTURE ? KernelFamily::kMixture : KernelFamily::kMEstimator;
  out.flags.redescending = (d.flags & FIXLAG_KERNEL_FLAG_REDESCENDING) != 0;
  out.flags.convex = (d.flags & FIXLAG_KERNEL_FLAG_CONVEX) != 0;
  out.flags.symmetric = (d.flags & FIXLAG_KERNEL_FLAG_SYMMETRIC) != 0;
  for (size_t i = 0; i < d.parameter_count; ++i) {
    const auto& p = d.parameters[i];
    out.parameters.push_back({p.name, std::vector<double>(p.default_values, p.default_values + p.default_count),
                              nonEmpty(p.description) ? p.description : "", p.is_list != 0});
  }
  return out;
}

// Creates an instance through the ABI: the kernel, or what the plug-in reported.
Result<std::shared_ptr<PluginKernel>> createKernel(const fixlag_kernel_descriptor_v1* d,
                                                   const KernelDescriptor& desc, const KernelParams& params) {
  std::vector<fixlag_kernel_value_v1> values;
  for (const auto& p : desc.parameters) {
    const auto& v = params.has(p.name) ? params.list(p.name) : p.default_value;
    values.push_back({v.data(), v.size()});
  }
  char message[512] = {0};
  void* state = nullptr;
  int status = FIXLAG_KERNEL_INTERNAL_ERROR;
  try {
    status = d->create(values.data(), values.size(), &state, message, sizeof message);
  } catch (...) {
    return Status::invalidArgument("create threw an exception across the C boundary");
  }
  message[sizeof message - 1] = '\0';
  if (status != FIXLAG_KERNEL_OK || !state)
    return Status::invalidArgument(message[0] ? std::string(message)
                                              : "create failed with status " + std::to_string(status));
  return std::make_shared<PluginKernel>(d, state, desc.origin);
}

}  // namespace

PluginLoader::PluginLoader() : search_(defaultSearchPath()) {}
PluginLoader::PluginLoader(std::vector<std::string> search_directories) : search_(std::move(search_directories)) {}

std::string PluginLoader::installDirectory() { return FIXLAG_PLUGIN_INSTALL_PATH; }
std::string PluginLoader::buildDirectory() { return FIXLAG_PLUGIN_BUILD_PATH; }

std::vector<std::string> PluginLoader::defaultSearchPath() {
  std::vector<std::string> dirs = splitPath(std::getenv("FIXLAG_PLUGIN_PATH"));
  for (const std::string& d : {installDirectory(), buildDirectory()})
    if (!d.empty()) dirs.push_back(d);
  return dirs;
}

std::optional<std::string> PluginLoader::findPlugin(const std::string& name) const {
  for (const auto& dir : search_) {
    for (const std::string& file :
         {"fixlag_kernel_" + name + ".so", "libfixlag_kernel_" + name + ".so", "lib" + name + ".so", name + ".so"}) {
      std::error_code ec;
      const fs::path p = fs::path(dir) / file;
      if (fs::is_regular_file(p, ec)) return p.string();
    }
  }
  return std::nullopt;
}

Result<LoadedPlugin> PluginLoader::load(const std::string& path_or_name, KernelRegistry& registry) const {
  const bool is_path = path_or_name.find('/') != std::string::npos ||
                       (path_or_name.size() > 3 && path_or_name.ends_with(".so"));
  if (is_path) return loadFile(path_or_name, registry);
  if (auto found = findPlugin(path_or_name)) return loadFile(*found, registry);
  std::string dirs;
  for (const auto& d : search_) dirs += (dirs.empty() ? "" : ":") + d;
  return Status::notFound("kernel plug-in '" + path_or_name + "' not found (searched " +
                          (dirs.empty() ? std::string("no directories") : dirs) +
                          "; set FIXLAG_PLUGIN_PATH or pass the library's path)");
}

Result<LoadedPlugin> PluginLoader::loadFile(const std::string& path, KernelRegistry& registry) const {
  const std::string who = "kernel plug-in '" + path + "'";
  auto fail = [&](StatusCode code, const std::string& why) -> Result<LoadedPlugin> {
    return Status(code, who + ": " + why);
  };
  auto invalid = [&](const std::string& why) { return fail(StatusCode::kInvalidArgument, why); };
  std::error_code ec;
  if (!fs::exists(path, ec)) return fail(StatusCode::kNotFound, "no such file");
  dlerror();
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);  // never dlclose'd (see header)
  if (!handle) {
    const char* why = dlerror();
    return fail(StatusCode::kIoError, std::string("cannot be loaded: ") + (why ? why : "dlopen failed"));
  }
  void* symbol = dlsym(handle, FIXLAG_KERNEL_ENTRY_POINT);
  if (!symbol)
    return invalid(std::string("not a fixlag kernel plug-in: it has no entry point '") + FIXLAG_KERNEL_ENTRY_POINT +
                   "'");
  fixlag_kernel_plugin_entry_v1 entry = nullptr;
  static_assert(sizeof entry == sizeof symbol);
  std::memcpy(&entry, &symbol, sizeof entry);  // object to function pointer, as POSIX allows
  const fixlag_kernel_descriptor_v1* d = nullptr;
  try {
    d = entry();
  } catch (...) {
    return invalid("its entry point threw an exception");
  }
  if (!d) return invalid("its entry point returned no descriptor");
  if (std::string why = validateDescriptor(*d); !why.empty()) return invalid(why);

  KernelDescriptor descriptor = toDescriptor(*d, path);
  // Check at the defaults here as well as in the registry, so that the
  // message can say what the plug-in itself reported (an exception, a status).
  KernelParams defaults;
  for (const auto& p : descriptor.parameters) defaults.set(p.name, p.default_value);
  const auto probe = createKernel(d, descriptor, defaults);
  if (!probe)
    return invalid("kernel '" + descriptor.name + "' cannot be created at its defaults: " + probe.status().message());
  if (Status conforms = checkKernelConformance(**probe, descriptor.flags); !conforms) {
    const std::string reported = (*probe)->failure();
    return invalid("kernel '" + descriptor.name + "' refused by the conformance check: " + conforms.message() +
                   (reported.empty() ? "" : " (" + reported + ")"));
  }

  LoadedPlugin loaded{path, descriptor.name};
  KernelFactory factory = [d, descriptor](const KernelParams& params) -> Result<RobustKernelPtr> {
    auto kernel = createKernel(d, descriptor, params);
    if (!kernel) return kernel.status().withContext(descriptor.name + " (plug-in " + descriptor.origin + ")");
    return RobustKernelPtr(std::move(*kernel));
  };
  if (Status added = registry.add(std::move(descriptor), std::move(factory)); !added)
    return fail(added.code(), added.message());
  return loaded;
}

std::vector<std::string> defaultPluginKernels() { return {"adaptive", "maxmix"}; }

DefaultKernelRegistry makeDefaultKernelRegistry(const std::vector<std::string>& extra_plugins,
                                                const PluginLoader& loader) {
  DefaultKernelRegistry out;
  if (Status builtins = out.registry.addBuiltins(); !builtins) out.errors.push_back(builtins.message());
  for (const auto& name : defaultPluginKernels()) {
    const Result<LoadedPlugin> r = loader.load(name, out.registry);
    if (r.ok()) out.loaded.push_back(r->path);
    else out.errors.push_back("default " + r.status().message());
  }
  for (const auto& p : extra_plugins) {
    const Result<LoadedPlugin> r = loader.load(p, out.registry);
    if (r.ok()) out.loaded.push_back(r->path);
    else out.errors.push_back(r.status().message());
  }
  return out;
}

}  // namespace fixlag
