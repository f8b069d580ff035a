# fixlag_set_warnings(target): the project's own code builds warning-free with these.
function(fixlag_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(FIXLAG_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
