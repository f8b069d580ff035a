fixlag_add_test(test_io_reader SOURCES test_reader_berlin.cpp test_line_parser.cpp test_time_order.cpp LIBS fixlag::io)
fixlag_add_test(test_io_bad_input SOURCES test_bad_input.cpp LIBS fixlag::io)
fixlag_add_test(test_io_rinex_nav SOURCES test_rinex_nav.cpp LIBS fixlag::io)
fixlag_add_test(test_io_truth_writers SOURCES test_truth_writers.cpp LIBS fixlag::io)
