# fixlag::eval — what only the program and the benchmarks need: the offline
# runner behind `fixlag run` with scoring against truth, fault injection,
# the sweep, its reports and (with gnuplot, optional) plots. On the GNSS layer.
file(GLOB FIXLAG_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
fixlag_add_module(NAME eval
  SOURCES ${FIXLAG_EVAL_SOURCES}
  PUBLIC_DEPS fixlag::gnss
  PRIVATE_DEPS NLopt::nlopt)
