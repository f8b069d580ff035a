# fixlag::factors — GNSS measurement and motion factors and the single-epoch
# fix. Builds on core only.
add_library(fixlag_factors
  src/pseudorange_model.cpp
  src/pseudorange_factor.cpp
  src/clock_noise.cpp
  src/clock_factor.cpp
  src/isb_random_walk_factor.cpp
  src/constant_velocity_factor.cpp
  src/local_frame.cpp
  src/odometry_factor.cpp
  src/yaw_rate_factor.cpp
  src/prior_factor.cpp
  src/single_epoch_fix.cpp
  src/random_walk_factor.cpp
  src/gravitation.cpp
  src/imu_preintegration.cpp
  src/imu_factor.cpp
)
add_library(fixlag::factors ALIAS fixlag_factors)
set_target_properties(fixlag_factors PROPERTIES EXPORT_NAME factors OUTPUT_NAME fixlag_factors)
target_include_directories(fixlag_factors PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fixlag_factors PUBLIC fixlag::core)
fixlag_set_warnings(fixlag_factors)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
