# A kernel plug-in built out of tree against an installed fixlag:
#
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/fixlag/prefix
#   cmake --build build
#   fixlag kernels --plugin build/fixlag_kernel_fair.so
#
# The plug-in uses fixlag's ABI and authoring headers only (no fixlag library
# is linked), so it may be built with another compiler or C++ standard than
# fixlag itself.
cmake_minimum_required(VERSION 3.20)
project(fixlag_kernel_fair VERSION 1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)  # the plug-in headers need C++17, not fixlag's C++20
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(fixlag 0.1 REQUIRED)

# MODULE: a library to dlopen, not to link. No "lib" prefix: the loader finds
# fixlag_kernel_<name>.so on FIXLAG_PLUGIN_PATH by the kernel's name.
add_library(fixlag_kernel_fair MODULE fair_kernel.cpp)
set_target_properties(fixlag_kernel_fair PROPERTIES
  PREFIX ""
  CXX_VISIBILITY_PRESET hidden       # export the entry point only
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(fixlag_kernel_fair PRIVATE
  $<TARGET_PROPERTY:fixlag::plugins,INTERFACE_INCLUDE_DIRECTORIES>)

# `cmake --install build` puts it where fixlag looks by default.
install(TARGETS fixlag_kernel_fair LIBRARY DESTINATION ${fixlag_PLUGIN_DIR})
