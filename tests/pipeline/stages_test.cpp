// Each pipeline stage on its own: height map, segmentation, thresholds (eq. 8-9), the Gaussian
// (eq. 12), the tie rule, and the pose formula (eq. 2-7, 15) with a non-identity calibration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/pipeline/grippers/vacuum.h"
#include "fge/pipeline/pipeline.h"
#include "fge/pipeline/synthetic_scene.h"

namespace fge::pipeline {
namespace {


HeightMap flat_map(int w, int h, float height) {
  HeightMap m;
  m.height.reset(w, h, height);
  m.valid.reset(w, h, 1);
  m.valid_count = w * h;
  m.reference_depth_mm = 350;
  return m;
}

TEST(HeightMap, Is_reference_minus_depth_with_an_explicit_invalid_mask) {
  Image<float> depth(4, 2, 340.0f);
  depth(1, 0) = 0.0f;
  depth(2, 0) = std::nanf("");
  depth(3, 1) = 350.0f;
  HeightMapConfig c;
  c.reference_depth_mm = 350;
  const HeightMap m = make_height_map(depth, c);
  EXPECT_EQ(m.valid(1, 0), 0);
  EXPECT_EQ(m.valid(2, 0), 0);
  EXPECT_EQ(m.valid_count, 6);
  EXPECT_FLOAT_EQ(m.height(0, 0), 10.0f);
  EXPECT_FLOAT_EQ(m.height(3, 1), 0.0f);
  // Estimated reference: the 99th percentile of valid depth by fge::quantile (linear
  // interpolation, as numpy): of {340 x 5, 350} that is 340 + 0.95 * 10; the 4 mm band below it
  // holds no value, so no refinement. The 100th percentile is the far pixel itself.
  const HeightMap e = make_height_map(depth, {});
  EXPECT_DOUBLE_EQ(e.reference_depth_mm, 349.5);
  HeightMapConfig top;
  top.reference_percentile = 100;
  EXPECT_DOUBLE_EQ(make_height_map(depth, top).reference_depth_mm, 350.0);
  Image<float> none(3, 3, 0.0f);
  EXPECT_THROW(make_height_map(none, {}), Error);
  HeightMapConfig bad;
  bad.reference_percentile = 120;
  EXPECT_THROW(make_height_map(depth, bad), Error);
}

TEST(HeightMap, A_background_frame_measures_heights_from_a_sloped_floor) {
  // A floor sloping 40 mm across the image (a tilted camera) with a 10 mm block on it.
  Image<float> background(200, 100), depth(200, 100);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 200; ++x) {
      background(x, y) = 330.0f + 0.2f * x;
      depth(x, y) = background(x, y) - ((x >= 90 && x < 110 && y >= 40 && y < 60) ? 10.0f : 0.0f);
    }
  background(5, 5) = 0.0f;  // no background measurement: the reference plane serves there
  HeightMapConfig c;
  c.reference_depth_mm = 370;
  c.background = std::make_shared<const Image<float>>(background);
  const HeightMap m = make_height_map(depth, c);
  EXPECT_FLOAT_EQ(m.height(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(m.height(199, 99), 0.0f);
  EXPECT_NEAR(m.height(100, 50), 10.0f, 1e-4);
  EXPECT_NEAR(m.height(5, 5), 370.0f - depth(5, 5), 1e-4);
  SegmentationConfig sc;
  sc.min_area_px = 20;
  const Segmentation seg = segment(m, sc, {}, 0.5);
  ASSERT_EQ(seg.candidates.size(), 1u);  // the floor is no candidate, however it slopes
  EXPECT_NEAR(seg.candidates[0].mean_height_mm, 10.0, 1e-3);
  Image<float> small(20, 10, 300.0f);
  c.background = std::make_shared<const Image<float>>(small);
  EXPECT_THROW(make_height_map(depth, c), Error);
}

TEST(Segmentation, Separates_objects_drops_the_floor_and_keeps_the_k_highest) {
  SyntheticScene s;
  s.camera = default_camera();
  using K = SyntheticObject::Kind;
  s.objects = {{K::box, -60, 0, 30, 20, 5, 0, 0}, {K::box, 0, 0, 30, 20, 15, 0, 0}, {K::box, 60, 0, 30, 20, 10, 0, 0}};
  HeightMapConfig hc;
  hc.reference_depth_mm = 350;
  const HeightMap map = make_height_map(render_depth(s), hc);
  SegmentationConfig c;
  Segmentation seg = segment(map, c, {}, 0.58);
  ASSERT_EQ(seg.candidates.size(), 3u);
  EXPECT_NEAR(seg.candidates[0].mean_height_mm, 15, 1e-3);
  EXPECT_NEAR(seg.candidates[1].mean_height_mm, 10, 1e-3);
  EXPECT_NEAR(seg.candidates[2].mean_height_mm, 5, 1e-3);
  EXPECT_NEAR(seg.candidates[0].surface_height_mm, 15, 1e-3);
  EXPECT_NEAR(seg.candidates[0].centroid.x(), 319.5, 0.6);
  EXPECT_EQ(seg.candidates[0].fit, SurfaceFit::plane);
  EXPECT_LT(seg.candidates[0].plane_rms_mm, 1e-3);
  c.max_candidates = 2;
  seg = segment(map, c, {}, 0.58);
  EXPECT_EQ(seg.candidates.size(), 2u);
  // A workspace rectangle over the right half keeps only the right box.
  c.workspace = {380, 0, 260, 480};
  seg = segment(map, c, {}, 0.58);
  ASSERT_EQ(seg.candidates.size(), 1u);
  EXPECT_NEAR(seg.candidates[0].mean_height_mm, 10, 1e-3);
  c.workspace = {600, 0, 100, 10};  // leaves the image
  EXPECT_THROW(segment(map, c, {}, 0.58), Error);
  c.workspace = {};
  Image<std::uint8_t> wrong_size(10, 10, 1);
  EXPECT_THROW(segment(map, c, wrong_size, 0.58), Error);
  c.edge_threshold_mm = 0;
  EXPECT_THROW(segment(map, c, {}, 0.58), Error);
}

TEST(Segmentation, A_lower_percentile_surface_height_ignores_outliers) {
  HeightMap map = flat_map(60, 60, 0.0f);
  for (int y = 10; y < 50; ++y)
    for (int x = 10; x < 50; ++x) map.height(x, y) = 10.0f;
  map.height(30, 30) = 9.5f;  // one low pixel, within tau of its neighbours
  SegmentationConfig c;
  c.min_height_mm = 1;
  Segmentation seg = segment(map, c, {}, 0.5);
  ASSERT_EQ(seg.candidates.size(), 1u);
  EXPECT_FLOAT_EQ(seg.candidates[0].surface_height_mm, 9.5f);
  c.surface_percentile = 5;
  seg = segment(map, c, {}, 0.5);
  EXPECT_FLOAT_EQ(seg.candidates[0].surface_height_mm, 10.0f);
}

// Issue 7: a thin part leaning on another joins the floor through its low end, where the step is
// below tau. The floor band (min_height_mm) is cut out pixel by pixel, so the part above it is a
// candidate of its own; before, the whole region (floor and part) had a mean height near 0 and
// was dropped as floor (fge eval: 18-25 of 30 strip attempts "no candidate segment").
TEST(Segmentation, A_part_joined_to_the_floor_by_a_gentle_slope_is_a_candidate) {
  HeightMap map = flat_map(80, 60, 0.0f);
  for (int y = 20; y < 32; ++y)
    for (int x = 10; x < 60; ++x) map.height(x, y) = 0.85f + 0.1f * static_cast<float>(x - 10);  // 0.85 .. 5.75 mm
  SegmentationConfig c;
  c.edge_threshold_mm = 2.0;
  const Segmentation seg = segment(map, c, {}, 0.5);
  ASSERT_EQ(seg.candidates.size(), 1u) << "the floor is no candidate, the ramp above the floor band is one";
  const Candidate& ramp = seg.candidates.front();
  EXPECT_GE(ramp.surface_height_mm, c.min_height_mm);
  EXPECT_EQ(ramp.bounds.y, 20);
  EXPECT_EQ(ramp.bounds.height, 12);
  EXPECT_EQ(ramp.bounds.x, 17);  // the first column at or above 1.5 mm (0.85 + 0.7)
  EXPECT_EQ(ramp.bounds.right(), 59);  // the high end's column steps 5.75 mm down to the floor: an edge
  // Columns 17..58; where the ramp is more than tau above the floor (x >= 22) its two side rows are edges.
  EXPECT_EQ(ramp.area_px, 5 * 12 + 37 * 10);
}

TEST(Thresholds, Contact_and_collision_follow_eq_8_9_and_the_invalid_rule) {
  HeightMap map = flat_map(5, 1, 0.0f);
  const float heights[5] = {10.0f, 9.99f, 6.0f, 5.0f, 0.0f};
  for (int x = 0; x < 5; ++x) map.height(x, 0) = heights[x];
  map.valid(4, 0) = 0;
  Image<std::uint8_t> contact(5, 1, 7), collision(5, 1, 7);
  threshold_contact(map, 10.0, {0, 0, 4, 1}, contact);  // window leaves pixel 4 untouched
  EXPECT_EQ(contact(0, 0), 1);
  EXPECT_EQ(contact(1, 0), 0);
  EXPECT_EQ(contact(4, 0), 7);
  threshold_contact(map, 10.0, {0, 0, 5, 1}, contact);
  EXPECT_EQ(contact(4, 0), 0);  // invalid: never contact
  threshold_collision(map, 6.0, true, 0, {0, 0, 5, 1}, collision);
  EXPECT_EQ(collision(0, 0), 1);
  EXPECT_EQ(collision(2, 0), 1);  // W >= h - d
  EXPECT_EQ(collision(3, 0), 0);
  EXPECT_EQ(collision(4, 0), 1);  // invalid: collision by default
  threshold_collision(map, 6.0, false, 0, {0, 0, 5, 1}, collision);
  EXPECT_EQ(collision(4, 0), 0);
}

// graspability.max_shadow_mm: a row's run of unmeasured pixels between two measured ones is an
// obstacle up to the straight line between their heights (a projector shadow's hidden surface lies
// below it); longer runs, and runs that reach the left or right border, at any height.
TEST(Thresholds, An_unmeasured_run_is_an_obstacle_up_to_the_line_between_its_ends) {
  // Row 0: 20 | - - - | 0 (the line: 15, 10, 5) | 7 | - - | (border). Row 1: 30 | 8 unmeasured | 30.
  HeightMap map = flat_map(10, 2, 0.0f);
  const float row0[10] = {20, 0, 0, 0, 0, 7, 0, 0, 0, 0};
  for (int x = 0; x < 10; ++x) map.height(x, 0) = row0[x];
  for (int x : {1, 2, 3, 7, 8, 9}) map.valid(x, 0) = 0;
  map.height(0, 1) = map.height(9, 1) = 30.0f;
  for (int x = 1; x < 9; ++x) map.valid(x, 1) = 0;
  Image<std::uint8_t> collision(10, 2, 7);
  auto row = [&](int y) {
    std::string s;
    for (int x = 0; x < 10; ++x) s += static_cast<char>('0' + collision(x, y));
    return s;
  };
  threshold_collision(map, 10.0, true, 8, {0, 0, 10, 2}, collision);
  EXPECT_EQ(row(0), "1110000111");  // 15, 10 collide, 5 does not; the run at the border does
  EXPECT_EQ(row(1), "1111111111");  // 8 px <= 8: the line at 30
  threshold_collision(map, 10.0, true, 7, {0, 0, 10, 2}, collision);
  EXPECT_EQ(row(1), "1111111111");  // 8 px > 7: at any height
  map.height(0, 1) = map.height(9, 1) = 9.0f;
  threshold_collision(map, 10.0, true, 8, {0, 0, 10, 2}, collision);
  EXPECT_EQ(row(1), "0000000000");
  threshold_collision(map, 10.0, true, 7, {0, 0, 10, 2}, collision);
  EXPECT_EQ(row(1), "0111111110");
  // A window that cuts the run: the run's ends lie outside it, pixels outside it stay as they were.
  collision = Image<std::uint8_t>(10, 2, 7);
  threshold_collision(map, 10.0, true, 8, {2, 0, 2, 1}, collision);
  EXPECT_EQ(row(0), "7710777777");
  // 0 px (max_shadow_mm 0), or invalid_is_collision false: the plain rule.
  threshold_collision(map, 10.0, true, 0, {0, 0, 10, 1}, collision);
  EXPECT_EQ(row(0), "1111000111");
  threshold_collision(map, 10.0, false, 8, {0, 0, 10, 1}, collision);
  EXPECT_EQ(row(0), "1000000000");
}

// eq. 12's g by its definition, in double: weights exp(-k^2 / (2 sigma^2)) for |k| <= ceil(3 sigma),
// normalised to sum 1, separable, zero outside the image.
Image<double> reference_gaussian(const Image<std::uint8_t>& b, double sigma) {
  const int r = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> w(2 * r + 1);
  double sum = 0;
  for (int k = -r; k <= r; ++k) sum += w[k + r] = std::exp(-k * k / (2 * sigma * sigma));
  for (double& v : w) v /= sum;
  Image<double> out(b.width(), b.height(), 0.0);
  for (int y = 0; y < b.height(); ++y)
    for (int x = 0; x < b.width(); ++x)
      for (int v = -r; v <= r; ++v)
        for (int u = -r; u <= r; ++u) {
          const int xx = x + u, yy = y + v;
          if (xx >= 0 && yy >= 0 && xx < b.width() && yy < b.height() && b(xx, yy)) out(x, y) += w[u + r] * w[v + r];
        }
  return out;
}

// 0/1 pixels, about a third set, from a fixed linear congruential sequence.
Image<std::uint8_t> speckle(int w, int h, std::uint32_t seed) {
  Image<std::uint8_t> b(w, h, 0);
  for (auto& p : b.pixels()) {
    seed = seed * 1664525u + 1013904223u;
    p = (seed >> 24) % 3 == 0 ? 1 : 0;
  }
  return b;
}

// The evaluator's one Gaussian (stages::GaussianSmoother), on both of its branches: the tap-pattern
// table (sigma <= 2 px, at most 13 taps) and the direct horizontal pass (sigma > 2 px).
TEST(Gaussian, The_pipelines_smoother_is_the_truncated_normalised_gaussian) {
  for (double sigma : {0.6, 1.5, 2.0, 2.1, 3.0, 5.5}) {
    SCOPED_TRACE("sigma " + std::to_string(sigma));
    const stages::GaussianSmoother g(sigma);
    EXPECT_EQ(g.radius(), static_cast<int>(std::ceil(3 * sigma)));
    EXPECT_EQ(g.uses_pattern_table(), sigma <= 2.0);
    const Image<std::uint8_t> b = speckle(53, 41, 7);
    Image<float> rows, out;
    g.smooth(b, rows, out);
    const Image<double> ref = reference_gaussian(b, sigma);
    ASSERT_EQ(out.size(), b.size());
    double worst = 0;
    for (int y = 0; y < b.height(); ++y)
      for (int x = 0; x < b.width(); ++x) worst = std::max(worst, std::abs(out(x, y) - ref(x, y)));
    EXPECT_LT(worst, 2e-6);
    // Table and direct pass: the same sums in the same order, so the same bits.
    const stages::GaussianSmoother direct(sigma, false);
    EXPECT_FALSE(direct.uses_pattern_table());
    Image<float> out_direct;
    direct.smooth(b, rows, out_direct);
    EXPECT_TRUE(out_direct == out);
  }
  // Normalised (interior of an all-ones image is 1), zero padded (a corner keeps about a quarter).
  const stages::GaussianSmoother g(3.0);
  Image<float> rows, out;
  g.smooth(Image<std::uint8_t>(61, 61, 1), rows, out);
  EXPECT_NEAR(out(30, 30), 1.0f, 1e-6);
  EXPECT_GT(out(0, 0), 0.25f);
  EXPECT_LT(out(0, 0), 0.5f);
  // sigma 0: no smoothing.
  Image<std::uint8_t> dot(9, 9, 0);
  dot(4, 4) = 1;
  stages::GaussianSmoother(0.0).smooth(dot, rows, out);
  EXPECT_EQ(out(4, 4), 1.0f);
  EXPECT_EQ(out(5, 4), 0.0f);
}

// What the evaluator scores is that Gaussian: with every map recorded, the chosen score is G_i at
// the peak bit for bit (the span-wise smoothing of the search equals the whole-map smoothing),
// G_i is the smoothed graspable map, and the fast path (no maps) finds the same grasp. sigma 3 px
// takes the direct branch, sigma 1.5 px the table.
TEST(Gaussian, The_evaluators_scores_are_the_smoothed_graspable_maps) {
  SyntheticScene s;
  s.camera = default_camera();
  s.camera.width = 200;
  s.camera.height = 160;
  s.camera.cx = 99.5;
  s.camera.cy = 79.5;
  using K = SyntheticObject::Kind;
  s.objects = {{K::box, 0, 0, 40, 14, 12, 0, 0.4}, {K::cylinder, 25, 20, 30, 10, 0, 0, -0.3}};
  for (double sigma : {3.0, 1.5}) {
    SCOPED_TRACE("sigma " + std::to_string(sigma));
    PipelineConfig config;
    config.graspability.gaussian_sigma = sigma;
    config.graspability.gaussian_sigma_unit = SigmaUnit::px;
    config.graspability.record_maps = true;
    const GripperDescription gripper = load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
    const PipelineResult r = run_pipeline(render_depth(s), s.camera, gripper, config);
    config.graspability.record_maps = false;
    const PipelineResult fast = run_pipeline(render_depth(s), s.camera, gripper, config);
    ASSERT_EQ(r.candidates.size(), fast.candidates.size());
    int found = 0;
    for (std::size_t k = 0; k < r.candidates.size(); ++k) {
      const CandidateGrasp& c = r.candidates[k];
      EXPECT_EQ(c.found, fast.candidates[k].found);
      EXPECT_EQ(c.score, fast.candidates[k].score);
      EXPECT_EQ(c.x, fast.candidates[k].x);
      EXPECT_EQ(c.orientation, fast.candidates[k].orientation);
      EXPECT_EQ(fast.candidates[k].maps, nullptr);
      ASSERT_NE(c.maps, nullptr);
      const CandidateMaps& m = *c.maps;
      for (std::size_t i = 0; i < m.graspability.size(); ++i) {
        const Image<double> ref = reference_gaussian(m.graspable[i], sigma);
        for (int y = 0; y < ref.height(); ++y)
          for (int x = 0; x < ref.width(); ++x)
            ASSERT_NEAR(m.graspability[i](x, y), ref(x, y), 2e-6) << "orientation " << i << " at " << x << "," << y;
      }
      if (!c.found) continue;
      ++found;
      EXPECT_EQ(static_cast<float>(c.score), m.graspability[c.orientation](c.x - c.roi.x, c.y - c.roi.y));
    }
    EXPECT_GE(found, 1);
  }
}

TEST(TieRule, Equal_peaks_resolve_to_the_one_nearest_the_centroid) {
  // A long flat bar: the pad is full along its whole length, every position scores 1. The chosen
  // peak is the bar's centre (its centroid), not the first position in scan order.
  HeightMap map = flat_map(160, 100, 0.0f);
  for (int y = 45; y < 56; ++y)
    for (int x = 20; x < 141; ++x) map.height(x, y) = 10.0f;
  SegmentationConfig sc;
  const Segmentation seg = segment(map, sc, {}, 0.5);
  ASSERT_EQ(seg.candidates.size(), 1u);
  const GripperDescription pad = vacuum_gripper({.pad_diameter_mm = 2.0});
  const GripperModel model = build_gripper_model(pad, 0.5, 1);
  GraspabilityConfig gc;
  gc.orientations = 1;
  gc.gaussian_sigma = 1.0;  // px: small against the bar, so its interior scores exactly 1
  gc.gaussian_sigma_unit = SigmaUnit::px;
  GraspabilityEvaluator evaluator(model, map.height.size(), gc);
  const auto results = evaluator.evaluate(map, seg);
  ASSERT_TRUE(results[0].found);
  EXPECT_EQ(results[0].x, 80);
  EXPECT_EQ(results[0].y, 50);
  // Without the tolerance, float noise could not move it either: every interior score is 1.
  EXPECT_NEAR(results[0].score, 1.0, 1e-6);
}

TEST(Pose, Follows_eq_15_and_eq_6_with_a_calibration) {
  CameraIntrinsics cam = default_camera();
  cam.fx = 600;
  cam.fy = 500;
  cam.cx = 320;
  cam.cy = 240;
  HandEyeCalibration cal;
  cal.R_sh = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cal.t_sh = {100, -50, 20};
  cal.theta_offset = 0.1;
  const GraspPose p = grasp_pose(380, 140, 0.3, 300, 8, cam, cal);
  EXPECT_NEAR(p.sensor_mm.x(), 60 * 300 / 600.0, 1e-12);
  EXPECT_NEAR(p.sensor_mm.y(), -100 * 300 / 500.0, 1e-12);
  EXPECT_NEAR(p.sensor_mm.z(), 300, 1e-12);
  // R_sh turns (30, -60, 300) into (60, 30, 300); then + t_sh + [0, 0, d].
  EXPECT_NEAR(p.world_mm.x(), 60 + 100, 1e-9);
  EXPECT_NEAR(p.world_mm.y(), 30 - 50, 1e-9);
  EXPECT_NEAR(p.world_mm.z(), 300 + 20 + 8, 1e-9);
  EXPECT_NEAR(p.yaw_rad, 0.4, 1e-12);
  // The closing axis (first column) is the image direction of theta + offset in the sensor
  // frame, (cos C, -sin C, 0), carried into the world by R_sh.
  const Eigen::Vector3d closing_sensor(std::cos(0.4), -std::sin(0.4), 0);
  EXPECT_TRUE(p.world_rotation.col(0).isApprox(cal.R_sh * closing_sensor, 1e-12));
  EXPECT_TRUE(p.world_rotation.col(2).isApprox(cal.R_sh * Eigen::Vector3d::UnitZ(), 1e-12));
}

TEST(Pose, Calibration_files_are_validated) {
  EXPECT_THROW(calibration_from_json(nlohmann::json::parse(R"({"R_sh": [[1,0,0],[0,1,0]]})"), "cal.json"), Error);
  EXPECT_THROW(calibration_from_json(nlohmann::json::parse(R"({"R_sh": [[2,0,0],[0,1,0],[0,0,1]]})"), "cal.json"), Error);
  EXPECT_THROW(calibration_from_json(nlohmann::json::parse(R"({"t_sh": [1, 2]})"), "cal.json"), Error);
  EXPECT_THROW(calibration_from_json(nlohmann::json::parse(R"({"theta_offset": "x"})"), "cal.json"), Error);
  EXPECT_THROW(load_calibration("/nonexistent/cal.json"), Error);
  const HandEyeCalibration c = calibration_from_json(nlohmann::json::parse(R"({"t_sh": [1, 2, 3]})"), "cal.json");
  EXPECT_EQ(c.t_sh, Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(c.R_sh.isIdentity());
}

TEST(Config, Json_overrides_defaults_and_rejects_unknown_sections) {
  PipelineConfig c;
  from_json(nlohmann::json::parse(R"({"graspability": {"orientations": 12, "kernel": "naive"}, "segmentation": {"max_candidates": 3}})"), c, "cfg.json");
  EXPECT_EQ(c.graspability.orientations, 12);
  EXPECT_EQ(c.segmentation.max_candidates, 3);
  EXPECT_EQ(c.segmentation.min_area_px, SegmentationConfig{}.min_area_px);
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"graspabilty": {}})"), c, "cfg.json"), Error);
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"graspability": {"orientations": "many"}})"), c, "cfg.json"), Error);
  // A misspelt key is an error, not a silently ignored setting.
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"graspability": {"orientatons": 4}})"), c, "cfg.json"), Error);
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"segmentation": {"tau": 4}})"), c, "cfg.json"), Error);
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"height_map": {"percentile": 4}})"), c, "cfg.json"), Error);
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"depth": {"scale": 4}})"), c, "cfg.json"), Error);
  EXPECT_THROW(load_pipeline_config("/nonexistent/cfg.json"), Error);
  // Round trip.
  PipelineConfig back;
  from_json(to_json(c), back, "round trip");
  EXPECT_EQ(to_json(back), to_json(c));
}

TEST(Pipeline, Rejects_nonsense_parameters) {
  const SyntheticScene s = builtin_scene();
  const Image<float> depth = render_depth(s);
  GripperDescription g = vacuum_gripper({.pad_diameter_mm = 10});
  PipelineConfig c;
  c.graspability.orientations = 0;
  EXPECT_THROW(run_pipeline(depth, s.camera, g, c), Error);
  c = {};
  c.graspability.kernel = "no-such-kernel";
  EXPECT_THROW(run_pipeline(depth, s.camera, g, c), Error);
  c = {};
  c.segmentation.max_candidates = 0;
  EXPECT_THROW(run_pipeline(depth, s.camera, g, c), Error);
  c = {};
  CameraIntrinsics wrong = s.camera;
  wrong.width = 320;
  EXPECT_THROW(run_pipeline(depth, wrong, g, c), Error);
  // A gripper whose masks are larger than the image.
  g = vacuum_gripper({.pad_diameter_mm = 400});
  EXPECT_THROW(run_pipeline(depth, s.camera, g, c), Error);
}

}  // namespace
}  // namespace fge::pipeline
