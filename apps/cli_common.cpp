#include <iostream>

#include "commands.hpp"

namespace fixlag::cli {

std::vector<std::string>& pluginPaths() {
  static std::vector<std::string> paths;
  return paths;
}

void fail(const std::string& message) {
  std::cerr << "fixlag: " << message << '\n';
  // CLI11 turns a RuntimeError into its exit code without printing anything.
  throw CLI::RuntimeError(kExitDataError);
}

}  // namespace fixlag::cli
