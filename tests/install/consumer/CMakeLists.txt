# A project that uses an installed fixlag, as a user would, plus the checker
# of the example's output (check_realtime_output: standard C++ only, so it
# judges fixlag's output without fixlag's code).
cmake_minimum_required(VERSION 3.25)
project(fixlag_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(fixlag 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE fixlag::fixlag)
add_executable(check_realtime_output check_realtime_output.cpp)
