# Core tests: one concept a file.
foreach(t manifold noise_model linear_factor batch_solver smoother_kalman smoother_nonlinear
          smoother_bounded smoother_degenerate smoother_backsubstitution smoother_rollback signed_kernel
          smoother_factor_state smoother_marginalized_keys smoother_frozen small_dense
          smoother_clique_cache smoother_iteration_horizon)
  fixlag_add_test(test_${t} SOURCES test_${t}.cpp LIBS fixlag::core)
endforeach()
fixlag_add_test(test_smoother_memory SOURCES test_smoother_memory.cpp LIBS fixlag::core)
# Its own binary: it replaces the global operator new to inject failures.
fixlag_add_test(test_smoother_exception_safety SOURCES test_smoother_exception_safety.cpp LIBS fixlag::core)
# Its own binary: it replaces the global operator new to count live bytes.
fixlag_add_test(test_smoother_heap SOURCES test_smoother_heap.cpp LIBS fixlag::core)
