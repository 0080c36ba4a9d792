// The sensor model against geometry worked out by hand: depth of a plane, triangulation noise,
// projector shadows, quantisation, working range, grazing dropout, determinism, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <thread>

#include "fge/core/error.h"
#include "test_scenes.h"
#include "support/error_of.h"

namespace fge::sensor {
namespace {

using testing::box_on_floor;
using testing::floor_scene;
using testing::ideal_config;
using testing::place;

constexpr double kDegree = std::numbers::pi / 180.0;

// Projector column of a world point, computed here independently of the renderer.
double projector_column(const SensorConfig& config, const Eigen::Vector3d& world) {
  const Eigen::Vector3d p = config.projector.pose.inverse() * world;
  return config.projector.fx() * p.x() / p.z() + config.projector.cx();
}

// Triangulation theory: sigma_z = sigma_u / |du/dz| along the optical axis at depth z.
double predicted_depth_sigma(const SensorConfig& config, double z) {
  auto on_axis = [&](double depth) { return config.camera_pose * Eigen::Vector3d(0, 0, depth); };
  const double h = 1e-3;
  const double du_dz = (projector_column(config, on_axis(z + h)) - projector_column(config, on_axis(z - h))) / (2 * h);
  return config.noise.decoding_sigma_px / std::abs(du_dz);
}

// Mean and standard deviation of (depth - ideal) over valid pixels within `radius` of the centre.
std::pair<double, double> depth_error_stats(const Frame& frame, int radius, int* count = nullptr) {
  double sum = 0, sum2 = 0;
  int n = 0;
  const int cx = frame.camera.width / 2, cy = frame.camera.height / 2;
  for (int y = cy - radius; y < cy + radius; ++y)
    for (int x = cx - radius; x < cx + radius; ++x) {
      if (!frame.valid(x, y)) continue;
      const double e = frame.depth_mm(x, y) - frame.ideal_depth_mm(x, y);
      sum += e;
      sum2 += e * e;
      ++n;
    }
  if (count) *count = n;
  const double mean = sum / n;
  return {mean, std::sqrt(sum2 / n - mean * mean)};
}

TEST(Sensor, PlaneAtKnownDistanceGivesExactDepthWithoutNoise) {
  const Frame frame = render(floor_scene(), ideal_config(), 1);
  ASSERT_EQ(frame.depth_mm.width(), 640);
  ASSERT_EQ(frame.depth_mm.height(), 480);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      ASSERT_TRUE(frame.valid(x, y)) << x << "," << y;
      ASSERT_NEAR(frame.depth_mm(x, y), 350.0, 1e-3) << x << "," << y;
      ASSERT_NEAR(frame.ideal_depth_mm(x, y), 350.0, 1e-3);
      ASSERT_NEAR(frame.normal(x, y).z(), -1.0, 1e-5);  // camera frame: facing the camera
    }
  // 16-bit output at 0.1 mm: still exactly 350.
  SensorConfig quantised = ideal_config();
  quantised.quantisation = Quantisation::depth16;
  const Frame q = render(floor_scene(), quantised, 1);
  EXPECT_FLOAT_EQ(q.depth_mm(100, 100), 350.0f);
}

TEST(Sensor, PlaneNoiseMatchesTriangulationTheoryAndGrowsWithDistanceSquared) {
  double sigma_at[2];
  const double heights[2] = {300.0, 420.0};
  for (int i = 0; i < 2; ++i) {
    SensorConfig config = ideal_config();
    config.noise.enabled = true;
    config.camera_pose = SensorConfig::default_camera_pose(heights[i]);
    config.projector = SensorConfig::default_projector(heights[i], 60.0);
    int n = 0;
    const auto [mean, sigma] = depth_error_stats(render(floor_scene(), config, 42), 50, &n);
    ASSERT_GT(n, 9000);
    const double predicted = predicted_depth_sigma(config, heights[i]);
    EXPECT_NEAR(sigma, predicted, 0.05 * predicted) << "at " << heights[i] << " mm";
    EXPECT_NEAR(mean, 0.0, 4 * predicted / std::sqrt(n) + 1e-3);
    sigma_at[i] = sigma;
  }
  // sigma ~ z^2 / baseline (the toe-in makes it only roughly quadratic)
  const double ratio = sigma_at[1] / sigma_at[0], quadratic = std::pow(420.0 / 300.0, 2);
  EXPECT_NEAR(ratio, quadratic, 0.12 * quadratic);
  // Halving the baseline doubles the noise, roughly.
  SensorConfig narrow = ideal_config();
  narrow.noise.enabled = true;
  narrow.projector = SensorConfig::default_projector(350.0, 30.0);
  SensorConfig wide = narrow;
  wide.projector = SensorConfig::default_projector(350.0, 60.0);
  const double s_narrow = depth_error_stats(render(floor_scene(), narrow, 3), 50).second;
  const double s_wide = depth_error_stats(render(floor_scene(), wide, 3), 50).second;
  EXPECT_NEAR(s_narrow / s_wide, 2.0, 0.2);
}

// The image columns of the floor strip that a box (square, 2 * half wide, `height` tall, centred
// under the camera) hides from the projector while the camera still sees it, by similar
// triangles: from where the projector's ray over the box's -x top edge lands on the floor to where
// the camera's line of sight over that edge does (closer floor is hidden from the camera).
struct ShadowColumns {
  double first = 0, last = 0;
};
ShadowColumns predicted_shadow(const SensorConfig& config, double half, double height) {
  const double H = config.camera_pose.translation().z();
  const Eigen::Vector3d P = config.projector.pose.translation();
  EXPECT_GT(P.x(), 0.0);  // the projector is on the +x side, so the shadow falls on -x
  const double shadow_start = P.x() + (-half - P.x()) * P.z() / (P.z() - height);
  const double camera_hidden_end = -half * H / (H - height);
  const double fx = config.camera.fx, cx = config.camera.cx;
  return {fx * shadow_start / H + cx, fx * camera_hidden_end / H + cx};
}

TEST(Sensor, BoxCastsProjectorShadowAwayFromProjectorWithPredictedWidth) {
  const float half = 20, height = 50;
  const Frame frame = render(box_on_floor(2 * half, 2 * half, height), ideal_config(), 1);
  const SensorConfig& config = frame.config;
  const double H = config.camera_pose.translation().z();
  const double fx = config.camera.fx, cx = config.camera.cx;
  const ShadowColumns shadow = predicted_shadow(config, half, height);
  const double predicted_px = shadow.last - shadow.first;
  ASSERT_GT(predicted_px, 10.0);

  for (int y : {230, 240, 250}) {
    int left_invalid = 0, right_invalid = 0;
    for (int x = 0; x < 640; ++x) {
      if (frame.instance_id(x, y) != 0 || frame.valid(x, y)) continue;
      (x < cx ? left_invalid : right_invalid) += 1;
    }
    EXPECT_NEAR(left_invalid, predicted_px, 1.5) << "row " << y;
    EXPECT_EQ(right_invalid, 0) << "row " << y;
    // The invalid run sits just left of the box's image edge.
    const int first_shadow_col = static_cast<int>(std::ceil(shadow.first));
    EXPECT_FALSE(frame.valid(first_shadow_col + 1, y));
    EXPECT_TRUE(frame.valid(first_shadow_col - 2, y));
  }
  // Instance ids: box top = 7 with depth 300, floor = 0 with depth 350.
  EXPECT_EQ(frame.instance_id(320, 240), 7);
  EXPECT_NEAR(frame.depth_mm(320, 240), H - height, 1e-3);
  EXPECT_EQ(frame.instance_id(10, 10), 0);
  EXPECT_NEAR(frame.ideal_depth_mm(10, 10), H, 1e-3);
  // Box top edges in the image where the pinhole puts them.
  const double top_right_col = fx * half / (H - height) + cx;
  EXPECT_EQ(frame.instance_id(static_cast<int>(std::floor(top_right_col)) - 1, 240), 7);
  EXPECT_EQ(frame.instance_id(static_cast<int>(std::ceil(top_right_col)) + 1, 240), 0);
}

TEST(Sensor, QuantisationLevels) {
  SensorConfig config = ideal_config();
  config.noise.enabled = true;
  config.quantisation = Quantisation::depth16;
  config.camera.depth_scale = 0.1;
  const Scene scene = box_on_floor(60, 60, 40);
  const Frame f16 = render(scene, config, 5);
  int valid = 0;
  for (std::size_t i = 0; i < f16.depth_mm.pixels().size(); ++i) {
    if (!f16.valid.pixels()[i]) continue;
    ++valid;
    const double units = f16.depth_mm.pixels()[i] / 0.1;
    ASSERT_NEAR(units, std::nearbyint(units), 1e-3);
  }
  EXPECT_GT(valid, 250000);

  config.quantisation = Quantisation::depth8;
  config.working_range = {300.0, 400.0};
  const Frame f8 = render(scene, config, 5);
  std::set<float> levels;
  for (std::size_t i = 0; i < f8.depth_mm.pixels().size(); ++i) {
    if (!f8.valid.pixels()[i]) continue;
    const float d = f8.depth_mm.pixels()[i];
    const std::uint8_t code = encode_depth8(d, config.working_range);
    ASSERT_NE(code, 0);
    ASSERT_NEAR(d, decode_depth8(code, config.working_range), 1e-4);
    levels.insert(d);
  }
  EXPECT_GE(levels.size(), 2u);
  EXPECT_LE(levels.size(), 30u);  // 100 mm over 254 steps: 0.39 mm a level, noise spans only a few
  const double step = (400.0 - 300.0) / 254.0;
  EXPECT_NEAR(f8.depth_mm(320, 240), 310.0, step);  // box top at 350 - 40
}

TEST(Sensor, WorkingRangeLimits) {
  const Scene scene = box_on_floor(60, 60, 40);  // top at 310 mm, floor at 350 mm
  SensorConfig config = ideal_config();
  config.working_range = {320.0, 400.0};
  Frame frame = render(scene, config, 1);
  EXPECT_FALSE(frame.valid(320, 240));  // box top too near
  EXPECT_NEAR(frame.ideal_depth_mm(320, 240), 310.0, 1e-3);  // ground truth still there
  EXPECT_TRUE(frame.valid(20, 20));
  config.working_range = {250.0, 340.0};
  frame = render(scene, config, 1);
  EXPECT_TRUE(frame.valid(320, 240));
  EXPECT_FALSE(frame.valid(20, 20));  // floor too far
  EXPECT_EQ(frame.depth_mm(20, 20), 0.0f);
}

TEST(Sensor, GrazingSurfacesDropOut) {
  Scene scene;
  scene.meshes.push_back(make_floor(2000.0f));
  // A plane tilted 80 degrees about the world x axis: the camera sees it between ~67 and ~93 degrees.
  const Eigen::Matrix3f tilt = Eigen::AngleAxisf(80.0f * static_cast<float>(kDegree), Eigen::Vector3f::UnitX()).matrix();
  scene.instances.push_back(place(0, 3, Eigen::Vector3f::Zero(), tilt));
  SensorConfig config = ideal_config();
  config.max_incidence_deg = 80.0;
  config.working_range = {10.0, 5000.0};  // the steep plane spans a wide depth range
  const Frame frame = render(scene, config, 1);
  int steep = 0, steep_valid = 0, moderate = 0, moderate_valid = 0;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      if (frame.ideal_depth_mm(x, y) <= 0) continue;
      const Eigen::Vector3d ray((x - config.camera.cx) / config.camera.fx, (y - config.camera.cy) / config.camera.fy, 1);
      const double incidence = std::acos(-frame.normal(x, y).cast<double>().dot(ray.normalized())) / kDegree;
      if (incidence > 80.5) {
        ++steep;
        steep_valid += frame.valid(x, y);
      } else if (incidence < 74.0) {
        ++moderate;
        moderate_valid += frame.valid(x, y);
      }
    }
  EXPECT_GT(steep, 5000);
  EXPECT_EQ(steep_valid, 0);
  EXPECT_GT(moderate, 5000);
  EXPECT_GT(moderate_valid, 0.95 * moderate);

