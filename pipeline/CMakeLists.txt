# fixlag::pipeline — the reference problems (gnss-cv, gnss-odo, spp) built
# epoch by epoch for a smoother, the runner behind `fixlag run`, its outputs,
# fault injection and sweeps. Sources are globbed: several people add files.
file(GLOB FIXLAG_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(fixlag_pipeline ${FIXLAG_PIPELINE_SOURCES})
add_library(fixlag::pipeline ALIAS fixlag_pipeline)
set_target_properties(fixlag_pipeline PROPERTIES EXPORT_NAME pipeline OUTPUT_NAME fixlag_pipeline)
target_include_directories(fixlag_pipeline PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fixlag_pipeline PUBLIC
  fixlag::core fixlag::factors fixlag::kernels fixlag::plugins fixlag::io)
fixlag_set_warnings(fixlag_pipeline)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
