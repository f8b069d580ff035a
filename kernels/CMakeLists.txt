# Robust kernels: the M-estimators, the error mixture and its ML fit (NLopt), switchable constraints, the conformance
# check and the name-based registry. The kernels shipped as plug-ins live in
# plugins/builtin.
fixlag_add_module(NAME kernels
  SOURCES
    src/m_estimators.cpp
    src/skewed_kernel.cpp
    src/floored_kernel.cpp
    src/kernel_descriptor.cpp
    src/kernel_params.cpp
    src/conformance.cpp
    src/switchable_factor.cpp
    src/kernel_registry.cpp
    src/builtin_kernels.cpp
    src/error_mixture.cpp
    src/mixture_kernel.cpp
  PUBLIC_DEPS fixlag::core
  PRIVATE_DEPS NLopt::nlopt)
