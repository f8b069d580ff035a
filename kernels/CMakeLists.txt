# Robust kernels: the M-estimators, switchable constraints, the conformance
# check and the name-based registry. The kernels shipped as plug-ins live in
# plugins/builtin.
add_library(fixlag_kernels
  src/m_estimators.cpp
  src/skewed_kernel.cpp
  src/floored_kernel.cpp
  src/kernel_descriptor.cpp
  src/kernel_params.cpp
  src/conformance.cpp
  src/switchable_factor.cpp
  src/kernel_registry.cpp
  src/builtin_kernels.cpp
)
add_library(fixlag::kernels ALIAS fixlag_kernels)
set_target_properties(fixlag_kernels PROPERTIES EXPORT_NAME kernels OUTPUT_NAME fixlag_kernels)
target_include_directories(fixlag_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fixlag_kernels PUBLIC fixlag::core)
fixlag_set_warnings(fixlag_kernels)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
