// Whole-pipeline scenes whose answer is known by geometry (issue 2): a box on a floor, two boxes
// with a gap narrower than a finger, a sloped block beside a lying cylinder, and an asymmetric
// mask pair that pins down the sign of theta.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <string>
#include <vector>

#include "fge/pipeline.h"

namespace fge::pipeline {
namespace {

using Kind = SyntheticObject::Kind;

SyntheticScene small_scene(std::vector<SyntheticObject> objects) {
  SyntheticScene s;
  s.camera = default_camera();
  s.camera.width = 240;
  s.camera.height = 200;
  s.camera.cx = 119.5;
  s.camera.cy = 99.5;
  s.floor_depth_mm = 350.0;
  s.objects = std::move(objects);
  return s;
}

GripperDescription two_finger() {
  return two_finger_gripper({.opening_mm = 24, .finger_width_mm = 10, .finger_thickness_mm = 5}, 8, "two_finger");
}

GripperDescription vacuum() { return vacuum_gripper({.pad_diameter_mm = 8}, "vacuum"); }

PipelineResult run(const SyntheticScene& s, const GripperDescription& g, int orientations = 8) {
  PipelineConfig config;
  config.graspability.orientations = orientations;
  config.graspability.kernel = "naive";
  config.working_distance_mm = s.floor_depth_mm;
  config.height_map.reference_depth_mm = s.floor_depth_mm;
  return run_pipeline(render_depth(s), s.camera, g, config);
}

// Pixel of a floor point (sensor x, y at the object's top height).
Eigen::Vector2d pixel_of(const SyntheticScene& s, double X, double Y, double height) {
  const double z = s.floor_depth_mm - height;
  return {s.camera.cx + X * s.camera.fx / z, s.camera.cy + Y * s.camera.fy / z};
}

double angle_mod_pi(double a) {
  a = std::fmod(a, std::numbers::pi);
  return a < 0 ? a + std::numbers::pi : a;
}

class OneBox : public ::testing::TestWithParam<int> {};

TEST_P(OneBox, Two_finger_grasps_the_centre_across_the_short_side) {
  // A 40 x 12 x 10 mm box whose long axis points at phi; its short side points at phi + pi/2.
  // At the centre only the aligned orientation is free: with 30 mm wide finger pads, 22.5 degrees
  // off, the box's long edge reaches 12.7 mm > 12 mm along the closing axis inside a pad. Across
  // the short side the graspable set is symmetric about the box's axis, so the peak lies on it
  // (1 px). Along the axis the set is longer than the Gaussian's window (sigma 0.3 x 24 mm): its
  // scores form a plateau, and the pixel staircase of a box between the axes moves the peak by up
  // to 4.4 px (2.6 mm) along it -- harmless with 30 mm pads on a 40 mm box. (At the old 2 px the
  // plateau was exactly 1 and the tie rule took the centroid; the score now is below 1.)
  const int k = GetParam();
  const double phi = std::numbers::pi * k / 8;
  const SyntheticScene s = small_scene({{Kind::box, 3, -2, 40, 12, 10, 0, phi}});
  const GripperDescription wide =
      two_finger_gripper({.opening_mm = 24, .finger_width_mm = 30, .finger_thickness_mm = 5}, 8, "wide_two_finger");
  const PipelineResult r = run(s, wide);
  ASSERT_EQ(r.segmentation.candidates.size(), 1u);
  ASSERT_FALSE(r.grasps.empty());
  const Grasp& g = r.grasps.front();
  const Eigen::Vector2d centre = pixel_of(s, 3, -2, 10);
  const Eigen::Vector2d along_axis(std::cos(phi), -std::sin(phi)), across_axis(std::sin(phi), std::cos(phi));
  const Eigen::Vector2d off_px = Eigen::Vector2d(g.x, g.y) - centre;
  EXPECT_LE(std::abs(off_px.dot(across_axis)), 1.0);
  EXPECT_LE(std::abs(off_px.dot(along_axis)), 5.0);
  EXPECT_NEAR(angle_mod_pi(g.theta), angle_mod_pi(phi + std::numbers::pi / 2), 1e-9) << "orientation " << g.orientation;
  EXPECT_GT(g.score, 0.0);
  // The pose: the box top, lowered by d (never into the floor).
  EXPECT_NEAR(g.depth_mm, 340.0, 0.05);
  EXPECT_NEAR(g.pose.world_mm.z(), 340.0 + 8.0, 0.05);
  const Eigen::Vector2d off_mm(g.pose.sensor_mm.x() - 3.0, g.pose.sensor_mm.y() + 2.0);
  EXPECT_LE(std::abs(off_mm.dot(across_axis)), 0.6);
  EXPECT_LE(std::abs(off_mm.dot(along_axis)), 3.0);
}

INSTANTIATE_TEST_SUITE_P(Angles, OneBox, ::testing::Values(0, 2, 3, 4, 7));

TEST(Scenes, Pad_grasp_depth_ignores_what_stands_above_the_candidates_top) {
  // A pad's Z_s is the face under it (a two-finger gripper's is the surface height h, below).
  // A 24 x 24 px plateau 20 mm up (depth 330 mm) on a floor at 350 mm, with a 2 x 3 px speck of
  // near-range junk (150 mm: a real sensor's outliers, the ARC frame has them) on it. The speck
  // is its own tiny region, not a candidate; the plateau is. Six of the nine contact pixels of a
  // 3 x 3 contact region over the speck are junk: their median would put Z_s at 150 mm, 180 mm
  // above the plateau. Z_s is the plateau's 330 mm.
  Image<float> depth(64, 64, 350.0f);
  for (int y = 20; y < 44; ++y)
    for (int x = 20; x < 44; ++x) depth(x, y) = 330.0f;
  for (int y = 30; y < 32; ++y)
    for (int x = 30; x < 33; ++x) depth(x, y) = 150.0f;
  const HeightMap map = make_height_map(depth, {});
  SegmentationConfig config;
  config.min_area_px = 20;
  const Segmentation seg = segment(map, config, {}, 0.6);
  ASSERT_EQ(seg.candidates.size(), 1u);
  const Candidate& plateau = seg.candidates.front();
  EXPECT_NEAR(plateau.surface_height_mm, 20.0, 1e-4);
  EXPECT_NEAR(plateau.top_height_mm, 20.0 + seg.edge_threshold_mm, 1e-4);
  const GripperModel pad = build_gripper_model(vacuum(), 0.6, 1);
  const kernels::Mask contact(3, 3, 1);
  const GraspDepth z = grasp_depth(depth, map, plateau, pad, contact, 31, 31);
  EXPECT_EQ(z.source, "contact region");
  EXPECT_FLOAT_EQ(z.depth_mm, 330.0);
  // Only junk under the mask: no contact pixel of the candidate, so its fitted surface.
  const kernels::Mask one(1, 1, 1);
  const GraspDepth speck = grasp_depth(depth, map, plateau, pad, one, 31, 30);
  EXPECT_EQ(speck.source, "surface fit");
  EXPECT_NEAR(speck.depth_mm, 330.0, 1e-3);
}

TEST(Scenes, Two_finger_grasp_depth_is_the_surface_height_not_the_floor_seen_through_a_hole) {
  // A square frame (a nut seen from above): 30 x 30 mm outside, 6 mm walls, 8 mm high, an
  // 18 x 18 mm hole in the middle. The fingers (40 mm opening) close across it; the tie rule puts
  // the gap's centre at the centroid, over the hole, where the sensor sees the floor (350 mm).
  // The pose starts from the frame's top (342 mm), the depth of its surface height h = 8 mm, and
  // goes d_eff = h - floor clearance = 6 mm below it: the fingertips end 2 mm above the floor.
  // Taking the depth of the gap's centre pixel would put them 6 mm into the floor.
  const SyntheticScene s = small_scene({{Kind::box, 0, -12, 30, 6, 8, 0, 0},
                                        {Kind::box, 0, 12, 30, 6, 8, 0, 0},
                                        {Kind::box, -12, 0, 30, 6, 8, 0, std::numbers::pi / 2},
                                        {Kind::box, 12, 0, 30, 6, 8, 0, std::numbers::pi / 2}});
  const GripperDescription wide =
      two_finger_gripper({.opening_mm = 40, .finger_width_mm = 10, .finger_thickness_mm = 5}, 8, "wide_two_finger");
  const PipelineResult r = run(s, wide);
  ASSERT_EQ(r.segmentation.candidates.size(), 1u);
  ASSERT_FALSE(r.grasps.empty());
  const Grasp& g = r.grasps.front();
  const Eigen::Vector2d centre = pixel_of(s, 0, 0, 8);
  ASSERT_NEAR(g.x, centre.x(), 2.0);
  ASSERT_NEAR(g.y, centre.y(), 2.0);
  EXPECT_EQ(r.height_map.valid(g.x, g.y), 1);
  EXPECT_LT(r.height_map.height(g.x, g.y), 1.0f) << "the gap's centre should look at the floor";
  EXPECT_NEAR(g.depth_below_surface_mm, 6.0, 1e-9);
  EXPECT_NEAR(g.depth_mm, 342.0, 0.05) << g.depth_source;
  EXPECT_EQ(g.depth_source, "surface height");
  EXPECT_NEAR(g.pose.world_mm.z(), 348.0, 0.05);
  EXPECT_NEAR(g.pose.sensor_mm.x(), 0.0, 0.6);
  EXPECT_NEAR(g.pose.sensor_mm.y(), 0.0, 0.6);
  // Every ranked grasp keeps its fingertips at or above the level the collision check cleared.
  for (const Grasp& other : r.grasps) {
    const double checked = r.segmentation.candidates.at(other.candidate).surface_height_mm - other.depth_below_surface_mm;
    EXPECT_LE(other.pose.world_mm.z(), 350.0 - checked + 1e-3) << "rank " << other.rank;
  }
}

TEST(Scenes, Two_finger_tips_reach_the_cleared_level_under_a_thin_part_leaning_through_the_gap) {
  // A 1 mm strip leaning on something, as the sensor sees it: a ramp 10 mm wide rising from 1.8 mm
  // to 7 mm over 40 mm. Its candidate's surface height h is its lowest point (about 1.8 mm), so
  // d_eff = clamp(h - 2, 0, 8) = 0 and the collision counts cleared the finger footprints down to
  // h. The fingertips go there, at h - d_eff: below the strip's underside (1 mm under the ramp's
  // surface) wherever the fingers close on it. Starting from the contact region's median depth
  // (the rule before) left them at the ramp's height at the grasp, about 4.4 mm up, above the strip
  // itself: the judge's "the fingers closed on nothing" on 28 of 30 strips and hooks.
  const double phi = 0.3;
  const SyntheticScene s = small_scene({{Kind::wedge, 2, -3, 40, 10, 1.8, 7.0, phi}});
  const PipelineResult r = run(s, two_finger());
  ASSERT_EQ(r.segmentation.candidates.size(), 1u);
  ASSERT_FALSE(r.grasps.empty());
  const Candidate& strip = r.segmentation.candidates.front();
  ASSERT_NEAR(strip.surface_height_mm, 1.8, 0.3);
  for (const Grasp& g : r.grasps) {
    EXPECT_NEAR(g.depth_below_surface_mm, 0.0, 1e-12);
    EXPECT_EQ(g.depth_source, "surface height");
    const double tips = s.floor_depth_mm - g.pose.world_mm.z();  // fingertip height above the floor
    EXPECT_NEAR(tips, strip.surface_height_mm - g.depth_below_surface_mm, 0.01) << "rank " << g.rank;
    // The ramp's surface under the grasp point, from the scene's geometry.
    const double surface = s.objects.front().surface_height(g.pose.sensor_mm.x(), g.pose.sensor_mm.y());
    ASSERT_GT(surface, 0.0) << "the grasp is over the ramp";
    EXPECT_LT(tips, surface - 1.0) << "rank " << g.rank << ": the tips must pass below a 1 mm strip's underside";
  }
}

TEST(Scenes, Vacuum_grasps_the_top_face_of_one_box) {
  const SyntheticScene s = small_scene({{Kind::box, -4, 3, 30, 20, 12, 0, 0.4}});
  const PipelineResult r = run(s, vacuum(), 1);
  ASSERT_EQ(r.grasps.size(), 1u);
  const Grasp& g = r.grasps.front();
  // The peak of the smoothed full-pad set: within 2 px of the face's centre (the box test's
  // tolerance). At 0.4 rad the set's pixel staircase is not symmetric, and with sigma 0.3 pad
  // diameters (2.4 mm, 4 px) the score no longer saturates at 1 to let the tie rule centre it.
  const Eigen::Vector2d centre = pixel_of(s, -4, 3, 12);
  EXPECT_LE(std::hypot(g.x - centre.x(), g.y - centre.y()), 2.0);
  EXPECT_NEAR(g.depth_mm, 338.0, 0.05);
  EXPECT_NEAR(g.pose.world_mm.z(), 338.0, 0.05);  // d = 0 for a pad
  EXPECT_GT(g.score, 0.9);
}

TEST(Scenes, No_two_finger_grasp_in_a_gap_narrower_than_a_finger) {
  // Two 30 x 30 x 10 mm blocks 3 mm apart (a finger is 5 mm thick), at the image centre.
  const SyntheticScene s = small_scene({{Kind::box, -16.5, 0, 30, 30, 10, 0, 0}, {Kind::box, 16.5, 0, 30, 30, 10, 0, 0}});
  const PipelineResult r = run(s, two_finger());
  ASSERT_EQ(r.segmentation.candidates.size(), 2u);
  // The blocks are wider than the opening, so nothing can be grasped across them; and the
  // fingers can never stand in the gap between them.
  const double gap_left = pixel_of(s, -1.5, 0, 10).x(), gap_right = pixel_of(s, 1.5, 0, 10).x();
  for (const CandidateGrasp& c : r.candidates) {
    if (c.graspable.empty()) continue;
    for (int y = 0; y < c.roi.height; ++y)
      for (int x = 0; x < c.roi.width; ++x)
        if (c.graspable(x, y)) {
          const int px = c.roi.x + x, py = c.roi.y + y;
          const bool in_gap = px > gap_left && px < gap_right && std::abs(py - 99.5) < 20;
          EXPECT_FALSE(in_gap) << "graspable inside the gap at " << px << "," << py;
        }
  }
  for (const Grasp& g : r.grasps) EXPECT_FALSE(g.x > gap_left - 2 && g.x < gap_right + 2 && std::abs(g.y - 99.5) < 20);
}

TEST(Scenes, Vacuum_prefers_the_flat_sloped_face_to_a_cylinder) {
  // A wedge rising from 6 to 14 mm over 40 mm (11 degrees, planar) beside a lying 16 mm pin
  // whose top is higher (16 mm) but curved.
  const SyntheticScene s = small_scene({{Kind::wedge, -28, 0, 40, 24, 6, 14, 0}, {Kind::cylinder, 22, 0, 40, 16, 0, 0, std::numbers::pi / 2}});
  const PipelineResult r = run(s, vacuum(), 1);
  ASSERT_EQ(r.segmentation.candidates.size(), 2u);
  // The pin is higher, so it is candidate 0; the pad still goes to the wedge.
  const Candidate& pin = r.segmentation.candidates[0];
  EXPECT_GT(pin.centroid.x(), 119.5);
  EXPECT_EQ(pin.fit, SurfaceFit::quadric);
  EXPECT_FALSE(r.candidates[0].found);
  EXPECT_FALSE(r.candidates[0].skipped.empty());
  ASSERT_FALSE(r.grasps.empty());
  EXPECT_EQ(r.grasps.front().candidate, 1);
  EXPECT_LT(r.grasps.front().x, 119.5);
  EXPECT_EQ(r.segmentation.candidates[1].fit, SurfaceFit::plane);
}

TEST(Scenes, Asymmetric_mask_pins_the_sign_of_theta) {
  // A contact region that is a 6 x 4 mm pad offset +9 mm along the gripper's x, no collision:
  // a vacuum-like asymmetric tool. On a single small box, the peak lies 9 mm from the box along
  // -(x axis of theta*): at theta = pi/2 (gripper x pointing up the image, -y) the anchor must be
  // *below* the box (larger y).
  GripperDescription g = mask_pair_gripper(
      {.contact_png = std::string(FGE_SOURCE_DIR) + "/tests/pipeline/data/offset_pad_contact.png", .collision_png = "", .mask_pitch_mm = 0.5},
      0, "offset_pad");
  g.period_rad = 2 * std::numbers::pi;
  const SyntheticScene s = small_scene({{Kind::box, 0, 0, 6, 6, 10, 0, 0}});
  PipelineConfig config;
  config.graspability.orientations = 4;  // 0, pi/2, pi, 3pi/2
  config.graspability.kernel = "naive";
  config.working_distance_mm = 340;
  config.height_map.reference_depth_mm = 350;
  config.segmentation.min_area_px = 20;
  const PipelineResult r = run_pipeline(render_depth(s), s.camera, g, config);
  ASSERT_FALSE(r.grasps.empty());
  // All four orientations reach the box; the tie rule (nearest the centroid) cannot separate them,
  // so the lowest index wins: theta = 0, anchor to the left of the box.
  const Grasp& best = r.grasps.front();
  EXPECT_EQ(best.orientation, 0);
  EXPECT_LT(best.x, 119.5 - 10);
  EXPECT_NEAR(best.y, 99.5, 1.5);
  // Restrict the search to below the box with a workspace: only theta = pi/2 reaches it from there.
  Image<std::uint8_t> ws(240, 200, 0);
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 240; ++x) ws(x, y) = (y > 106 || (std::abs(x - 119.5) < 6 && std::abs(y - 99.5) < 6)) ? 1 : 0;
  const PipelineResult below_only = run_pipeline(render_depth(s), s.camera, g, config, {}, ws);
  ASSERT_FALSE(below_only.grasps.empty());
  EXPECT_EQ(below_only.grasps.front().orientation, 1);
  EXPECT_NEAR(below_only.grasps.front().theta, std::numbers::pi / 2, 1e-12);
  EXPECT_GT(below_only.grasps.front().y, 99.5 + 10);
}

TEST(Scenes, Builtin_scene_gives_grasps_for_both_grippers) {
  const SyntheticScene s = builtin_scene();
  PipelineConfig config;
  config.graspability.kernel = "naive";
  const PipelineResult two = run_pipeline(render_depth(s), s.camera, two_finger(), config);
  EXPECT_GE(two.grasps.size(), 3u);
  const PipelineResult pad = run_pipeline(render_depth(s), s.camera, vacuum(), config);
  EXPECT_GE(pad.grasps.size(), 3u);
  for (std::size_t k = 1; k < two.grasps.size(); ++k) EXPECT_GE(two.grasps[k - 1].score, two.grasps[k].score);
}

// Issue 7: with the default configuration (nothing set but the gripper), a box on a floor with a
// two-finger gripper that fits across its short side is grasped at its centre (within 2 px),
// closing within half an orientation step of the short side, for box angles across the whole
// half-turn (every 7.5 degrees: on and between the N = 8 steps) and several box and gripper sizes.
// The old defaults (sigma 2 px, t_min alone) failed 42 of these 96 cases: the scores saturate and
// the tie rule took the lowest orientation, or a corner in the gap widened the graspable set.
TEST(Scenes, Default_configuration_grasps_a_box_at_its_centre_across_its_short_side) {
  struct Case {
    double length, width, height;                    // box, mm
    double opening, finger_width, finger_thickness;  // gripper, mm
  };
  const std::vector<Case> cases = {{40, 12, 10, 24, 10, 5},   // the shipped two-finger gripper
                                   {70, 20, 20, 45, 10, 5},   // issue 7's example
                                   {50, 16, 15, 30, 12, 6},
                                   {30, 10, 8, 20, 8, 4}};
  const PipelineConfig config;  // the defaults
  const int n = config.graspability.orientations;
  const double half_step = std::numbers::pi / n / 2;  // two-finger symmetry: period pi
  int runs = 0, failures = 0;
  double worst_px = 0, worst_deg = 0;
  for (const Case& c : cases) {
    const GripperDescription g = two_finger_gripper(
        {.opening_mm = c.opening, .finger_width_mm = c.finger_width, .finger_thickness_mm = c.finger_thickness}, 8,
        "box_test_two_finger");
    for (int a = 0; a < 24; ++a) {
      const double phi = std::numbers::pi * a / 24;
      SyntheticScene s = small_scene({{Kind::box, 4, -3, c.length, c.width, c.height, 0, phi}});
      s.camera.width = 320;
      s.camera.height = 260;
      s.camera.cx = 159.5;
      s.camera.cy = 129.5;
      const PipelineResult r = run_pipeline(render_depth(s), s.camera, g, config);
      ++runs;
      const std::string what = "box " + std::to_string(int(c.length)) + "x" + std::to_string(int(c.width)) + "x" +
                               std::to_string(int(c.height)) + " at " + std::to_string(a * 7.5) + " deg, opening " +
                               std::to_string(int(c.opening));
      if (r.grasps.empty()) {
        ADD_FAILURE() << what << ": no grasp (workspace " << r.workspace_source << ", "
                      << r.segmentation.candidates.size() << " candidates, the first "
                      << (r.segmentation.candidates.empty() ? 0 : r.segmentation.candidates[0].area_px) << " px)";
        ++failures;
        continue;
      }
      const Grasp& best = r.grasps.front();
      const Eigen::Vector2d centre = pixel_of(s, 4, -3, c.height);
      const double off_px = std::hypot(best.x - centre.x(), best.y - centre.y());
      // Angle between the closing direction and the short side, modulo the half-turn.
      double off = std::abs(angle_mod_pi(best.theta) - angle_mod_pi(phi + std::numbers::pi / 2));
      off = std::min(off, std::numbers::pi - off);
      worst_px = std::max(worst_px, off_px);
      worst_deg = std::max(worst_deg, off * 180 / std::numbers::pi);
      const bool ok = off_px <= 2.0 && off <= half_step + 1e-9;
      failures += ok ? 0 : 1;
      EXPECT_TRUE(ok) << what << ": grasp at (" << best.x << ", " << best.y << "), " << off_px
                      << " px from the centre, closing " << off * 180 / std::numbers::pi
                      << " deg off the short side (score " << best.score << ")";
    }
  }
  std::printf("box test: %d of %d cases fail; worst %.1f px from the centre, worst %.1f deg off the short side\n",
              failures, runs, worst_px, worst_deg);
}

// Issue 7: the default contact share (0.2) is a share of the gap or of the part's visible face,
// whichever is smaller. A 6 x 6 mm block (about 100 px) is smaller than a fifth of the shipped
// gripper's 24 x 10 mm gap (about 130 px): taken as a share of the gap alone, no pose of a lone
// small part could ever reach it (fge eval: nut single picks fell from 67 % to 17 %, the planner
// closing between two nuts instead). Now the block alone is grasped at its centre.
TEST(Scenes, Default_contact_share_grasps_a_part_smaller_than_that_share_of_the_gap) {
  const SyntheticScene s = small_scene({{Kind::box, 2, 1, 6, 6, 5, 0, 0.3}});
  PipelineConfig config;  // the defaults
  config.working_distance_mm = s.floor_depth_mm;
  config.height_map.reference_depth_mm = s.floor_depth_mm;
  const PipelineResult r = run_pipeline(render_depth(s), s.camera, two_finger(), config);
  ASSERT_EQ(r.segmentation.candidates.size(), 1u);
  const Candidate& block = r.segmentation.candidates.front();
  const CandidateSearch search = candidate_search(block, r.gripper, {s.camera.width, s.camera.height}, config.graspability);
  for (int i = 0; i < r.gripper.orientations(); ++i) {
    ASSERT_LT(block.area_px, config.graspability.contact_min_share * r.gripper.contact_area[i]) << "not a small part";
    EXPECT_EQ(search.contact_threshold[i], static_cast<int>(std::ceil(config.graspability.contact_min_share * block.area_px)));
  }
  ASSERT_FALSE(r.grasps.empty()) << "a lone part smaller than the share of the gap must be graspable";
  const Eigen::Vector2d centre = pixel_of(s, 2, 1, 5);
  EXPECT_LE(std::hypot(r.grasps.front().x - centre.x(), r.grasps.front().y - centre.y()), 2.0);
}

}  // namespace
}  // namespace fge::pipeline
