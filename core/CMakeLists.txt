add_library(fixlag_core
  src/key.cpp
  src/manifold.cpp
  src/noise_model.cpp
  src/factor.cpp
  src/values.cpp
  src/linear_factor.cpp
  src/factor_graph.cpp
  src/batch_solver.cpp
  src/sparse_cholesky.cpp
  src/ordering.cpp
  src/bayes_tree_smoother.cpp
  src/batch_smoother.cpp
)
add_library(fixlag::core ALIAS fixlag_core)
set_target_properties(fixlag_core PROPERTIES EXPORT_NAME core OUTPUT_NAME fixlag_core)
target_include_directories(fixlag_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fixlag_core PUBLIC Eigen3::Eigen
  PRIVATE SuiteSparse::CHOLMOD SuiteSparse::CCOLAMD)
fixlag_set_warnings(fixlag_core)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
