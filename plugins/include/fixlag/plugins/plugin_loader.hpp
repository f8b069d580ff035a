// PluginLoader: opens kernel plug-ins (kernel_abi.h), checks them and
// registers their kernels into a KernelRegistry.
//
// Libraries are opened with dlopen(RTLD_NOW | RTLD_LOCAL) — every symbol
// resolved up front, none leaking into the global namespace — and never
// closed: a kernel may outlive any registry (a smoother holds it), and
// unloading code that static destructors still point into is where plug-in
// systems crash at exit.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "fixlag/kernels/kernel_registry.hpp"

namespace fixlag {

/// A plug-in that loaded, and the kernel it registered.
struct LoadedPlugin {
  std::string path;         ///< the file opened
  std::string kernel_name;  ///< the kernel registered
};

class PluginLoader {
 public:
  /// Searches defaultSearchPath().
  PluginLoader();
  explicit PluginLoader(std::vector<std::string> search_directories);

  /// FIXLAG_PLUGIN_PATH (colon separated) first, then the install's plug-in
  /// directory, then the build tree's (for running from the build tree).
  static std::vector<std::string> defaultSearchPath();
  /// <prefix>/lib/fixlag/plugins as configured at build time.
  static std::string installDirectory();
  static std::string buildDirectory();

  const std::vector<std::string>& searchPath() const { return search_; }

  /// A path (anything with a '/' or ending in ".so") is opened as is; a bare
  /// name is looked up with findPlugin(). On failure the registry is
  /// unchanged and the message names the plug-in ("kernel plug-in 'x.so':
  /// ..."): not found for a name or file that is not there, I/O error for a
  /// library dlopen refuses, invalid argument for a library that is not a
  /// conforming fixlag kernel plug-in (or whose kernel the registry refuses).
  Result<LoadedPlugin> load(const std::string& path_or_name, KernelRegistry& registry) const;
  /// Opens exactly `path`.
  Result<LoadedPlugin> loadFile(const std::string& path, KernelRegistry& registry) const;
  /// First of fixlag_kernel_<name>.so, libfixlag_kernel_<name>.so, lib<name>.so,
  /// <name>.so in the search path.
  std::optional<std::string> findPlugin(const std::string& name) const;

 private:
  std::vector<std::string> search_;
};

/// The kernels fixlag ships as plug-ins, loaded by makeDefaultKernelRegistry().
std::vector<std::string> defaultPluginKernels();

/// A registry made of what did load, with a message for each part that did
/// not: a partial success the caller decides about (the CLI warns, or stops
/// when a plug-in it was asked for is missing).
struct DefaultKernelRegistry {
  KernelRegistry registry;
  std::vector<std::string> errors;  ///< one per default or extra plug-in that did not load (or a refused built-in)
  std::vector<std::string> loaded;  ///< paths of the plug-ins loaded
  bool ok() const { return errors.empty(); }
};

/// KernelRegistry::withBuiltins() plus the default plug-ins (maxmix,
/// adaptive) found on `loader`'s search path, plus `extra_plugins` (paths or
/// names, e.g. from --plugin). A plug-in that cannot be found or loaded is
/// reported in `errors` (never skipped silently); the rest still load.
DefaultKernelRegistry makeDefaultKernelRegistry(const std::vector<std::string>& extra_plugins = {},
                                                const PluginLoader& loader = PluginLoader());

}  // namespace fixlag
