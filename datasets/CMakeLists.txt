# fge_datasets: procedural parts, bins, piling by rigid-body physics (Bullet), and the dataset
# writer/reader in BOP layout.
add_library(fge_datasets
  src/parts.cpp
  src/mesh_building.cpp
  src/families/basic.cpp
  src/families/spring.cpp
  src/families/hook.cpp
  src/families/strip.cpp
  src/families/slug.cpp
  src/bin.cpp
  src/physics.cpp
  src/pile.cpp
  src/config.cpp
  src/generate.cpp
  src/sha256.cpp
  src/bop.cpp
  src/dataset.cpp)
target_include_directories(fge_datasets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fge_datasets
  PUBLIC fge_core fge_raycast_sensor Eigen3::Eigen nlohmann_json::nlohmann_json
         fge_bullet  # physics.h exposes the Bullet world (the judge adds its bodies to it)
  PRIVATE fge_opencv Threads::Threads OpenSSL::Crypto)
target_compile_definitions(fge_datasets PRIVATE FGE_VERSION_STRING="${PROJECT_VERSION}")
