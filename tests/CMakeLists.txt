# One folder per module; each holds its own CMakeLists.txt.
find_package(GTest REQUIRED)
include(GoogleTest)
set(FIXLAG_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(FIXLAG_REPO_DATA_DIR ${PROJECT_SOURCE_DIR}/data)
# ../shared next to the repository, when present (tests that use it skip otherwise).
get_filename_component(FIXLAG_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)

# fixlag_add_test(name SOURCES ... LIBS ...): a GoogleTest executable registered with ctest.
function(fixlag_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    FIXLAG_TEST_DATA_DIR="${FIXLAG_TEST_DATA_DIR}"
    FIXLAG_REPO_DATA_DIR="${FIXLAG_REPO_DATA_DIR}"
    FIXLAG_SHARED_DIR="${FIXLAG_SHARED_DIR}")
  fixlag_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

foreach(sub common core kernels factors io plugins gnss eval apps layering install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
