# One test executable per test_*.cpp (several people add files here).
if(NOT TARGET fixlag_pipeline)
  return()
endif()
file(GLOB FIXLAG_PIPELINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${FIXLAG_PIPELINE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  fixlag_add_test(pipeline_${name} SOURCES ${src} LIBS fixlag::pipeline)
endforeach()