  // Noise grows at grazing view: a 60-degree slope is noisier than a flat floor.
  SensorConfig noisy = ideal_config();
  noisy.noise.enabled = true;
  Scene slope = scene;
  slope.instances[0].pose.linear() = Eigen::AngleAxisf(60.0f * static_cast<float>(kDegree), Eigen::Vector3f::UnitX()).matrix();
  const double flat_sigma = depth_error_stats(render(floor_scene(), noisy, 9), 40).second;
  const double slope_sigma = depth_error_stats(render(slope, noisy, 9), 40).second;
  EXPECT_GT(slope_sigma, 1.5 * flat_sigma);
}

Scene pile_scene() {
  Scene scene = floor_scene();
  scene.meshes.push_back(make_box(30, 20, 15));
  scene.meshes.push_back(make_cylinder(12, 25, 24));
  for (int i = 0; i < 12; ++i) {
    const Eigen::Matrix3f r = Eigen::AngleAxisf(0.5f * i, Eigen::Vector3f(1, 2, 3).normalized()).matrix();
    scene.instances.push_back(place(1 + i % 2, 10 + i, Eigen::Vector3f(-100 + 18 * i, -60 + 11 * (i % 5), 5.0f * (i % 3)), r));
  }
  return scene;
}

void expect_same_frame(const Frame& a, const Frame& b) {
  EXPECT_TRUE(a.depth_mm == b.depth_mm);
  EXPECT_TRUE(a.valid == b.valid);
  EXPECT_TRUE(a.ideal_depth_mm == b.ideal_depth_mm);
  EXPECT_TRUE(a.instance_id == b.instance_id);
}

