file(GLOB fge_pipeline_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
fge_add_test_suite(fge_pipeline_tests SOURCES ${fge_pipeline_test_sources} LIBS fge_pipeline fge_opencv)
