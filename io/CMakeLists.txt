# fixlag::io — reading the GNSS text format, ground truth, RINEX observation and navigation files, SP3 orbits, DCB code biases; writers.
# On common only (and Eigen, nlohmann-json).
fixlag_add_module(NAME io
  SOURCES
    src/issue.cpp
    src/line_parser.cpp
    src/data_reader.cpp
    src/load.cpp
    src/truth.cpp
    src/fixed_fields.cpp
    src/civil_time.cpp
    src/rinex_nav.cpp
    src/rinex_obs.cpp
    src/sp3.cpp
    src/code_bias.cpp
    src/trajectory_writer.cpp
    src/summary_writer.cpp
  PUBLIC_DEPS fixlag::common Eigen3::Eigen nlohmann_json::nlohmann_json)