TEST(Sensor, SameSeedSameFrameWhateverTheThreadCount) {
  const Sensor sensor(pile_scene());
  SensorConfig config;  // defaults: noise on, 16-bit
  config.supersampling = 2;
  config.threads = 1;
  const Frame one = sensor.render(config, 77);
  config.threads = 2;
  const Frame two = sensor.render(config, 77);
  expect_same_frame(one, two);
  const Frame other_seed = sensor.render(config, 78);
  Frame reused = other_seed;  // render_into over a used frame gives the same bytes
  sensor.render_into(config, 77, reused);
  expect_same_frame(one, reused);
  EXPECT_FALSE(one.depth_mm == other_seed.depth_mm);
  EXPECT_TRUE(one.ideal_depth_mm == other_seed.ideal_depth_mm);

  config.pattern_mode = PatternMode::gray_code_phase_shift;
  config.supersampling = 1;
  config.threads = 1;
  const Frame pattern_one = sensor.render(config, 5);
  config.threads = 2;
  expect_same_frame(pattern_one, sensor.render(config, 5));
}

TEST(Sensor, DefaultModelIsTheSameForAnyThreadCount) {
  // The default config (one sample per pixel, noise model) takes the per-row fast path.
  const Sensor sensor(pile_scene());
  SensorConfig config;
  config.threads = 1;
  const Frame one = sensor.render(config, 31);
  for (int threads : {2, 3, 7}) {
    config.threads = threads;
    const Frame many = sensor.render(config, 31);
    expect_same_frame(one, many);
    EXPECT_TRUE(one.normal == many.normal) << threads << " threads";
  }
  long valid = 0;
  for (auto v : one.valid.pixels()) valid += v;
  EXPECT_GT(valid, 200000);
}

