fixlag_add_test(test_kernels
  SOURCES test_m_estimators.cpp test_kernel_registry.cpp test_switchable_factor.cpp test_skewed_kernel.cpp test_error_mixture.cpp
  LIBS fixlag::kernels)
if(TARGET fixlag_plugins)
  # Robust line fits with switch, maxmix (a plug-in) and the M-estimators,
  # solved with the batch solver.
  fixlag_add_test(test_kernels_line_fit SOURCES test_robust_line_fit.cpp LIBS fixlag::plugins fixlag::core)
endif()
