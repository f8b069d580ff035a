# fixlag::gnss — the GNSS application layer an embedder uses: the reference
# problems (gnss-cv, gnss-odo) built epoch by epoch for a smoother, their
# robustness policies, clock-jump absorption, group delays and the
# single-epoch fix. On core, kernels, factors, plugins, io and common.
file(GLOB FIXLAG_GNSS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
fixlag_add_module(NAME gnss
  SOURCES ${FIXLAG_GNSS_SOURCES}
  PUBLIC_DEPS fixlag::core fixlag::factors fixlag::kernels fixlag::plugins fixlag::io fixlag::common)
