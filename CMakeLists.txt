cmake_minimum_required(VERSION 3.25)
project(fge VERSION 0.1.0 LANGUAGES CXX)

# fge: fast graspability evaluation (Domae et al.) as a benchmark and research harness.
# One build; variants are options, never edits.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FGE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FGE_BUILD_BENCH "Build the Google Benchmark suites" ON)
option(FGE_BUILD_PYTHON "Build the Python module fge (pybind11); off by itself, with a message, when pybind11, python3-dev or numpy is missing" ON)
option(FGE_SIMD_DISPATCH "Compile AVX2 / AVX-512 kernel variants, chosen at run time by CPU detection" ON)
set(FGE_SANITIZE "" CACHE STRING
    "Sanitizers for every target, as -fsanitize takes them (e.g. address,undefined); use a second build folder")
option(FGE_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang; scripts/fuzz.sh runs them)" OFF)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Rebuilds across several checkouts share compiled objects when ccache is installed.
find_program(FGE_CCACHE ccache)
if(FGE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${FGE_CCACHE})
endif()
# Sanitizers (README "Sanitizers and fuzzing"): every library, test and fuzz target instrumented
# alike; any report is an error (no recovery), so a test that triggers one fails.
if(FGE_SANITIZE)
  add_compile_options(-fsanitize=${FGE_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${FGE_SANITIZE})
endif()
if(FGE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FGE_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage feedback from the libraries too, not only from the fuzz targets' own code.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# No machine-specific -march: the baseline is portable x86-64; wider SIMD is compiled per file
# and chosen at run time (FGE_SIMD_DISPATCH). Pass CMAKE_CXX_FLAGS yourself to tune for one CPU.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# OpenCV: only core, imgproc and imgcodecs. Their Debian -dev packages ship no CMake config (that
# comes with the whole libopencv-dev stack), so find the three libraries by hand.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(fge_opencv INTERFACE)
target_include_directories(fge_opencv SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
foreach(component core imgproc imgcodecs)
  find_library(OPENCV_${component}_LIBRARY opencv_${component} REQUIRED)
  target_link_libraries(fge_opencv INTERFACE ${OPENCV_${component}_LIBRARY})
endforeach()
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# SHA-256 of dataset files (libssl-dev): libcrypto only.
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
# PNG output (libpng-dev): the one writer, core/src/png.cpp (libpng directly: fixed bytes, a chosen row filter).
find_package(PNG REQUIRED)

# SuiteSparse on Debian 12 ships no CMake package: find CHOLMOD by hand.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
add_library(fge_cholmod INTERFACE)
target_include_directories(fge_cholmod SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(fge_cholmod INTERFACE ${CHOLMOD_LIBRARY})

# Bullet's Debian CMake config sets variables rather than targets.
find_package(Bullet REQUIRED)
add_library(fge_bullet INTERFACE)
target_include_directories(fge_bullet SYSTEM INTERFACE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
target_link_libraries(fge_bullet INTERFACE BulletDynamics BulletCollision LinearMath)

if(FGE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(FGE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Libraries, lowest first: core <- kernels <- pipeline <- analysis; core <- raycast_sensor <- datasets;
# the command line on top.
set(FGE_COMPONENTS "core;kernels;pipeline;raycast_sensor;datasets;analysis;apps" CACHE STRING
    "Libraries to build (a development aid: a subset builds while another folder is mid-edit)")
foreach(dir core kernels pipeline raycast_sensor datasets analysis apps)
  if(dir IN_LIST FGE_COMPONENTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The Python module, side by side with the command line (python/README.md).
# Not in a sanitizer build: an ASan-instrumented extension cannot load into Debian's uninstrumented
# python3 (the ASan runtime must come first), so its tests would fail for that reason alone.
if(FGE_BUILD_PYTHON AND FGE_SANITIZE)
  message(STATUS "fge: the Python module is off in this sanitizer build (FGE_SANITIZE=${FGE_SANITIZE})")
elseif(FGE_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()

if(FGE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(FGE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FGE_FUZZ)
  add_subdirectory(fuzz)
endif()
