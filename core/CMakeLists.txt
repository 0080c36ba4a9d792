# fge_core: the few things every library shares (images, errors, randomness, depth codecs, camera,
# the strict JSON reader, output files and the one PNG writer, the parallel loop, the median).
add_library(fge_core src/depth_codec.cpp src/camera.cpp src/json.cpp src/files.cpp src/png.cpp)
target_include_directories(fge_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fge_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads PRIVATE PNG::PNG)
