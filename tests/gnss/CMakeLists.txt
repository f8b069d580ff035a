# One test executable per test_*.cpp.
file(GLOB FIXLAG_GNSS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${FIXLAG_GNSS_TESTS})
  get_filename_component(name ${src} NAME_WE)
  fixlag_add_test(gnss_${name} SOURCES ${src} LIBS fixlag::gnss)
endforeach()
