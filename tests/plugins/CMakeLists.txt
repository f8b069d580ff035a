# Plug-in tests: test-only plug-ins (good and bad), the loader, and the
# out-of-tree template built against an installed fixlag.
set(FIXLAG_TEST_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/test-plugins)
set(test_plugins)
foreach(src good/logistic good/trap bad/no_entry bad/wrong_abi bad/old_api bad/duplicate_name
            bad/null_descriptor bad/nan_kernel bad/throwing_kernel bad/failing_create)
  get_filename_component(name ${src} NAME)
  fixlag_add_kernel_plugin(fixlag_test_plugin_${name} SOURCES ${src}.cpp
    OUTPUT_DIRECTORY ${FIXLAG_TEST_PLUGIN_DIR} OUTPUT_NAME ${name})
  list(APPEND test_plugins fixlag_test_plugin_${name})
endforeach()
configure_file(bad/not_a_library.so.in ${FIXLAG_TEST_PLUGIN_DIR}/not_a_library.so COPYONLY)

# Both test programs below use the core tests' factors (tests/core/test_factors.hpp).
fixlag_add_test(test_plugins SOURCES test_plugin_loader.cpp LIBS fixlag::plugins fixlag::core)
target_include_directories(test_plugins PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
target_compile_definitions(test_plugins PRIVATE FIXLAG_TEST_PLUGIN_DIR="${FIXLAG_TEST_PLUGIN_DIR}")
add_dependencies(test_plugins ${test_plugins})

# The out-of-tree template: install this build into a prefix, build
# plugins/template against it (build_template.cmake), then load the result
# and run a smoother with it (test_plugin_template). Needs the whole project
# built first, like the other install tests: `ctest -L install`.
set(template_prefix ${CMAKE_CURRENT_BINARY_DIR}/template-prefix)
set(template_build ${CMAKE_CURRENT_BINARY_DIR}/template-build)
add_test(NAME plugin_template_build
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DPREFIX=${template_prefix}
    -DPLUGIN_SUBDIR=${FIXLAG_PLUGIN_INSTALL_DIR}
    -DTEMPLATE_SOURCE=${PROJECT_SOURCE_DIR}/plugins/template
    -DTEMPLATE_BUILD=${template_build}
    -DCXX=${CMAKE_CXX_COMPILER}
    -DCONFIG=$<CONFIG>
    -P ${CMAKE_CURRENT_SOURCE_DIR}/build_template.cmake)
set_tests_properties(plugin_template_build PROPERTIES
  LABELS install TIMEOUT 900 FIXTURES_SETUP plugin_template)

add_executable(test_plugin_template test_plugin_template.cpp)
target_link_libraries(test_plugin_template PRIVATE fixlag::plugins fixlag::core GTest::gtest GTest::gtest_main)
target_include_directories(test_plugin_template PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
fixlag_set_warnings(test_plugin_template)
add_test(NAME plugin_template_run COMMAND test_plugin_template)
set_tests_properties(plugin_template_run PROPERTIES
  LABELS install FIXTURES_REQUIRED plugin_template
  ENVIRONMENT "FIXLAG_TEMPLATE_PLUGIN=${template_build}/fixlag_kernel_fair.so;FIXLAG_PLUGIN_PATH=${template_prefix}/${FIXLAG_PLUGIN_INSTALL_DIR}:${template_build};FIXLAG_INSTALLED_PLUGINS=${template_prefix}/${FIXLAG_PLUGIN_INSTALL_DIR}")

# `fixlag kernels` (text and --json) with an explicit --plugin.
if(TARGET fixlag_cli)
  add_test(NAME fixlag_kernels_command
    COMMAND ${CMAKE_COMMAND}
      -DFIXLAG=$<TARGET_FILE:fixlag_cli>
      -DPLUGIN=${FIXLAG_TEST_PLUGIN_DIR}/logistic.so
      -DBAD_PLUGIN=${FIXLAG_TEST_PLUGIN_DIR}/wrong_abi.so
      -P ${CMAKE_CURRENT_SOURCE_DIR}/check_kernels_command.cmake)
  set_tests_properties(fixlag_kernels_command PROPERTIES LABELS unit)
endif()

# The template kernel built by another compiler than fixlag's (clang++ when
# fixlag is built with g++, or the reverse) loads all the same.
if(TARGET fixlag_cli)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    find_program(FIXLAG_OTHER_CXX NAMES clang++ clang++-16 clang++-15 clang++-14)
  else()
    find_program(FIXLAG_OTHER_CXX NAMES g++)
  endif()
  if(FIXLAG_OTHER_CXX)
    add_test(NAME plugin_other_compiler
      COMMAND ${CMAKE_COMMAND}
        -DOTHER_CXX=${FIXLAG_OTHER_CXX}
        -DINCLUDE=${PROJECT_SOURCE_DIR}/plugins/include
        -DSOURCE=${PROJECT_SOURCE_DIR}/plugins/template/fair_kernel.cpp
        -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/other-compiler/fixlag_kernel_fair.so
        -DFIXLAG=$<TARGET_FILE:fixlag_cli>
        -P ${CMAKE_CURRENT_SOURCE_DIR}/other_compiler.cmake)
    set_tests_properties(plugin_other_compiler PROPERTIES LABELS unit)
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/other-compiler)
  endif()
endif()
