# Driver of the install test (cmake -P). Inputs: FIXLAG_BUILD_DIR, PREFIX,
# CONSUMER_SOURCE, CONSUMER_BUILD, EXAMPLE_SOURCE, EXAMPLE_BUILD, CONFIG, CXX,
# CONSUMER_FLAGS, DATA_FILE, TRUTH_FILE.
#
# 1. installs the build tree into PREFIX and checks the package files, the
#    umbrella header and that it lists every public header of the library
#    proper (common, core, kernels, factors, io, plugins, gnss; not eval);
# 2. builds tests/install/consumer with find_package(fixlag) and runs it;
# 3. builds examples/realtime_loop the same way and runs it on the first
#    EPOCHS epochs of DATA_FILE with kernels of each kind (a kernel on the
#    factor, a switch variable, a plug-in found in PREFIX), checking its
#    output with check_realtime_output against the input's epoch times and
#    the ground truth; a bad kernel name, a missing file and a refused lag
#    must fail with exit status 1 and a message.
set(EPOCHS 60)          # 12 s of the Berlin drive
set(MAX_ERROR_M 30)     # 3-D, every epoch; the kernels below stay under 20 m there

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${cmd}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
  set(last_error "${err}" PARENT_SCOPE)
endfunction()

if(NOT CONFIG)
  set(CONFIG Release)
endif()
file(REMOVE_RECURSE "${PREFIX}" "${CONSUMER_BUILD}" "${EXAMPLE_BUILD}")

# --- 1. install -------------------------------------------------------------
run(${CMAKE_COMMAND} --install "${FIXLAG_BUILD_DIR}" --prefix "${PREFIX}" --config "${CONFIG}")
foreach(f lib/cmake/fixlag/fixlagConfig.cmake lib/cmake/fixlag/fixlagConfigVersion.cmake
          lib/cmake/fixlag/fixlagTargets.cmake lib/cmake/fixlag/FindSuiteSparse.cmake
          include/fixlag/fixlag.hpp include/fixlag/core/smoother.hpp include/fixlag/io/data_reader.hpp
          include/fixlag/gnss/robust_pseudorange.hpp bin/fixlag)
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

# The umbrella header names every installed public header of the library
# proper, except the plug-in authoring layer, and nothing of eval.
file(READ "${PREFIX}/include/fixlag/fixlag.hpp" umbrella)
set(missing "")
foreach(module common core kernels factors io plugins gnss)
  file(GLOB headers RELATIVE "${PREFIX}/include" "${PREFIX}/include/fixlag/${module}/*.hpp"
                                                  "${PREFIX}/include/fixlag/${module}/*.h")
  if(NOT headers)
    message(FATAL_ERROR "no public headers installed for module ${module}")
  endif()
  foreach(h ${headers})
    if(h STREQUAL "fixlag/plugins/kernel_plugin.hpp" OR h STREQUAL "fixlag/plugins/kernel_abi.h")
      continue()
    endif()
    string(FIND "${umbrella}" "#include \"${h}\"" at)
    if(at EQUAL -1)
      list(APPEND missing ${h})
    endif()
  endforeach()
endforeach()
if(missing)
  string(REPLACE ";" "\n  " missing "${missing}")
  message(FATAL_ERROR "include/fixlag/fixlag.hpp does not include:\n  ${missing}")
endif()
if(umbrella MATCHES "#include \"fixlag/eval/")
  message(FATAL_ERROR "include/fixlag/fixlag.hpp includes the eval layer")
endif()

# The installed plug-ins (maxmix, adaptive), found first through FIXLAG_PLUGIN_PATH.
file(GLOB_RECURSE maxmix_plugin "${PREFIX}/lib*/fixlag_kernel_maxmix.so")
if(NOT maxmix_plugin)
  message(FATAL_ERROR "not installed: the maxmix plug-in (fixlag_kernel_maxmix.so)")
endif()
list(GET maxmix_plugin 0 maxmix_plugin)
get_filename_component(plugin_dir "${maxmix_plugin}" DIRECTORY)

# --- 2. consumer --------------------------------------------------------------
set(configure_flags "-DCMAKE_PREFIX_PATH=${PREFIX}" "-DCMAKE_BUILD_TYPE=${CONFIG}"
    "-DCMAKE_CXX_COMPILER=${CXX}" "-DCMAKE_CXX_FLAGS=${CONSUMER_FLAGS}"
    "-DCMAKE_EXE_LINKER_FLAGS=${CONSUMER_FLAGS}")
run(${CMAKE_COMMAND} -S "${CONSUMER_SOURCE}" -B "${CONSUMER_BUILD}" ${configure_flags})
run(${CMAKE_COMMAND} --build "${CONSUMER_BUILD}" --config "${CONFIG}")
run("${CONSUMER_BUILD}/consumer" "${DATA_FILE}")
if(NOT last_output MATCHES "consumer ok: 1372 epochs")
  message(FATAL_ERROR "unexpected consumer output:\n${last_output}")
endif()
message(STATUS "${last_output}")

# --- 3. the example -----------------------------------------------------------
run(${CMAKE_COMMAND} -S "${EXAMPLE_SOURCE}" -B "${EXAMPLE_BUILD}" ${configure_flags})
run(${CMAKE_COMMAND} --build "${EXAMPLE_BUILD}" --config "${CONFIG}")
set(example "${EXAMPLE_BUILD}/realtime_loop")

foreach(kernel skew switch maxmix)
  set(output "${EXAMPLE_BUILD}/${kernel}.txt")
  run(${CMAKE_COMMAND} -E env "FIXLAG_PLUGIN_PATH=${plugin_dir}"
      "${example}" "${DATA_FILE}" --max-epochs ${EPOCHS} --kernel ${kernel})
  file(WRITE "${output}" "${last_output}")
  if(NOT last_error MATCHES "${EPOCHS} epochs read, ${EPOCHS} solved, kernel ${kernel}")
    message(FATAL_ERROR "realtime_loop --kernel ${kernel}: not every epoch solved:\n${last_error}")
  endif()
  if(last_error MATCHES "warning")
    message(FATAL_ERROR "realtime_loop --kernel ${kernel} warned (a plug-in not found in ${plugin_dir}?):\n${last_error}")
  endif()
  run("${CONSUMER_BUILD}/check_realtime_output" "${output}" "${DATA_FILE}" "${TRUTH_FILE}" ${EPOCHS} ${MAX_ERROR_M})
  message(STATUS "--kernel ${kernel}: ${last_output}")
endforeach()

# Refusals: exit status 1 and a message that names the problem (a kernel
# the registry does not know, a file that does not exist, smoother options
# the factory refuses).
foreach(case "${DATA_FILE}|--kernel|cauhcy|=unknown kernel 'cauhcy'"
             "${EXAMPLE_BUILD}/no-such-file.txt|=no-such-file.txt"
             "${DATA_FILE}|--lag|-1|=lag must be > 0")
  string(REPLACE "|=" ";" case "${case}")
  list(GET case 0 arguments)
  list(GET case 1 expected)
  string(REPLACE "|" ";" arguments "${arguments}")
  execute_process(COMMAND "${example}" ${arguments} --max-epochs 1
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 1 OR NOT err MATCHES "${expected}")
    message(FATAL_ERROR "realtime_loop ${arguments}: expected exit status 1 and "
                        "'${expected}', got ${rc}:\n${out}\n${err}")
  endif()
endforeach()
