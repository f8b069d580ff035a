# Tests that run the built `fixlag` program.
if(NOT TARGET fixlag_cli)
  return()
endif()
fixlag_add_test(test_cli SOURCES test_cli.cpp test_progress.cpp LIBS nlohmann_json::nlohmann_json)
target_include_directories(test_cli PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_compile_definitions(test_cli PRIVATE FIXLAG_CLI="$<TARGET_FILE:fixlag_cli>"
                                            FIXLAG_EXPECTED_VERSION="${PROJECT_VERSION}")
add_dependencies(test_cli fixlag_cli)
fixlag_add_test(test_cli_convert SOURCES test_cli_convert.cpp LIBS fixlag::io)
target_compile_definitions(test_cli_convert PRIVATE FIXLAG_CLI="$<TARGET_FILE:fixlag_cli>")
add_dependencies(test_cli_convert fixlag_cli)
