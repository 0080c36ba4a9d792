# fge_raycast_sensor: Embree scene building, the structured-light sensor model, depth post-processing.
add_library(fge_raycast_sensor
  src/config.cpp
  src/sensor.cpp
  src/hole_filling.cpp
  src/frame_io.cpp
  src/primitives.cpp
  src/stl.cpp)
target_include_directories(fge_raycast_sensor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fge_raycast_sensor
  PUBLIC fge_core
  PRIVATE embree fge_cholmod fge_opencv Threads::Threads)
# sqrt without errno: the per-pixel lane loops of sensor.cpp vectorise (errno is never read).
set_source_files_properties(src/sensor.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
