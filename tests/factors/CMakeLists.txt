fixlag_add_test(fixlag_factors_tests
  SOURCES
    pseudorange_factor_test.cpp
    motion_factors_test.cpp
    odometry_factors_test.cpp
    prior_factor_test.cpp
    local_frame_test.cpp
    single_epoch_fix_test.cpp
    berlin_data_test.cpp
  LIBS fixlag::factors)

# The factors inside a graph solved by core's batch solver.
fixlag_add_test(fixlag_factors_graph_tests
  SOURCES gnss_graph_test.cpp
  LIBS fixlag::factors fixlag::core)

fixlag_add_test(fixlag_factors_imu_tests
  SOURCES imu_factor_test.cpp
  LIBS fixlag::factors fixlag::core)
