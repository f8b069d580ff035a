# Benchmarks are programs that print figures (see README "Benchmarks").
foreach(sub core eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
