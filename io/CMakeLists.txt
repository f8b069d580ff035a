# Placeholder until the module has sources (owned by the io work).
add_library(fixlag_io INTERFACE)
add_library(fixlag::io ALIAS fixlag_io)
set_target_properties(fixlag_io PROPERTIES EXPORT_NAME io)
