# fixlag::factors — GNSS measurement and motion factors. On core and common.
fixlag_add_module(NAME factors
  SOURCES
    src/pseudorange_model.cpp
    src/pseudorange_factor.cpp
    src/clock_noise.cpp
    src/clock_factor.cpp
    src/isb_random_walk_factor.cpp
    src/constant_velocity_factor.cpp
    src/odometry_factor.cpp
    src/yaw_rate_factor.cpp
    src/prior_factor.cpp
    src/random_walk_factor.cpp
    src/gravitation.cpp
    src/imu_preintegration.cpp
    src/imu_factor.cpp
    src/imu_noise.cpp
    src/imu_stream.cpp
    src/attitude_factors.cpp
  PUBLIC_DEPS fixlag::core fixlag::common)