TEST(Sensor, RowTailMatchesTheVectorLoop) {
  // The per-row model runs two pixels at a time with a scalar tail: with noise off (pixel results
  // independent of the image width) an odd width's last column equals the same column of a wider image.
  SensorConfig config = ideal_config();
  config.quantisation = Quantisation::depth16;  // the vectorised quantisation
  config.camera.width = 641;
  const Frame odd = render(pile_scene(), config, 3);
  config.camera.width = 642;
  const Frame even = render(pile_scene(), config, 3);
  long compared = 0;
  for (int y = 0; y < config.camera.height; ++y)
    for (int x = 636; x < 641; ++x) {
      ASSERT_EQ(odd.valid(x, y), even.valid(x, y)) << x << "," << y;
      ASSERT_EQ(odd.depth_mm(x, y), even.depth_mm(x, y)) << x << "," << y;
      compared += odd.valid(x, y);
    }
  EXPECT_GT(compared, 1000);
}

TEST(Sensor, SensorsRenderConcurrently) {
  // One Embree device is shared by every Sensor in the process: concurrent use must be safe.
  SensorConfig config;
  config.threads = 1;
  const Frame serial = render(pile_scene(), config, 9);
  Frame parallel[2];
  std::thread a([&] { parallel[0] = render(pile_scene(), config, 9); });
  std::thread b([&] { parallel[1] = Sensor(pile_scene()).render(config, 9); });
  a.join();
  b.join();
  expect_same_frame(serial, parallel[0]);
  expect_same_frame(serial, parallel[1]);
}

