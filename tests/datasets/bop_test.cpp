#include "fge/datasets/bop.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/datasets/dataset.h"
#include "fge/datasets/generate.h"
#include "fge/datasets/parts.h"
#include "fge/datasets/pile.h"
#include "fge/raycast_sensor/sensor.h"

namespace fge::datasets {
namespace {
namespace fs = std::filesystem;

const CameraIntrinsics kCamera{.fx = 145, .fy = 145, .cx = 79.5, .cy = 59.5, .width = 160, .height = 120, .depth_scale = 0.1};

// A square of side 2 * half mm in the plane z = 0 of its own frame, facing -z (the camera).
sensor::TriangleMesh square(float half) {
  sensor::TriangleMesh m;
  m.name = "square";
  m.vertices = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}};
  return m;
}

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

// Pixel centre (x, y) sees the square (centre (tx, ty), at depth z) when its ray meets it.
bool covers(int x, int y, double tx, double ty, double z, double half) {
  const double wx = (x - kCamera.cx) / kCamera.fx * z, wy = (y - kCamera.cy) / kCamera.fy * z;
  return std::abs(wx - tx) <= half && std::abs(wy - ty) <= half;
}

TEST(BopGtInfo, VisibilityFollowsBop19WithA15mmTolerance) {
  const double z = 300, half = 20;
  // Measured depth: the square's own depth, except an occluder 40 mm in front above row 55, no
  // measurement left of column 75 (below row 55), and a 10 mm bump right of column 85.
  Image<float> measured(kCamera.width, kCamera.height, static_cast<float>(z));
  for (int y = 0; y < kCamera.height; ++y)
    for (int x = 0; x < kCamera.width; ++x) {
      if (y < 55) measured(x, y) = z - 40;
      else if (x < 75) measured(x, y) = 0;
      else if (x >= 85) measured(x, y) = z - 10;
    }
  const GtAnnotation a = calc_gt_annotation(square(half), at(0, 0, z), kCamera, measured);
  int all = 0, valid = 0, visible = 0, x0 = 1000, x1 = -1, y0 = 1000, y1 = -1, vy0 = 1000;
  for (int y = 0; y < kCamera.height; ++y)
    for (int x = 0; x < kCamera.width; ++x) {
      const bool in = covers(x, y, 0, 0, z, half);
      EXPECT_EQ(a.mask(x, y), in ? 255 : 0) << x << "," << y;
      if (!in) {
        EXPECT_EQ(a.mask_visib(x, y), 0);
        continue;
      }
      ++all;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      valid += measured(x, y) > 0;
      const bool seen = y >= 55;  // the 10 mm bump is within tolerance, a missing depth counts as seen
      EXPECT_EQ(a.mask_visib(x, y), seen ? 255 : 0) << x << "," << y;
      if (seen) ++visible, vy0 = std::min(vy0, y);
    }
  ASSERT_GT(visible, 50);
  ASSERT_LT(visible, all);
  EXPECT_EQ(a.info.px_count_all, all);
  EXPECT_EQ(a.info.px_count_valid, valid);
  EXPECT_LT(valid, all);
  EXPECT_EQ(a.info.px_count_visib, visible);
  EXPECT_DOUBLE_EQ(a.info.visib_fract, double(visible) / all);
  EXPECT_EQ(a.info.bbox_obj, (std::array<int, 4>{x0, y0, x1 - x0, y1 - y0}));
  EXPECT_EQ(a.info.bbox_visib, (std::array<int, 4>{x0, vy0, x1 - x0, y1 - vy0}));
}

TEST(BopGtInfo, TruncatedObjectCountsInFullAndHiddenObjectHasNoBoxes) {
  const double z = 300, half = 20, tx = -165;  // centre projects near column 0: half of it outside
  const Image<float> measured(kCamera.width, kCamera.height, static_cast<float>(z));
  const GtAnnotation a = calc_gt_annotation(square(half), at(tx, 0, z), kCamera, measured);
  int all = 0, inside = 0, x0 = 1000;
  for (int y = -kCamera.height; y < 2 * kCamera.height; ++y)
    for (int x = -kCamera.width; x < 2 * kCamera.width; ++x)
      if (covers(x, y, tx, 0, z, half)) {
        ++all, x0 = std::min(x0, x);
        if (x >= 0 && x < kCamera.width && y >= 0 && y < kCamera.height) ++inside;
      }
  ASSERT_GT(inside, 0);
  ASSERT_LT(inside, all);
  EXPECT_EQ(a.info.px_count_all, all);
  EXPECT_EQ(a.info.px_count_visib, inside);
  EXPECT_LT(a.info.visib_fract, 0.75);
  EXPECT_EQ(a.info.bbox_obj[0], x0);
  EXPECT_LT(a.info.bbox_obj[0], 0);
  EXPECT_EQ(a.info.bbox_visib[0], 0);

  // Entirely behind an occluder: no visible pixel, so both boxes are [-1, -1, -1, -1].
  const Image<float> occluded(kCamera.width, kCamera.height, static_cast<float>(z - 50));
  const GtAnnotation hidden = calc_gt_annotation(square(half), at(0, 0, z), kCamera, occluded);
  EXPECT_GT(hidden.info.px_count_all, 100);
  EXPECT_EQ(hidden.info.px_count_visib, 0);
  EXPECT_EQ(hidden.info.visib_fract, 0.0);
  EXPECT_EQ(hidden.info.bbox_obj, (std::array<int, 4>{-1, -1, -1, -1}));
  EXPECT_EQ(hidden.info.bbox_visib, (std::array<int, 4>{-1, -1, -1, -1}));

  EXPECT_THROW(calc_gt_annotation(square(half), at(0, 0, -10), kCamera, measured), Error);
}

