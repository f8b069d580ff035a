# fixlag::pipeline — the reference problems (gnss-cv, gnss-odo, spp) built
# epoch by epoch for a smoother, the runner behind `fixlag run`, its outputs,
# fault injection and sweeps. Sources are globbed: several people add files.
file(GLOB FIXLAG_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
fixlag_add_module(NAME pipeline
  SOURCES ${FIXLAG_PIPELINE_SOURCES}
  PUBLIC_DEPS fixlag::core fixlag::factors fixlag::kernels fixlag::plugins fixlag::io)
