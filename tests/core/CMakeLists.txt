fge_add_test_suite(fge_core_tests SOURCES depth_codec_test.cpp camera_test.cpp random_test.cpp LIBS fge_core)