TEST(BopGtInfo, NearestSurfaceWins) {
  // Two parallel squares: the near one (z = 280) hides the far one (z = 300) where they overlap.
  sensor::TriangleMesh both = square(10);
  for (const auto& v : square(20).vertices) both.vertices.push_back(v + Eigen::Vector3f(0, 0, 20));
  both.triangles.push_back({4, 6, 5});
  both.triangles.push_back({4, 7, 6});
  const Rect window{0, 0, kCamera.width, kCamera.height};
  const Image<float> depth = render_object_depth(both, at(0, 0, 280), kCamera, window);
  for (int y = 0; y < kCamera.height; ++y)
    for (int x = 0; x < kCamera.width; ++x) {
      const float expected = covers(x, y, 0, 0, 280, 10) ? 280.0f : covers(x, y, 0, 0, 300, 20) ? 300.0f : 0.0f;
      ASSERT_NEAR(depth(x, y), expected, 1e-3) << x << "," << y;
    }
}

// A known occlusion through the real sensor: a 40 x 40 x 8 mm box on the floor under the bin's
// camera, and a 40 x 20 x 2 mm plate over its +y half, `gap` mm above its top. The box's
// visib_fract from the rendered depth (what the dataset writer stores) is the share of its
// silhouette the plate does not hide when the plate is more than 15 mm nearer the camera, and
// all of it when the plate is within the tolerance.
double rendered_visib_fract(double gap_mm, GtAnnotation* out = nullptr, sensor::Frame* frame_out = nullptr) {
  const BinConfig bin;
  const std::vector<Part> models = {make_part(PartSpec{.kind = "box", .dimensions = {{"x", 40}, {"y", 40}, {"z", 8}}}),
                                    make_part(PartSpec{.kind = "box", .dimensions = {{"x", 40}, {"y", 20}, {"z", 2}}})};
  Pile pile;
  PlacedPart box, plate;
  box.model = 0;
  box.pose.translation() = Eigen::Vector3f(0, 0, 4);
  plate.model = 1;
  plate.pose.translation() = Eigen::Vector3f(0, 10, float(8 + gap_mm + 1));
  pile.parts = {box, plate};
  const sensor::SensorConfig sensor_config;
  const sensor::Frame frame = sensor::render(make_scene(bin, models, pile), sensor_config, 7);
  Image<float> measured(frame.camera.width, frame.camera.height, 0.0f);
  for (int y = 0; y < frame.camera.height; ++y)
    for (int x = 0; x < frame.camera.width; ++x)
      if (frame.valid(x, y)) measured(x, y) = frame.depth_mm(x, y);
  const Eigen::Isometry3d box_to_camera = frame.camera_pose.inverse() * box.pose.cast<double>();
  const GtAnnotation a = calc_gt_annotation(models[0].mesh, box_to_camera, frame.camera, measured);
  if (out) *out = a;
  if (frame_out) *frame_out = frame;
  return a.info.visib_fract;
}

TEST(BopGtInfo, RenderedOcclusionBeyondTheToleranceHidesThePart) {
  GtAnnotation a;
  sensor::Frame frame;
  // The camera looks straight down on the box's centre, so the plate's edge at y = 0 projects onto
  // the box's middle: half of the box is hidden.
  EXPECT_NEAR(rendered_visib_fract(30, &a, &frame), 0.5, 0.03);
  int box_seen = 0, plate_over_box = 0;
  for (int y = 0; y < frame.camera.height; ++y)
    for (int x = 0; x < frame.camera.width; ++x) {
      if (!a.mask(x, y)) continue;
      // The sensor's instance map agrees pixel by pixel: where its ray met the box the box is
      // visible, where it met the plate (with a depth) it is not.
      if (frame.instance_id(x, y) == 1) {
        ++box_seen;
        EXPECT_EQ(a.mask_visib(x, y), 255) << x << "," << y;
      }
      if (frame.instance_id(x, y) == 2 && frame.valid(x, y)) {
        ++plate_over_box;
        EXPECT_EQ(a.mask_visib(x, y), 0) << x << "," << y;
      }
    }
  EXPECT_GT(box_seen, 1000);
  EXPECT_GT(plate_over_box, 1000);
}