TEST(Sensor, PileSeesEveryPartAndShadowsBesideThem) {
  const Frame frame = render(pile_scene(), SensorConfig{}, 1);
  std::set<int> ids(frame.instance_id.pixels().begin(), frame.instance_id.pixels().end());
  for (int id = 10; id < 22; ++id) EXPECT_TRUE(ids.count(id)) << id;
  long invalid_on_surfaces = 0;
  for (std::size_t i = 0; i < frame.valid.pixels().size(); ++i)
    invalid_on_surfaces += !frame.valid.pixels()[i] && frame.ideal_depth_mm.pixels()[i] > 0;
  EXPECT_GT(invalid_on_surfaces, 500);  // projector shadows and edge dropout
}

TEST(Sensor, RecommittingPosesMovesTheParts) {
  Scene scene = box_on_floor(40, 40, 50);
  Sensor sensor(scene);
  const SensorConfig config = ideal_config();
  EXPECT_EQ(sensor.render(config, 1).instance_id(320, 240), 7);
  scene.instances[1].pose.translation() = Eigen::Vector3f(100, 0, 0);
  sensor.set_instances(scene.instances);
  const Frame moved = sensor.render(config, 1);
  EXPECT_EQ(moved.instance_id(320, 240), 0);
  EXPECT_EQ(moved.instance_id(320 + static_cast<int>(580.0 * 100 / 300), 240), 7);
  // A different instance list (one more copy) rebuilds the top level only.
  scene.instances.push_back(place(1, 8, Eigen::Vector3f(-100, 0, 0)));
  sensor.set_instances(scene.instances);
  EXPECT_EQ(sensor.render(config, 1).instance_id(320 - static_cast<int>(580.0 * 100 / 300), 240), 8);
}

TEST(Sensor, SupersamplingMixesOrDropsEdgePixels) {
  const Scene scene = box_on_floor(40, 40, 50);
  SensorConfig config = ideal_config();
  config.supersampling = 3;
  config.edge_mode = EdgeMode::mix;
  const Frame mixed = render(scene, config, 1);
  config.edge_mode = EdgeMode::drop;
  const Frame dropped = render(scene, config, 1);
  int flying = 0, dropped_count = 0;
  for (std::size_t i = 0; i < mixed.depth_mm.pixels().size(); ++i) {
    const float d = mixed.depth_mm.pixels()[i];
    if (mixed.valid.pixels()[i] && d > 301 && d < 349) ++flying;  // between box top and floor
    if (mixed.valid.pixels()[i] && !dropped.valid.pixels()[i]) ++dropped_count;
  }
  EXPECT_GT(flying, 20);
  EXPECT_GE(dropped_count, flying);
}

TEST(Sensor, PatternModesDecodeAPlane) {
  SensorConfig config = ideal_config();
  config.noise.enabled = true;
  config.pattern_mode = PatternMode::gray_code;
  int n = 0;
  const auto [gray_mean, gray_sigma] = depth_error_stats(render(floor_scene(), config, 4), 60, &n);
  EXPECT_GT(n, 0.97 * 120 * 120);
  // Gray code alone: a projector column of resolution, ~uniform +-0.5 px error.
  const double mm_per_column = predicted_depth_sigma(config, 350) / config.noise.decoding_sigma_px;
  EXPECT_LT(gray_sigma, 0.35 * mm_per_column);  // uniform over one column: 0.29
  config.pattern_mode = PatternMode::gray_code_phase_shift;
  const auto [phase_mean, phase_sigma] = depth_error_stats(render(floor_scene(), config, 4), 60, &n);
  EXPECT_GT(n, 0.97 * 120 * 120);
  EXPECT_LT(phase_sigma, 0.5 * gray_sigma);
  EXPECT_NEAR(phase_mean, 0.0, 0.05);
  // A box on the floor: the shadow emerges from the decode (no contrast) too.
  const Frame box = render(box_on_floor(40, 40, 50), config, 4);
  const ShadowColumns shadow = predicted_shadow(config, 20, 50);
  const int first = static_cast<int>(std::ceil(shadow.first)) + 1, last = static_cast<int>(std::floor(shadow.last)) - 1;
  ASSERT_GT(last - first, 5);
  for (int x = first; x <= last; ++x) EXPECT_FALSE(box.valid(x, 240)) << "column " << x;
  EXPECT_TRUE(box.valid(first - 3, 240));  // lit floor beside the shadow
  EXPECT_TRUE(box.valid(320, 240));        // the box top
}

