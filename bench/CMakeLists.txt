# Benchmarks are programs that print figures (docs/benchmarks.md).
foreach(sub core eval ceres latency gnss)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
