fge_add_test_suite(fge_core_tests SOURCES depth_codec_test.cpp camera_test.cpp random_test.cpp json_test.cpp parallel_test.cpp stats_test.cpp
                   png_test.cpp LIBS fge_core fge_opencv)
