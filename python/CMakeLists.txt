# The Python module `fge` (pybind11): python/src/*.cpp become fge/_fge*.so, beside the package's
# Python files (python/fge/) and the shipped grippers, in build/python/fge/ -- importable with
#   PYTHONPATH=build/python /usr/bin/python3 -c "import fge"
# and installed by `cmake --install` into <prefix>/${FGE_PYTHON_INSTALL_DIR}/fge.
#
# The interpreter: -DPython3_EXECUTABLE=... if given; otherwise the first of /usr/bin/python3 and
# the python3 programs on PATH that can import numpy and has its C headers (Python.h). On Debian
# that is /usr/bin/python3 with python3-numpy and python3-dev, even when a pyenv or virtualenv
# python3 without numpy comes first on PATH.

foreach(lib fge_core fge_kernels fge_pipeline fge_raycast_sensor fge_datasets fge_analysis)
  if(NOT TARGET ${lib})
    message(STATUS "fge: Python module OFF: it needs every library and ${lib} is not in FGE_COMPONENTS")
    return()
  endif()
endforeach()

set(fge_python_missing "")
if(NOT Python3_EXECUTABLE)
  set(fge_python_candidates /usr/bin/python3)
  string(REPLACE ":" ";" fge_path_dirs "$ENV{PATH}")
  foreach(dir IN LISTS fge_path_dirs)
    if(EXISTS "${dir}/python3")
      list(APPEND fge_python_candidates "${dir}/python3")
    endif()
  endforeach()
  list(REMOVE_DUPLICATES fge_python_candidates)
  foreach(candidate IN LISTS fge_python_candidates)
    if(NOT EXISTS ${candidate})
      continue()
    endif()
    execute_process(
      COMMAND ${candidate} -c "import os, sysconfig, numpy; assert os.path.exists(os.path.join(sysconfig.get_paths()['include'], 'Python.h'))"
      RESULT_VARIABLE fge_python_ok OUTPUT_QUIET ERROR_QUIET)
    if(fge_python_ok EQUAL 0)
      set(Python3_EXECUTABLE ${candidate} CACHE FILEPATH "Python interpreter for the fge module and its tests")
      break()
    endif()
    list(APPEND fge_python_missing "${candidate} (no numpy or no Python.h)")
  endforeach()
endif()

if(Python3_EXECUTABLE)
  find_package(Python3 3.9 COMPONENTS Interpreter Development.Module)
endif()
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  if(NOT Python3_EXECUTABLE)
    set(fge_reason "no python3 with numpy and Python.h (tried: ${fge_python_missing})")
  elseif(NOT Python3_FOUND)
    set(fge_reason "${Python3_EXECUTABLE} has no development files")
  else()
    set(fge_reason "pybind11 not found")
  endif()
  message(STATUS "fge: Python module OFF: ${fge_reason}. Install pybind11-dev python3-dev python3-numpy "
                 "(scripts/setup.sh), or pass -DPython3_EXECUTABLE=/path/to/python3, or -DFGE_BUILD_PYTHON=OFF.")
  return()
endif()
message(STATUS "fge: Python module ON: ${Python3_EXECUTABLE} (Python ${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

pybind11_add_module(fge_python MODULE NO_EXTRAS  # no LTO: the libraries it links are not LTO objects
  src/module.cpp
  src/convert.cpp
  src/bind_pipeline.cpp
  src/bind_kernels.cpp
  src/bind_sensor.cpp
  src/bind_datasets.cpp
  src/bind_analysis.cpp
  src/bind_judge.cpp
  src/bind_trials.cpp)
target_link_libraries(fge_python PRIVATE fge_analysis fge_datasets fge_raycast_sensor fge_pipeline fge_kernels fge_core)
target_compile_definitions(fge_python PRIVATE FGE_VERSION="${PROJECT_VERSION}")
set(FGE_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/fge)
set_target_properties(fge_python PROPERTIES OUTPUT_NAME _fge LIBRARY_OUTPUT_DIRECTORY ${FGE_PYTHON_PACKAGE_DIR})

# The package's Python files and the shipped grippers beside the module, as they are installed.
file(GLOB fge_python_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fge/*.py)
file(GLOB fge_gripper_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/grippers/*.json ${PROJECT_SOURCE_DIR}/grippers/*.png)
foreach(f IN LISTS fge_python_files)
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${FGE_PYTHON_PACKAGE_DIR}/${name} COPYONLY)
endforeach()
foreach(f IN LISTS fge_gripper_files)
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${FGE_PYTHON_PACKAGE_DIR}/grippers/${name} COPYONLY)
endforeach()

# Debian's interpreter searches <prefix>/lib/python3.X/dist-packages for /usr and /usr/local;
# other interpreters site-packages. Any other prefix: add this folder to PYTHONPATH.
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sys; print(int(any(p.endswith('dist-packages') for p in sys.path)))"
                OUTPUT_VARIABLE fge_python_debian OUTPUT_STRIP_TRAILING_WHITESPACE)
if(fge_python_debian)
  set(fge_python_default_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
else()
  set(fge_python_default_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
endif()
set(FGE_PYTHON_INSTALL_DIR ${fge_python_default_dir} CACHE STRING "Where `cmake --install` puts the fge package, relative to the prefix")
install(TARGETS fge_python LIBRARY DESTINATION ${FGE_PYTHON_INSTALL_DIR}/fge COMPONENT python)
install(FILES ${fge_python_files} DESTINATION ${FGE_PYTHON_INSTALL_DIR}/fge COMPONENT python)
install(FILES ${fge_gripper_files} DESTINATION ${FGE_PYTHON_INSTALL_DIR}/fge/grippers COMPONENT python)
