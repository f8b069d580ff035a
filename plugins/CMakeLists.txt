# Kernel plug-ins: the C ABI and the C++ authoring layer (header-only), the
# loader (fixlag_plugins) and the kernels fixlag itself ships as plug-ins.
set(FIXLAG_PLUGIN_BUILD_DIR ${PROJECT_BINARY_DIR}/lib/fixlag/plugins)

fixlag_add_module(NAME plugins
  SOURCES
    src/plugin_kernel.cpp
    src/plugin_loader.cpp
  PUBLIC_DEPS fixlag::kernels
  PRIVATE_DEPS ${CMAKE_DL_LIBS})
# Where the loader looks by default: the install's plug-in directory, then this build tree.
target_compile_definitions(fixlag_plugins PRIVATE
  FIXLAG_PLUGIN_INSTALL_PATH="${CMAKE_INSTALL_PREFIX}/${FIXLAG_PLUGIN_INSTALL_DIR}"
  FIXLAG_PLUGIN_BUILD_PATH="${FIXLAG_PLUGIN_BUILD_DIR}")

# fixlag_add_kernel_plugin(target SOURCES ... [OUTPUT_DIRECTORY dir] [OUTPUT_NAME name]):
# a kernel plug-in as a dlopen-able module built the way plug-ins must be:
# hidden visibility (only the entry point is exported), the ABI headers only.
function(fixlag_add_kernel_plugin target)
  cmake_parse_arguments(P "" "OUTPUT_DIRECTORY;OUTPUT_NAME" "SOURCES" ${ARGN})
  add_library(${target} MODULE ${P_SOURCES})
  if(NOT P_OUTPUT_DIRECTORY)
    set(P_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  if(NOT P_OUTPUT_NAME)
    set(P_OUTPUT_NAME ${target})
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX "" OUTPUT_NAME ${P_OUTPUT_NAME}
    LIBRARY_OUTPUT_DIRECTORY ${P_OUTPUT_DIRECTORY}
    CXX_VISIBILITY_PRESET hidden C_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/include)
  fixlag_set_warnings(${target})
endfunction()

# The kernels shipped as plug-ins, loaded by makeDefaultKernelRegistry() so
# that every run exercises the plug-in path.
foreach(kernel maxmix adaptive)
  fixlag_add_kernel_plugin(fixlag_kernel_${kernel} SOURCES builtin/${kernel}.cpp
    OUTPUT_DIRECTORY ${FIXLAG_PLUGIN_BUILD_DIR})
  add_dependencies(fixlag_plugins fixlag_kernel_${kernel})
  install(TARGETS fixlag_kernel_${kernel} LIBRARY DESTINATION ${FIXLAG_PLUGIN_INSTALL_DIR})
endforeach()

# The out-of-tree template (plugins/template) is installed as an example.
install(DIRECTORY template/ DESTINATION ${CMAKE_INSTALL_DATADIR}/fixlag/plugin-template)
