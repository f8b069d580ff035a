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
