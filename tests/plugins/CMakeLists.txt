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

fixlag_add_test(test_plugins SOURCES test_plugin_loader.cpp LIBS fixlag::plugins fixlag::core)
target_compile_definitions(test_plugins PRIVATE FIXLAG_TEST_PLUGIN_DIR="${FIXLAG_TEST_PLUGIN_DIR}")
add_dependencies(test_plugins ${test_plugins})
