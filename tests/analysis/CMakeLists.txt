file(GLOB fge_analysis_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# The generated-scene checks need piles and the sensor (test-only dependency on datasets).
fge_add_test_suite(fge_analysis_tests SOURCES ${fge_analysis_test_sources} LIBS fge_analysis fge_datasets)

# compare_bench.py on two tiny Google Benchmark outputs (python3 standard library only).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME analysis.compare_bench_py
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compare_bench_test.py
                   ${PROJECT_SOURCE_DIR}/analysis/compare_bench.py ${CMAKE_CURRENT_SOURCE_DIR}/data)
endif()
