# The layering test: reads the sources of the tree at run time (so a wrong
# include fails it without a rebuild) and checks them against the table of
# layers in include_graph.cpp. No Python: a GoogleTest program like the others.
fixlag_add_test(test_layering SOURCES test_layering.cpp include_graph.cpp)
target_compile_definitions(test_layering PRIVATE FIXLAG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
