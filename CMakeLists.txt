cmake_minimum_required(VERSION 3.25)
project(fixlag VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Robust incremental fixed-lag smoothing for GNSS navigation")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FIXLAG_BUILD_TESTS "Build the tests" ON)
option(FIXLAG_BUILD_BENCH "Build the benchmarks" ON)
option(FIXLAG_BUILD_APPS "Build the command-line program" ON)
option(FIXLAG_BUILD_EXAMPLES "Build the examples (examples/) in the build tree too" ON)
option(FIXLAG_WERROR "Treat warnings as errors in fixlag's own code" OFF)
option(FIXLAG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(GNUInstallDirs)
include(FixlagModules)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SuiteSparse REQUIRED)        # cmake/FindSuiteSparse.cmake: CHOLMOD, CCOLAMD
find_package(nlohmann_json 3 REQUIRED)
find_package(NLopt REQUIRED)            # the error mixture's ML fit, `fixlag tune`
find_package(Threads REQUIRED)

if(FIXLAG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Where plug-ins are installed and looked for by default.
set(FIXLAG_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/fixlag/plugins)

add_subdirectory(common)
add_subdirectory(core)
add_subdirectory(kernels)
add_subdirectory(factors)
add_subdirectory(io)
add_subdirectory(plugins)
add_subdirectory(gnss)
add_subdirectory(eval)

# fixlag::fixlag: the library proper (every module but eval) and the umbrella
# header <fixlag/fixlag.hpp> (include/, installed by FixlagInstall.cmake).
add_library(fixlag_fixlag INTERFACE)
add_library(fixlag::fixlag ALIAS fixlag_fixlag)
set_target_properties(fixlag_fixlag PROPERTIES EXPORT_NAME fixlag)
target_include_directories(fixlag_fixlag INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fixlag_fixlag INTERFACE
  fixlag::common fixlag::core fixlag::kernels fixlag::factors fixlag::io fixlag::plugins fixlag::gnss)

if(FIXLAG_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(FIXLAG_BUILD_EXAMPLES)
  add_subdirectory(examples/realtime_loop)
  fixlag_set_warnings(realtime_loop)  # the project's warnings (and FIXLAG_WERROR) in the tree
endif()
if(FIXLAG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FIXLAG_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(FixlagInstall)
