#include <iostream>
#include <map>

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

CLI::Option* addTwoWordOption(CLI::App* cmd, const std::string& name, bool& value, const std::string& yes,
                              const std::string& no, const std::string& help) {
  return cmd->add_option(name, value, help)
      ->transform(CLI::CheckedTransformer(std::map<std::string, std::string>{{yes, "1"}, {no, "0"}}, CLI::ignore_case))
      ->default_str(value ? yes : no);
}

}  // namespace fixlag::cli
