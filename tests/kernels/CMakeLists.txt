fge_add_test_suite(fge_kernels_tests SOURCES naive_test.cpp LIBS fge_kernels)
