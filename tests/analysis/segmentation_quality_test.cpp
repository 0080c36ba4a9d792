// Issue 11: candidates are single objects on dense generated piles at 1x and 2x the sensor's
// default noise, with the out-of-the-box front end (auto tolerances, auto workspace): purity at
// least 90 % on the pooled scenes (30-part piles of boxes, nuts, L-brackets and cylinders, and 40
// parts of the library's default mix), no grasp on a bin wall or rim. All in the 160 x 120 mm tote:
// the default parts box's deep pile hides the floor, so no container is found there
// (datasets/README.md "Default pile").
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "fge/analysis/segmentation_quality.h"
#include "fge/datasets/generate.h"

namespace fge::analysis {
namespace {

TEST(SegmentationQuality, Dense_piles_give_pure_candidates_and_no_grasp_on_a_wall) {
  const pipeline::GripperDescription gripper =
      pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
  pipeline::PipelineConfig pc;
  pc.segmentation.max_candidates = 30;
  for (const double scale : {1.0, 2.0}) {
    SegmentationQuality total;
    for (const std::uint64_t seed : {21u, 22u, 23u}) {
      datasets::DatasetConfig config;
      config.seed = seed;
      config.pile.bin = datasets::BinConfig{};
      config.pile.count = 40;
      if (seed != 23u) {
        config.pile.count = 30;
        config.pile.parts = {{.kind = "box"}, {.kind = "nut"}, {.kind = "l_bracket"}, {.kind = "cylinder"}};
      }
      config.sensor.noise.decoding_sigma_px *= scale;
      const datasets::GeneratedScene scene = datasets::generate_scene(config, 0);
      const sensor::Frame& f = scene.frame;
      const pipeline::PipelineResult r = pipeline::run_pipeline(f.depth_mm, f.camera, gripper, pc);
      EXPECT_TRUE(r.container.found) << r.container.message;
      const SegmentationQuality q =
          measure_segmentation(r, f.instance_id, f.ideal_depth_mm, f.camera, f.camera_pose, datasets::kBinInstanceId);
      total.candidates += q.candidates;
      total.pure_candidates += q.pure_candidates;
      total.top_layer_parts += q.top_layer_parts;
      total.found_parts += q.found_parts;
      total.grasps += q.grasps;
      total.grasps_on_bin_wall += q.grasps_on_bin_wall;
    }
    const std::string level = "noise x" + std::to_string(scale).substr(0, 3);
    EXPECT_GE(total.candidates, 20) << level;
    // The goal, at both levels. With tau = 5 sigmas (before the study in README "Segmentation
    // quality") 2x gave 0.84 on the first two piles: a tau of 4.8 mm merged parts stacked closer.
    EXPECT_GE(total.purity(), 0.9) << level << ": " << total.pure_candidates << " of " << total.candidates;
    EXPECT_EQ(total.grasps_on_bin_wall, 0) << level;
    EXPECT_GE(total.recall(), 0.55) << level << ": " << total.found_parts << " of " << total.top_layer_parts;
    std::printf("%s: purity %.3f (%d of %d candidates), recall %.3f (%d of %d top-layer parts)\n", level.c_str(),
                total.purity(), total.pure_candidates, total.candidates, total.recall(), total.found_parts,
                total.top_layer_parts);
  }
}

}  // namespace
}  // namespace fge::analysis