// ---- bad input ----------------------------------------------------------------------------

using fge::test_support::error_of;

TEST(SensorErrors, EmptyScene) {
  EXPECT_NE(error_of([] { Sensor{Scene{}}; }).find("empty scene"), std::string::npos);
  Scene no_instances;
  no_instances.meshes.push_back(make_floor(10));
  EXPECT_NE(error_of([&] { Sensor{no_instances}; }).find("no instances"), std::string::npos);
}

TEST(SensorErrors, DegenerateMeshes) {
  Scene scene = floor_scene();
  TriangleMesh flat;
  flat.name = "needle";
  flat.vertices = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  flat.triangles = {{0, 1, 2}, {0, 0, 1}};
  scene.meshes.push_back(flat);
  EXPECT_NE(error_of([&] { Sensor{scene}; }).find("degenerate mesh"), std::string::npos);
  scene.meshes[1].vertices[1] = {0, std::nanf(""), 0};
  EXPECT_NE(error_of([&] { Sensor{scene}; }).find("not finite"), std::string::npos);
  scene.meshes[1].vertices[1] = {1, 0, 0};
  scene.meshes[1].triangles = {{0, 1, 5}};
  EXPECT_NE(error_of([&] { Sensor{scene}; }).find("outside 0..2"), std::string::npos);
  scene.meshes[1].triangles.clear();
  EXPECT_NE(error_of([&] { Sensor{scene}; }).find("no vertices or no triangles"), std::string::npos);
}

TEST(SensorErrors, BadInstances) {
  Scene scene = floor_scene();
  scene.instances[0].mesh = 3;
  EXPECT_NE(error_of([&] { Sensor{scene}; }).find("mesh index 3"), std::string::npos);
  scene.instances[0].mesh = 0;
  scene.instances[0].instance_id = 70000;
  EXPECT_NE(error_of([&] { Sensor{scene}; }).find("instance_id"), std::string::npos);
  scene.instances[0].instance_id = 1;
  scene.instances[0].pose.translation().x() = std::nanf("");
  EXPECT_NE(error_of([&] { Sensor{scene}; }).find("pose is not finite"), std::string::npos);
  scene.instances[0].pose = Eigen::Isometry3f::Identity();
  scene.instances[0].pose.linear() *= 2.0f;
  EXPECT_NE(error_of([&] { Sensor{scene}; }).find("orthonormal"), std::string::npos);
}

TEST(SensorErrors, CameraInsideAnObject) {
  const Scene scene = box_on_floor(500, 500, 400);  // the camera at 350 mm is inside
  EXPECT_NE(error_of([&] { render(scene, ideal_config(), 1); }).find("camera is inside an object"), std::string::npos);
}

TEST(SensorErrors, BadConfig) {
  const Sensor sensor(floor_scene());
  auto error_with = [&](auto change) {
    SensorConfig config;
    change(config);
    return error_of([&] { sensor.render(config, 1); });
  };
  EXPECT_NE(error_with([](SensorConfig& c) { c.camera.width = 0; }).find("image size"), std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.camera.height = 0; }).find("image size"), std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.camera.fx = -1; }).find("fx"), std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.working_range = {400, 300}; }).find("near_mm < far_mm"), std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.supersampling = 0; }).find("supersampling"), std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.threads = -1; }).find("threads"), std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.projector.pose = c.camera_pose; }).find("zero baseline"), std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.camera_pose.linear() *= 3.0; }).find("rigid"), std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.noise.decoding_sigma_px = std::nan(""); }).find("decoding_sigma_px"),
            std::string::npos);
  EXPECT_NE(error_with([](SensorConfig& c) { c.pattern.phase_period_px = 12; }).find("power of two"), std::string::npos);
}

}  // namespace
}  // namespace fge::sensor
