add_executable(bench_smoother_latency bench_smoother_latency.cpp)
target_link_libraries(bench_smoother_latency PRIVATE fixlag::core)
fixlag_set_warnings(bench_smoother_latency)

# Heap allocations inside Smoother::update() per epoch and kernel (issue 14).
add_executable(bench_update_allocations bench_update_allocations.cpp)
target_link_libraries(bench_update_allocations PRIVATE fixlag::gnss fixlag::plugins)
target_compile_definitions(bench_update_allocations PRIVATE FIXLAG_REPO_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_options(bench_update_allocations PRIVATE -rdynamic)
fixlag_set_warnings(bench_update_allocations)