TEST(BopGtInfo, RenderedOcclusionWithinTheToleranceCountsAsVisible) {
  // The plate's top 10 mm above the box's: within BOP's 15 mm, so nothing is hidden (bop19), which
  // is why a pile of parts a few mm thick shows visib_fract near 1 unless it is several layers deep.
  EXPECT_GT(rendered_visib_fract(8), 0.99);
  // 16 mm apart (plate top 18 mm above the box's top): hidden again.
  EXPECT_LT(rendered_visib_fract(16), 0.55);
}

cv::Mat read_mask(const fs::path& p) {
  cv::Mat m = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  EXPECT_FALSE(m.empty()) << p;
  EXPECT_EQ(m.type(), CV_8UC1) << p;
  return m;
}

// The written dataset: every gt_info field agrees with the mask PNGs and the stored depth, and the
// masks agree with the sensor's own instance map.
TEST(BopDataset, GtInfoAgreesWithMasksAndInstanceMap) {
  const fs::path dir = fs::temp_directory_path() / ("fge_bop_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  DatasetConfig config;
  config.seed = 4;
  config.pile.bin.inner_length_mm = 70;
  config.pile.bin.inner_width_mm = 50;
  config.pile.bin.wall_height_mm = 30;
  config.pile.parts = {PartSpec{.kind = "nut"}, PartSpec{.kind = "washer"}, PartSpec{.kind = "l_bracket"}};
  config.pile.count = 10;
  config.pile.drop_height_mm = 5;
  config.pile.physics.max_steps = 800;
  config.sensor.camera = kCamera;
  write_dataset(config, 1, dir.string());
  const Dataset ds = Dataset::open(dir.string());
  const DatasetScene scene = ds.load_scene(0);
  const fs::path folder = dir / "test/000000";
  const nlohmann::json info = json::read_file((folder / "scene_gt_info.json").string()).at("0");
  ASSERT_EQ(info.size(), scene.parts.size());
  ASSERT_GE(scene.parts.size(), 5u);
  int occluded_parts = 0;
  for (std::size_t i = 0; i < scene.parts.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "000000_%06zu.png", i);
    const cv::Mat mask = read_mask(folder / "mask" / name), visib = read_mask(folder / "mask_visib" / name);
    int n_mask = 0, n_visib = 0, n_valid = 0, seen_by_sensor = 0, seen_outside_visib = 0;
    int x0 = 1 << 20, y0 = 1 << 20, x1 = -1, y1 = -1, mx0 = 1 << 20, my0 = 1 << 20, mx1 = -1, my1 = -1;
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x) {
        const int m = mask.at<std::uint8_t>(y, x), v = visib.at<std::uint8_t>(y, x);
        ASSERT_TRUE(m == 0 || m == 255);
        ASSERT_TRUE(v == 0 || v == 255);
        ASSERT_FALSE(v && !m) << "visible outside the silhouette at " << x << "," << y;
        if (m) ++n_mask, n_valid += scene.depth_mm(x, y) > 0, mx0 = std::min(mx0, x), mx1 = std::max(mx1, x),
                         my0 = std::min(my0, y), my1 = std::max(my1, y);
        if (v) ++n_visib, x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        if (scene.instance_id(x, y) == scene.parts[i].instance_id && scene.depth_mm(x, y) > 0) {
          ++seen_by_sensor;
          seen_outside_visib += v == 0;
        }
      }
    const GtInfo& g = scene.parts[i].info;
    EXPECT_EQ(g.px_count_visib, n_visib) << i;
    EXPECT_EQ(g.px_count_valid, n_valid) << i;
    EXPECT_GE(g.px_count_all, n_mask) << i;
    EXPECT_DOUBLE_EQ(g.visib_fract, g.px_count_all ? double(n_visib) / g.px_count_all : 0.0) << i;
    if (n_visib > 0) {
      EXPECT_EQ(g.bbox_visib, (std::array<int, 4>{x0, y0, x1 - x0, y1 - y0})) << i;
      // The whole part is in the image here, so its silhouette box is the mask's box.
      EXPECT_EQ(g.px_count_all, n_mask) << i;
      EXPECT_EQ(g.bbox_obj, (std::array<int, 4>{mx0, my0, mx1 - mx0, my1 - my0})) << i;
    } else {
      EXPECT_EQ(g.bbox_visib, (std::array<int, 4>{-1, -1, -1, -1})) << i;
    }
    // Where the sensor saw this part with a depth, the part is visible (the sensor's own ray
    // casting agrees with the part rendered alone), up to pixel centres on a silhouette edge.
    EXPECT_LE(seen_outside_visib, 2 + seen_by_sensor / 100) << i;
    if (g.visib_fract < 0.95) ++occluded_parts;
  }
  EXPECT_GE(occluded_parts, 1) << "the pile should hide some part partly";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fge::datasets
