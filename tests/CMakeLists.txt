# One GoogleTest executable per library, mirroring the source layout (tests/kernels for kernels/ ...).
include(GoogleTest)
# The real frames and CAD of ../shared/data (read in place, never copied into the tree). A worktree
# elsewhere points it at the shared folder: -DFGE_SHARED_DATA_DIR=/path/to/shared/data.
set(FGE_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared real data")

# fge_add_test_suite(NAME SOURCES... LIBS ...)
function(fge_add_test_suite name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # tests/support/
  target_compile_definitions(${name} PRIVATE
    FGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FGE_SHARED_DATA_DIR="${FGE_SHARED_DATA_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

foreach(dir core kernels pipeline raycast_sensor datasets analysis apps)
  if(dir IN_LIST FGE_COMPONENTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
# pytest suites of the Python module (skipped, with a message, when it is not built).
add_subdirectory(python)
