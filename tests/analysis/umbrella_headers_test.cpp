// One public header per library (fge/core.h, fge/kernels.h, ...): each compiles on its own (this
// file includes them all) and names every header of its library, so a user never needs a second.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "fge/analysis.h"
#include "fge/core.h"
#include "fge/datasets.h"
#include "fge/kernels.h"
#include "fge/pipeline.h"
#include "fge/raycast_sensor.h"

namespace {

namespace fs = std::filesystem;

TEST(UmbrellaHeaders, Each_names_every_header_of_its_library) {
  for (const char* lib : {"core", "kernels", "pipeline", "raycast_sensor", "datasets", "analysis"}) {
    const fs::path include = fs::path(FGE_SOURCE_DIR) / lib / "include" / "fge";
    std::ifstream in(include / (std::string(lib) + ".h"));
    ASSERT_TRUE(in) << lib << ": no umbrella header";
    std::stringstream text;
    text << in.rdbuf();
    int headers = 0;
    for (const auto& entry : fs::recursive_directory_iterator(include / lib)) {
      if (entry.path().extension() != ".h") continue;
      const std::string name = std::string(lib) + "/" + fs::relative(entry.path(), include / lib).generic_string();
      ++headers;
      EXPECT_NE(text.str().find("#include \"fge/" + name + "\""), std::string::npos) << "fge/" << lib << ".h lacks " << name;
    }
    EXPECT_GT(headers, 0) << lib;
  }
}

// Through the umbrellas alone, a user reaches each library's entry points.
TEST(UmbrellaHeaders, Reach_the_entry_points) {
  EXPECT_FALSE(fge::kernels::kernel_names().empty());
  EXPECT_THROW(fge::load_camera("/nonexistent/camera.json"), fge::Error);
  EXPECT_EQ(fge::datasets::sha256_hex("abc").size(), 64u);
  EXPECT_EQ(fge::sensor::SensorConfig{}.supersampling, 1);
}

}  // namespace
