# The Ceres sliding-window baseline (docs/ceres_baseline.md). Ceres is used
# here and nowhere else: without it nothing is built and nothing else changes.
#
# Ceres' CMake config finds SuiteSparse with its own FindSuiteSparse.cmake,
# which rewrites and extends the SuiteSparse:: targets fixlag's core already
# made (cmake/FindSuiteSparse.cmake) with targets that exist only in this
# directory (BLAS::BLAS, SuiteSparse::AMD, ...): generation then fails, and
# fixlag's own link interface would change with Ceres installed. So the
# properties of fixlag's SuiteSparse targets are saved before and restored
# after find_package(Ceres); Ceres::ceres is a shared library that brings its
# own dependencies.
set(_fixlag_ss_targets SuiteSparse::Config SuiteSparse::CHOLMOD SuiteSparse::CCOLAMD)
set(_fixlag_ss_props IMPORTED_LOCATION INTERFACE_INCLUDE_DIRECTORIES INTERFACE_LINK_LIBRARIES)
foreach(t IN LISTS _fixlag_ss_targets)
  foreach(p IN LISTS _fixlag_ss_props)
    get_target_property(_fixlag_saved_${t}_${p} ${t} ${p})
  endforeach()
endforeach()

find_package(Ceres QUIET)

foreach(t IN LISTS _fixlag_ss_targets)
  foreach(p IN LISTS _fixlag_ss_props)
    if(_fixlag_saved_${t}_${p})
      set_property(TARGET ${t} PROPERTY ${p} "${_fixlag_saved_${t}_${p}}")
    else()
      set_property(TARGET ${t} PROPERTY ${p})
    endif()
  endforeach()
endforeach()

if(NOT Ceres_FOUND)
  message(STATUS "Ceres not found: bench_ceres_window (bench/ceres) is not built; "
                 "apt-get install libceres-dev to build it")
  return()
endif()
message(STATUS "Ceres ${Ceres_VERSION}: building bench_ceres_window")
add_executable(bench_ceres_window bench_ceres_window.cpp ceres_window.cpp)
target_link_libraries(bench_ceres_window PRIVATE fixlag::eval Ceres::ceres)
target_compile_definitions(bench_ceres_window PRIVATE FIXLAG_REPO_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
fixlag_set_warnings(bench_ceres_window)
