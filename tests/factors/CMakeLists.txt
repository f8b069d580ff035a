fixlag_add_test(fixlag_factors_tests
  SOURCES
    pseudorange_factor_test.cpp
    motion_factors_test.cpp
    odometry_factors_test.cpp
    prior_factor_test.cpp
  LIBS fixlag::factors)

fixlag_add_test(fixlag_factors_imu_tests
  SOURCES imu_factor_test.cpp
  LIBS fixlag::factors fixlag::core)

fixlag_add_test(fixlag_factors_imu_stream_tests
  SOURCES imu_stream_test.cpp
  LIBS fixlag::factors fixlag::core)
