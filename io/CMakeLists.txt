# fixlag::io — reading the GNSS text format, ground truth, geodesy, writers.
# Depends on nothing else of fixlag (only Eigen and nlohmann-json).
add_library(fixlag_io
  src/issue.cpp
  src/line_parser.cpp
  src/data_reader.cpp
  src/load.cpp
  src/truth.cpp
  src/geodesy.cpp
  src/trajectory_writer.cpp
  src/summary_writer.cpp
)
add_library(fixlag::io ALIAS fixlag_io)
set_target_properties(fixlag_io PROPERTIES EXPORT_NAME io OUTPUT_NAME fixlag_io)
target_include_directories(fixlag_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fixlag_io PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
fixlag_set_warnings(fixlag_io)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
