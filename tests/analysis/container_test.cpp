// Issue 11: the auto workspace on generated bins (physics piles rendered by the structured-light
// sensor, the instance map as the truth) and its fallback on a flat table.
#include <gtest/gtest.h>

#include <string>

#include "fge/datasets/generate.h"
#include "fge/pipeline/pipeline.h"
#include "fge/pipeline/synthetic_scene.h"

namespace fge::analysis {
namespace {

datasets::GeneratedScene pile(std::uint64_t seed, int count) {
  datasets::DatasetConfig config;
  config.seed = seed;
  // The 160 x 120 mm tote: in the default 80 x 60 mm parts box no container is found (known limit,
  // datasets/README.md "Default pile").
  config.pile.bin = datasets::BinConfig{};
  config.pile.count = count;
  config.pile.parts = {{.kind = "box"}, {.kind = "nut"}, {.kind = "l_bracket"}};
  return datasets::generate_scene(config, 0);
}

// World height of what pixel (x, y) sees (ideal depth), mm above the floor's top.
double world_height(const sensor::Frame& f, int x, int y) {
  const double z = f.ideal_depth_mm(x, y);
  const Eigen::Vector3d p((x - f.camera.cx) / f.camera.fx * z, (y - f.camera.cy) / f.camera.fy * z, z);
  return (f.camera_pose * p).z();
}

TEST(Container, Found_in_generated_bins_with_candidates_and_grasps_only_inside) {
  const pipeline::GripperDescription gripper =
      pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
  for (const std::uint64_t seed : {3u, 4u}) {
    const datasets::GeneratedScene scene = pile(seed, 15);
    const sensor::Frame& f = scene.frame;
    const pipeline::PipelineResult r = pipeline::run_pipeline(f.depth_mm, f.camera, gripper, {});
    ASSERT_TRUE(r.container.found) << r.container.message;
    EXPECT_EQ(r.workspace_source, "container");
    EXPECT_EQ(r.height_map.reference, "floor plane");
    // Two walls at least: the sensor sees the bin's inner walls at 76-80 degrees of incidence (its
    // limit is 80), and the projector beside the camera shadows the wall on its side, so of the
    // four only the two facing the projector give enough measured patches. The inside and rim
    // checks below are what matter.
    EXPECT_GE(r.container.walls.size(), 2u);
    // The floor: the bin's, 350 mm below the camera looking straight down.
    EXPECT_LT(r.container.floor_tilt_deg, 2.0);
    EXPECT_NEAR(r.container.floor.offset, 350.0, 2.0);
    // The inside lies within the bin's inner rectangle at rim height, and covers most of it at floor height.
    const datasets::BinImageRegion bin =
        datasets::bin_image_region(datasets::BinConfig{}, f.camera, f.camera_pose);
    int inside = 0, outside_rim = 0, floor_covered = 0;
    for (int y = 0; y < f.camera.height; ++y)
      for (int x = 0; x < f.camera.width; ++x) {
        if (!r.segmentation.workspace(x, y)) continue;
        ++inside;
        if (!bin.inner_at_rim.contains(x, y)) ++outside_rim;
        if (bin.inner_at_floor.contains(x, y)) ++floor_covered;
      }
    EXPECT_EQ(outside_rim, 0) << "seed " << seed;
    EXPECT_GT(floor_covered, 0.8 * bin.inner_at_floor.width * bin.inner_at_floor.height) << "seed " << seed;
    // No candidate is mostly bin (floor, wall or rim), and no grasp lies on a wall or rim.
    ASSERT_FALSE(r.segmentation.candidates.empty());
    for (const pipeline::Candidate& c : r.segmentation.candidates) {
      int bin_pixels = 0;
      for (int y = c.bounds.y; y < c.bounds.bottom(); ++y)
        for (int x = c.bounds.x; x < c.bounds.right(); ++x)
          bin_pixels += r.segmentation.labels(x, y) == c.label && f.instance_id(x, y) == datasets::kBinInstanceId;
      EXPECT_LT(bin_pixels, c.area_px / 2) << "seed " << seed << " candidate " << c.id;
    }
    for (const pipeline::Grasp& g : r.grasps) {
      if (f.instance_id(g.x, g.y) == datasets::kBinInstanceId) {
        EXPECT_LT(world_height(f, g.x, g.y), 3.0) << "seed " << seed << ": grasp " << g.rank << " on a wall or rim";
      }
    }
  }
}

TEST(Container, A_flat_table_falls_back_to_the_whole_frame) {
  const pipeline::SyntheticScene s = pipeline::builtin_scene();
  const pipeline::GripperDescription gripper =
      pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
  const pipeline::PipelineResult r = pipeline::run_pipeline(pipeline::render_depth(s), s.camera, gripper, {});
  EXPECT_FALSE(r.container.found);
  EXPECT_EQ(r.workspace_source.rfind("full (no container", 0), 0u) << r.workspace_source;
  EXPECT_EQ(r.height_map.reference, "depth");
  for (std::uint8_t v : r.segmentation.workspace.pixels()) ASSERT_EQ(v, 1);
  EXPECT_FALSE(r.grasps.empty());
}

}  // namespace
}  // namespace fge::analysis
