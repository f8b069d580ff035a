# The build functions every module uses: warnings, and one library per module.
# fixlag_set_warnings(target): the project's own code builds warning-free with these.
function(fixlag_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(FIXLAG_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
    # GCC 12 reports a false -Wrestrict inside libstdc++ for std::string
    # operator+ at -O2 (GCC bug 105329); keep it a warning, not an error.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      target_compile_options(${target} PRIVATE -Wno-error=restrict)
    endif()
  endif()
endfunction()

# fixlag_add_module(NAME <name> SOURCES <src>... [PUBLIC_DEPS <dep>...] [PRIVATE_DEPS <dep>...]):
# the library of one module, called from its folder: target fixlag_<name>
# (alias fixlag::<name>, export name <name>, output name fixlag_<name>), its
# include/ the public include directory (installed as is), linked with the
# given dependencies and built with fixlag_set_warnings.
function(fixlag_add_module)
  cmake_parse_arguments(M "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  if(NOT M_NAME OR M_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "fixlag_add_module: NAME <name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...]")
  endif()
  set(target fixlag_${M_NAME})
  add_library(${target} ${M_SOURCES})
  add_library(fixlag::${M_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${M_NAME} OUTPUT_NAME ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  if(M_PUBLIC_DEPS OR M_PRIVATE_DEPS)
    target_link_libraries(${target} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  endif()
  fixlag_set_warnings(${target})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
