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
    src/bayes_tree_storage.cpp
    src/request_validation.cpp
    src/relinearization_policy.cpp
    src/factor_linearization.cpp
    src/elimination.cpp
    src/back_substitution.cpp
    src/marginal_covariance.cpp
    src/marginalization.cpp
    src/update_journal.cpp
    src/batch_smoother.cpp
    src/smoother_checks.cpp
  PUBLIC_DEPS fixlag::common Eigen3::Eigen
  PRIVATE_DEPS SuiteSparse::CHOLMOD SuiteSparse::CCOLAMD)
