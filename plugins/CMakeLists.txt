# Placeholder until the module has sources (owned by the plugins work).
add_library(fixlag_plugins INTERFACE)
add_library(fixlag::plugins ALIAS fixlag_plugins)
set_target_properties(fixlag_plugins PROPERTIES EXPORT_NAME plugins)
