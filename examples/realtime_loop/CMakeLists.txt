# The real-time loop example, built against an installed fixlag:
#   cmake -S examples/realtime_loop -B build-example -DCMAKE_PREFIX_PATH=<fixlag's prefix>
#   cmake --build build-example && build-example/realtime_loop data/Berlin_Potsdamer_Platz_Input.txt
# fixlag's own build also compiles it (FIXLAG_BUILD_EXAMPLES), with the
# targets of the build tree instead of find_package.
cmake_minimum_required(VERSION 3.25)
project(fixlag_realtime_loop LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

if(NOT TARGET fixlag::fixlag)
  find_package(fixlag 0.1 REQUIRED)
endif()

add_executable(realtime_loop main.cpp)
target_link_libraries(realtime_loop PRIVATE fixlag::fixlag)
