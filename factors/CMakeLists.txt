# Placeholder until the module has sources (owned by the factors work).
add_library(fixlag_factors INTERFACE)
add_library(fixlag::factors ALIAS fixlag_factors)
set_target_properties(fixlag_factors PROPERTIES EXPORT_NAME factors)
