# fixlag::io — reading the GNSS text format, ground truth and RINEX navigation files; writers.
# On common only (and Eigen, nlohmann-json).
fixlag_add_module(NAME io
  SOURCES
    src/issue.cpp
    src/line_parser.cpp
    src/data_reader.cpp
    src/load.cpp
    src/truth.cpp
    src/rinex_nav.cpp
    src/trajectory_writer.cpp
    src/summary_writer.cpp
  PUBLIC_DEPS fixlag::common Eigen3::Eigen nlohmann_json::nlohmann_json)
