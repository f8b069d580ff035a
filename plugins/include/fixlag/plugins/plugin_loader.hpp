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

struct PluginLoadResult {
  bool ok = false;
  std::string error;        ///< names the plug-in and says what is wrong
  std::string path;         ///< the file opened (empty if none was found)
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
  /// name is looked up with findPlugin(). The registry is unchanged on failure.
  PluginLoadResult load(const std::string& path_or_name, KernelRegistry& registry) const;
  /// Opens exactly `path`.
  PluginLoadResult loadFile(const std::string& path, KernelRegistry& registry) const;
  /// First of fixlag_kernel_<name>.so, libfixlag_kernel_<name>.so, lib<name>.so,
  /// <name>.so in the search path.
  std::optional<std::string> findPlugin(const std::string& name) const;

 private:
  std::vector<std::string> search_;
};

/// The kernels fixlag ships as plug-ins, loaded by makeDefaultKernelRegistry().
std::vector<std::string> defaultPluginKernels();

struct DefaultKernelRegistry {
  KernelRegistry registry;
  std::vector<std::string> errors;  ///< one per default or extra plug-in that did not load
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
