# bench_latency (docs/benchmarks.md). The simulator for its simulated drives:
# --simulator, $FIXLAG_GNSS_INS_SIM, or this cache variable (found on PATH if there).
find_program(FIXLAG_GNSS_INS_SIM gnss_ins_sim DOC "gnss_ins_sim, for bench_latency's simulated drives")
set(_fixlag_sim "${FIXLAG_GNSS_INS_SIM}")
if(NOT _fixlag_sim)  # also <var>-NOTFOUND
  set(_fixlag_sim "")
endif()
add_executable(bench_latency bench_latency.cpp process.cpp)
target_link_libraries(bench_latency PRIVATE fixlag::eval fixlag::plugins)
target_compile_definitions(bench_latency PRIVATE
  FIXLAG_REPO_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  FIXLAG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FIXLAG_GNSS_INS_SIM="${_fixlag_sim}")
fixlag_set_warnings(bench_latency)
