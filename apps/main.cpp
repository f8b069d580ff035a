// fixlag: the command-line program. Each subcommand lives in its own
// cmd_<name>.cpp; to add one, see the note at the top of commands.hpp and
// add its registration function to kCommands below.
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.hpp"

namespace {

using Registration = void (*)(CLI::App&);

// One line per subcommand.
constexpr Registration kCommands[] = {
    fixlag::cli::addConvertCommand,
    fixlag::cli::addInspectCommand,
    fixlag::cli::addKernelsCommand,
    fixlag::cli::addRunCommand,
    fixlag::cli::addSweepCommand,
    fixlag::cli::addTuneCommand,
};

}  // namespace

int main(int argc, char** argv) {
  using namespace fixlag::cli;
  CLI::App app{"fixlag: robust real-time GNSS navigation with an incremental fixed-lag smoother",
               "fixlag"};
  app.set_version_flag("--version", "fixlag " FIXLAG_VERSION);
  app.add_option("--plugin", pluginPaths(),
                 "Load a robust-kernel plug-in (shared library); repeatable")
      ->type_name("PATH")
      ->expected(1)
      ->take_all();  // one path per --plugin, every occurrence kept
  app.require_subcommand(1);
  app.fallthrough();  // global options may also follow the subcommand
  for (Registration add : kCommands) add(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {  // thrown by fail(): already reported
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {  // bad usage: CLI11 prints the reason
    app.exit(e);
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "fixlag: internal error: " << e.what() << '\n';
    return kExitDataError;
  }
  return kExitOk;
}
