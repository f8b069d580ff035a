# Install rules and the CMake package (find_package(fixlag)).
include(CMakePackageConfigHelpers)

set(FIXLAG_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/fixlag)

# Every library target that exists (some modules are still INTERFACE
# placeholders; install(TARGETS) handles both kinds).
set(_fixlag_install_targets)
foreach(t fixlag_common fixlag_core fixlag_kernels fixlag_factors fixlag_io fixlag_plugins fixlag_gnss fixlag_eval fixlag_fixlag)
  if(TARGET ${t})
    list(APPEND _fixlag_install_targets ${t})
  endif()
endforeach()

install(TARGETS ${_fixlag_install_targets}
  EXPORT fixlagTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The umbrella header of fixlag::fixlag (the modules install their own headers).
install(FILES ${PROJECT_SOURCE_DIR}/include/fixlag/fixlag.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/fixlag)

install(EXPORT fixlagTargets
  NAMESPACE fixlag::
  DESTINATION ${FIXLAG_CMAKE_INSTALL_DIR})

configure_package_config_file(
  ${PROJECT_SOURCE_DIR}/cmake/fixlagConfig.cmake.in
  ${PROJECT_BINARY_DIR}/fixlagConfig.cmake
  INSTALL_DESTINATION ${FIXLAG_CMAKE_INSTALL_DIR}
  PATH_VARS FIXLAG_PLUGIN_INSTALL_DIR)
write_basic_package_version_file(
  ${PROJECT_BINARY_DIR}/fixlagConfigVersion.cmake
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMinorVersion)  # 0.x: minor versions may break the API

install(FILES
  ${PROJECT_BINARY_DIR}/fixlagConfig.cmake
  ${PROJECT_BINARY_DIR}/fixlagConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/FindSuiteSparse.cmake  # Debian ships no config for it
  DESTINATION ${FIXLAG_CMAKE_INSTALL_DIR})
