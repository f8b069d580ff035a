fixlag_add_module(NAME core
  SOURCES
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
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS SuiteSparse::CHOLMOD SuiteSparse::CCOLAMD)
