// Issue 3's proof on whole generated scenes: piles made by physics, rendered by the
// structured-light sensor (shadow holes, noise, 16-bit quantisation), then every kernel through
// the whole pipeline and through the raw count/decision maps, against naive.
#include <gtest/gtest.h>

#include <string>

#include "fge/analysis/compare_kernels.h"
#include "fge/datasets/generate.h"
#include "fge/kernels/registry.h"

namespace fge::analysis {
namespace {

struct Case {
  std::uint64_t seed;
  const char* parts;
  int count;
  const char* gripper;
};

class GeneratedScene : public ::testing::TestWithParam<Case> {};

TEST_P(GeneratedScene, Every_kernel_matches_naive) {
  const Case c = GetParam();
  datasets::DatasetConfig config;
  config.seed = c.seed;
  config.pile.count = c.count;
  config.pile.parts.clear();
  std::string parts = c.parts;
  for (std::size_t start = 0; start <= parts.size();) {
    const std::size_t end = std::min(parts.find(',', start), parts.size());
    config.pile.parts.push_back({.kind = parts.substr(start, end - start)});
    start = end + 1;
  }
  const datasets::GeneratedScene scene = datasets::generate_scene(config, 0);
  const pipeline::GripperDescription gripper =
      pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/" + c.gripper + ".json");
  pipeline::PipelineConfig pc;  // the paper's N = 8, K = 9
  CompareOptions options;
  options.repetitions = 1;
  const Rect inside =
      datasets::bin_image_region(config.pile.bin, scene.frame.camera, scene.frame.camera_pose).inner_at_floor;
  options.workspace_mask.reset(scene.frame.camera.width, scene.frame.camera.height, 0);
  for (int y = inside.y; y < inside.bottom(); ++y)
    for (int x = inside.x; x < inside.right(); ++x) options.workspace_mask(x, y) = 1;
  const CompareReport report = compare_kernels(scene.frame.depth_mm, scene.frame.camera, gripper, pc,
                                               kernels::kernel_names(), options);
  EXPECT_GE(report.candidates, 3u);
  for (const KernelComparison& k : report.kernels) {
    EXPECT_TRUE(k.identical) << k.kernel << ": " << (k.first_mismatch() ? k.first_mismatch()->message : k.error);
    if (!k.reference) EXPECT_GT(k.decision_maps, 0) << k.kernel;
  }
  EXPECT_TRUE(report.all_identical());
}

INSTANTIATE_TEST_SUITE_P(Piles, GeneratedScene,
                         ::testing::Values(Case{3, "nut,washer,bolt", 20, "two_finger"},
                                           Case{4, "box,l_bracket,cylinder", 12, "two_finger"},
                                           Case{5, "box,nut,tube", 15, "vacuum"},
                                           Case{6, "washer,l_bracket,box", 15, "three_finger_closing"}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return std::string(info.param.gripper) + "_seed" + std::to_string(info.param.seed);
                         });

}  // namespace
}  // namespace fge::analysis
