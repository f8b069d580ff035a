# Installs the build tree into a prefix under the build dir, then builds a
# small consumer project and examples/realtime_loop against it
# (find_package(fixlag)) and runs them on the bundled drive, checking their
# output (run_install_test.cmake says what is checked).
# Select with `ctest -L install`; it needs the whole project built first.
set(_consumer_flags "")
if(FIXLAG_SANITIZE)
  set(_consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DFIXLAG_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix
    -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DCONSUMER_BUILD=${CMAKE_CURRENT_BINARY_DIR}/consumer-build
    -DEXAMPLE_SOURCE=${PROJECT_SOURCE_DIR}/examples/realtime_loop
    -DEXAMPLE_BUILD=${CMAKE_CURRENT_BINARY_DIR}/example-build
    -DCONFIG=$<CONFIG>
    -DCXX=${CMAKE_CXX_COMPILER}
    -DCONSUMER_FLAGS=${_consumer_flags}
    -DDATA_FILE=${PROJECT_SOURCE_DIR}/data/Berlin_Potsdamer_Platz_Input.txt
    -DTRUTH_FILE=${PROJECT_SOURCE_DIR}/data/Berlin_Potsdamer_Platz_GT.txt
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_install_test.cmake)
set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 900)
