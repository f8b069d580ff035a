# fixlag::common — the leaf every module may use: the error convention
# (Status, Result), and what io, factors and the GNSS layer share: physical
# constants, WGS-84 geodesy and the measurement records. Core uses only
# status.hpp from here (tests/layering checks it).
fixlag_add_module(NAME common
  SOURCES
    src/status.cpp
    src/geodesy.cpp
    src/realtime_memory.cpp
  PUBLIC_DEPS Eigen3::Eigen)
