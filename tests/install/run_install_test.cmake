# Driver of the install test (cmake -P). Inputs: FIXLAG_BUILD_DIR, PREFIX,
# CONSUMER_SOURCE, CONSUMER_BUILD, CONFIG, CXX, CONSUMER_FLAGS, DATA_FILE.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${cmd}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

if(NOT CONFIG)
  set(CONFIG Release)
endif()
file(REMOVE_RECURSE "${PREFIX}" "${CONSUMER_BUILD}")

run(${CMAKE_COMMAND} --install "${FIXLAG_BUILD_DIR}" --prefix "${PREFIX}" --config "${CONFIG}")
foreach(f lib/cmake/fixlag/fixlagConfig.cmake lib/cmake/fixlag/fixlagConfigVersion.cmake
          lib/cmake/fixlag/fixlagTargets.cmake lib/cmake/fixlag/FindSuiteSparse.cmake
          include/fixlag/core/smoother.hpp include/fixlag/io/data_reader.hpp bin/fixlag)
  if(NOT EXISTS "${PREFIX}/${f}")
    # Debian's GNUInstallDirs may use lib/<multiarch>; look there too.
    file(GLOB_RECURSE found "${PREFIX}/*/${f}")
    string(REPLACE "lib/" "" tail "${f}")
    file(GLOB_RECURSE found2 "${PREFIX}/lib/*/${tail}")
    if(NOT found AND NOT found2)
      message(FATAL_ERROR "not installed: ${PREFIX}/${f}")
    endif()
  endif()
endforeach()

run(${CMAKE_COMMAND} -S "${CONSUMER_SOURCE}" -B "${CONSUMER_BUILD}"
    "-DCMAKE_PREFIX_PATH=${PREFIX}" "-DCMAKE_BUILD_TYPE=${CONFIG}"
    "-DCMAKE_CXX_COMPILER=${CXX}" "-DCMAKE_CXX_FLAGS=${CONSUMER_FLAGS}"
    "-DCMAKE_EXE_LINKER_FLAGS=${CONSUMER_FLAGS}")
run(${CMAKE_COMMAND} --build "${CONSUMER_BUILD}" --config "${CONFIG}")
run("${CONSUMER_BUILD}/consumer" "${DATA_FILE}")
if(NOT last_output MATCHES "consumer ok: 1372 epochs")
  message(FATAL_ERROR "unexpected consumer output:\n${last_output}")
endif()
message(STATUS "${last_output}")
