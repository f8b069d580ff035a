// `fixlag kernels`: the robust kernels this fixlag knows — built-in, shipped
// as plug-ins, and loaded with --plugin — with their parameters.
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "fixlag/plugins/plugin_loader.hpp"

namespace fixlag::cli {
namespace {

std::string flagsText(const KernelFlags& f) {
  std::string out;
  auto add = [&](bool on, const char* name) {
    if (on) out += (out.empty() ? "" : ", ") + std::string(name);
  };
  add(f.redescending, "redescending");
  add(f.convex, "convex");
  add(f.symmetric, "symmetric");
  return out.empty() ? "-" : out;
}

nlohmann::json kernelJson(const KernelDescriptor& d) {
  nlohmann::json params = nlohmann::json::array();
  for (const auto& p : d.parameters) {
    nlohmann::json def = p.is_list || p.default_value.size() != 1 ? nlohmann::json(p.default_value)
                                                                  : nlohmann::json(p.default_value.front());
    params.push_back({{"name", p.name}, {"default", def}, {"meaning", p.meaning}, {"list", p.is_list}});
  }
  return {{"name", d.name},
          {"description", d.description},
          {"family", toString(d.family)},
          {"needs_switch_variable", d.needsSwitchVariable()},
          {"flags", {{"redescending", d.flags.redescending}, {"convex", d.flags.convex},
                     {"symmetric", d.flags.symmetric}}},
          {"parameters", params},
          {"origin", d.origin},
          {"plugin", d.origin != "built-in"},
          {"version", d.version},
          {"licence", d.licence}};
}

void runKernels(bool json) {
  DefaultKernelRegistry loaded = makeDefaultKernelRegistry(pluginPaths());
  // An explicit --plugin that fails is an error; a missing default plug-in is
  // reported but the rest is still listed.
  for (const auto& p : pluginPaths())
    for (const auto& e : loaded.errors)
      if (e.find("'" + p + "'") != std::string::npos) fail(e);
  for (const auto& e : loaded.errors) std::cerr << "fixlag: warning: " << e << '\n';

  if (json) {
    nlohmann::json out;
    out["kernels"] = nlohmann::json::array();
    for (const auto& d : loaded.registry.descriptors()) out["kernels"].push_back(kernelJson(*d));
    out["plugin_errors"] = loaded.errors;
    out["plugin_search_path"] = PluginLoader::defaultSearchPath();
    std::cout << out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    return;
  }
  for (const auto& d : loaded.registry.descriptors()) {
    std::cout << d->name << "  [" << toString(d->family) << "; " << flagsText(d->flags) << "]";
    if (d->origin != "built-in") std::cout << "  plug-in " << d->origin << " (v" << d->version << ", " << d->licence << ")";
    std::cout << "\n    " << d->description << '\n';
    if (d->needsSwitchVariable()) std::cout << "    adds one switch variable per factor\n";
    for (const auto& p : d->parameters)
      std::cout << "    " << std::left << std::setw(8) << p.name << " = " << std::setw(10)
                << formatValues(p.default_value) << "  " << p.meaning << '\n';
  }
  std::cout << "\nSpecify a kernel as name[:param=value[,value...]]..., e.g. huber:k=2 or "
               "maxmix:w=0.9,0.1:s=1,10.\n";
}

}  // namespace

void addKernelsCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("kernels", "List the robust kernels (built-in and plug-ins) and their parameters");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print machine-readable JSON on stdout");
  cmd->callback([json] { runKernels(*json); });
}

}  // namespace fixlag::cli
