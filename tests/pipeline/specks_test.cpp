// The junk-speck filter (specks.h): small islands standing in front of everything around them by
// many of their own widths become unmeasured before the height map; a small real object of the same
// size, a large near region and a frame without specks are left as they are.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "fge/core/camera.h"
#include "fge/core/error.h"
#include "fge/pipeline/depth_io.h"
#include "fge/pipeline/pipeline.h"

namespace fge::pipeline {
namespace {

constexpr int kW = 200, kH = 150;
CameraIntrinsics camera() { return {.fx = 600, .fy = 600, .cx = kW / 2.0, .cy = kH / 2.0, .width = kW, .height = kH}; }

// A floor at 400 mm with Gaussian noise, and square blocks of `side` px at depth z.
Image<float> floor_frame(double sigma, std::uint32_t seed) {
  Image<float> d(kW, kH);
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  for (float& z : d.pixels()) z = static_cast<float>(400.0 + g(rng));
  return d;
}
void block(Image<float>& d, int x0, int y0, int side, float z) {
  for (int y = y0; y < y0 + side; ++y)
    for (int x = x0; x < x0 + side; ++x) d(x, y) = z;
}

TEST(Specks, A_floating_speck_goes_and_a_small_object_of_the_same_size_stays) {
  for (const double sigma : {0.0, 0.3, 1.2}) {
    Image<float> d = floor_frame(sigma, 7);
    block(d, 40, 40, 5, 250.0f);   // junk: 150 mm in front of the floor, 3 mm wide (ratio ~72)
    block(d, 120, 40, 5, 390.0f);  // a real 10 mm tall part of the same 25 px (ratio ~3)
    block(d, 60, 90, 20, 250.0f);  // a large near object: 400 px, more than speck_max_px
    block(d, 0, 140, 3, 200.0f);   // junk at the image border: 9 px
    SpeckScratch s;
    const SpeckFilter f = find_specks(d, camera(), 100, 20.0, 2.0 + 3 * sigma, s);
    EXPECT_EQ(f.islands, 2) << "sigma " << sigma;
    EXPECT_EQ(f.pixels, 25 + 9) << "sigma " << sigma;
    ASSERT_EQ(s.removed.size(), 34u);
    EXPECT_EQ(s.removed.front(), 40 * kW + 40);  // raster order of the regions
    // Off: nothing.
    EXPECT_EQ(find_specks(d, camera(), 0, 20.0, 2.0, s).islands, 0);
    EXPECT_TRUE(s.removed.empty());
    // A stricter aspect keeps the 150 mm speck (its step is ~72 of its widths).
    EXPECT_EQ(find_specks(d, camera(), 100, 80.0, 2.0 + 3 * sigma, s).islands, 1);  // the border one: 200 mm / 1 mm
  }
}

TEST(Specks, The_pipeline_plans_on_the_frame_without_them_and_records_what_it_removed) {
  Image<float> d = floor_frame(0.3, 11);
  block(d, 40, 40, 5, 250.0f);
  block(d, 120, 40, 5, 390.0f);
  PipelineConfig config;
  config.segmentation.workspace_auto = false;
  const GripperDescription vacuum = load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/vacuum.json");
  const PipelineResult r = run_pipeline(d, camera(), vacuum, config);
  EXPECT_EQ(r.specks.islands, 1);
  EXPECT_EQ(r.specks.pixels, 25);
  EXPECT_EQ(r.specks.max_px, 100);
  EXPECT_EQ(r.height_map.valid(42, 42), 0);   // the speck: unmeasured
  EXPECT_EQ(r.height_map.valid(122, 42), 1);  // the part: measured, ~10 mm high
  EXPECT_NEAR(r.height_map.height(122, 42), 10.0, 1.5);
  EXPECT_EQ(r.height_map.valid_count, kW * kH - 25);
  const nlohmann::json j = result_to_json(r, camera(), vacuum, config, {});
  EXPECT_EQ(j.at("specks").at("pixels_removed"), 25);
  EXPECT_EQ(j.at("specks").at("islands"), 1);
  EXPECT_EQ(j.at("config").at("depth").at("speck_max_px"), 100);
  // Without the filter the speck is the highest thing in the frame.
  config.depth.speck_max_px = 0;
  const PipelineResult off = run_pipeline(d, camera(), vacuum, config);
  EXPECT_EQ(off.specks.islands, 0);
  EXPECT_EQ(off.height_map.valid(42, 42), 1);
  EXPECT_EQ(off.height_map.valid_count, kW * kH);
}

TEST(Specks, Bad_values_name_their_flag) {
  PipelineConfig c;
  c.depth.speck_max_px = -1;
  EXPECT_THROW(validate(c), Error);
  c = PipelineConfig{};
  c.depth.speck_min_aspect = 0.0;
  EXPECT_THROW(validate(c), Error);
}

// The real ARC 2017 tote frame: islands of 4-73 px stand 27-540 mm in front of all around them, and
// some gave two-finger grasps contact (eq. 8 counts every measured pixel at least h high in the
// contact region). With the filter they are unmeasured and no grasp takes contact from them.
TEST(Specks, Arc_tote_two_finger_grasps_take_no_contact_from_specks) {
  const std::string dir = std::string(FGE_SHARED_DATA_DIR) + "/real/arc_suction_tote";
  if (!std::filesystem::exists(dir + "/test-image.depth.png")) GTEST_SKIP() << "shared data not present";
  const CameraIntrinsics cam = load_camera(dir + "/test-camera-intrinsics.txt");
  DepthInputConfig dc;
  dc.depth_scale = 0.1;
  const Image<float> depth = load_depth(dir + "/test-image.depth.png", cam, dc);
  const GripperDescription gripper = load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
  PipelineConfig config;
  const PipelineResult r = run_pipeline(depth, cam, gripper, config);
  EXPECT_GE(r.specks.islands, 10);
  EXPECT_LE(r.specks.pixels, 600);
  // The specks' pixels, as the pipeline found them.
  SpeckScratch scratch;
  const SpeckFilter again = find_specks(depth, cam, config.depth.speck_max_px, config.depth.speck_min_aspect,
                                        r.specks.continuity_mm, scratch);
  EXPECT_EQ(again.pixels, r.specks.pixels);
  Image<std::uint8_t> speck(depth.width(), depth.height());
  for (int i : scratch.removed) speck.data()[i] = 1;
  EXPECT_EQ(speck(370, 450), 1);  // 4 px at 127 mm in a 583 mm ring
  EXPECT_EQ(speck(316, 428), 1);  // 21 px at 318 mm in 609
  EXPECT_EQ(speck(338, 455), 1);  // ~40 px at 182-191 mm in 605 (beside one junk pixel at 225 mm)
  EXPECT_EQ(speck(200, 200), 0);
  for (int i : scratch.removed) EXPECT_EQ(r.height_map.valid.data()[i], 0);
  // Grasps whose contact region (the contact mask at the grasp: measured pixels at least h high)
  // holds a speck pixel.
  auto from_specks = [&](const PipelineResult& p) {
    int n = 0;
    for (const Grasp& g : p.grasps) {
      const kernels::Mask& m = p.gripper.contact.at(g.orientation);
      const float h = static_cast<float>(p.segmentation.candidates.at(g.candidate).surface_height_mm);
      int specks = 0;
      for (int v = 0; v < m.height(); ++v)
        for (int u = 0; u < m.width(); ++u) {
          const int x = g.x + u - m.width() / 2, y = g.y + v - m.height() / 2;
          if (m(u, v) && x >= 0 && y >= 0 && x < depth.width() && y < depth.height() && p.height_map.valid(x, y) &&
              p.height_map.height(x, y) >= h)
            specks += speck(x, y);
        }
      n += specks > 0;
    }
    return n;
  };
  ASSERT_GE(r.grasps.size(), 1u);
  EXPECT_EQ(from_specks(r), 0);
  config.depth.speck_max_px = 0;  // the defect, without the filter
  EXPECT_GE(from_specks(run_pipeline(depth, cam, gripper, config)), 1);
}

}  // namespace
}  // namespace fge::pipeline
