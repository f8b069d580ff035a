cmake_minimum_required(VERSION 3.25)
# ctest -P script: build the template's kernel with another compiler (and
# C++17) straight from the ABI headers, then load it with `fixlag kernels`:
# the C ABI is what makes that work.
foreach(v OTHER_CXX INCLUDE SOURCE OUTPUT FIXLAG)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "other_compiler.cmake: ${v} not set")
  endif()
endforeach()
execute_process(COMMAND ${OTHER_CXX} -std=c++17 -O2 -shared -fPIC -fvisibility=hidden -fvisibility-inlines-hidden
                        -Wall -Wextra -Wpedantic -Werror -I${INCLUDE} ${SOURCE} -o ${OUTPUT}
  RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${OTHER_CXX} could not build the plug-in: ${err}")
endif()
execute_process(COMMAND ${FIXLAG} kernels --json --plugin ${OUTPUT} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "\"name\": \"fair\"")
  message(FATAL_ERROR "the plug-in built by ${OTHER_CXX} did not load (${rc}): ${err}")
endif()
