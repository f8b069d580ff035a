fixlag_add_test(test_common_geodesy SOURCES test_geodesy.cpp test_geodesy_frame.cpp LIBS fixlag::common)
fixlag_add_test(test_common_status SOURCES test_status.cpp LIBS fixlag::common)
fixlag_add_test(test_common_realtime_memory SOURCES test_realtime_memory.cpp LIBS fixlag::common)
