# Placeholder until the module has sources (owned by the kernels work).
add_library(fixlag_kernels INTERFACE)
add_library(fixlag::kernels ALIAS fixlag_kernels)
set_target_properties(fixlag_kernels PROPERTIES EXPORT_NAME kernels)
