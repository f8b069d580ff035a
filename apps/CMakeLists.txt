# The `fixlag` command-line program. One file per subcommand (cmd_*.cpp);
# see commands.hpp for how to add one.
find_package(CLI11 CONFIG REQUIRED)

add_executable(fixlag_cli
  main.cpp
  cli_common.cpp
  cmd_convert.cpp
  cmd_inspect.cpp
  cmd_kernels.cpp
  cmd_run.cpp
  cmd_sweep.cpp
  cmd_tune.cpp
  rinex_options.cpp
)
set_target_properties(fixlag_cli PROPERTIES OUTPUT_NAME fixlag)
target_compile_definitions(fixlag_cli PRIVATE FIXLAG_VERSION="${PROJECT_VERSION}")
target_include_directories(fixlag_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fixlag_cli PRIVATE fixlag::fixlag fixlag::eval CLI11::CLI11)
fixlag_set_warnings(fixlag_cli)
install(TARGETS fixlag_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
