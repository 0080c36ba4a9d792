// The container's inside (workspace.h, step 5) is computed on runs of pixels; these tests hold it
// to the per-pixel definition it replaced (OpenCV's connected components, per-pixel plane tests),
// bit for bit, on adversarial masks and a frame with holes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <opencv2/imgproc.hpp>

#include "fge/pipeline/synthetic_scene.h"
#include "fge/pipeline/workspace.h"

namespace fge::pipeline {
namespace {

// The definition: the largest 8-connected region (ties: first pixel first in raster order), the
// 4-connected pieces of the rest that do not reach the border filled.
Image<std::uint8_t> reference_region(const Image<std::uint8_t>& in) {
  const int W = in.width(), H = in.height();
  Image<std::uint8_t> mask = in, out(W, H, 0);
  cv::Mat m(H, W, CV_8UC1, mask.data()), labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8, CV_32S);
  std::vector<int> first(count, -1);
  for (int k = 0; k < W * H; ++k) {
    const int l = labels.at<int>(k / W, k % W);
    if (first[l] < 0) first[l] = k;
  }
  int best = 0;
  for (int l = 1; l < count; ++l) {
    const int a = stats.at<int>(l, cv::CC_STAT_AREA), b = best ? stats.at<int>(best, cv::CC_STAT_AREA) : 0;
    if (a > b || (a == b && best && first[l] < first[best])) best = l;
  }
  if (best == 0) return out;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) mask(x, y) = labels.at<int>(y, x) == best ? 0 : 1;
  const int rest = cv::connectedComponents(m, labels, 4, CV_32S);
  std::vector<std::uint8_t> border(rest, 0);
  for (int x = 0; x < W; ++x) border[labels.at<int>(0, x)] = border[labels.at<int>(H - 1, x)] = 1;
  for (int y = 0; y < H; ++y) border[labels.at<int>(y, 0)] = border[labels.at<int>(y, W - 1)] = 1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) out(x, y) = mask(x, y) && border[labels.at<int>(y, x)] ? 0 : 1;
  return out;
}

void expect_same_region(const Image<std::uint8_t>& mask, const std::string& what) {
  const Image<std::uint8_t> expected = reference_region(mask);
  Image<std::uint8_t> got = mask;
  ContainerScratch scratch;
  keep_largest_region_filled(got, scratch);
  int differ = 0, first = -1;
  for (std::size_t k = 0; k < got.pixels().size(); ++k)
    if (got.pixels()[k] != expected.pixels()[k]) differ += 1, first = first < 0 ? static_cast<int>(k) : first;
  EXPECT_EQ(differ, 0) << what << ": first at x " << first % mask.width() << ", y " << first / mask.width();
}

TEST(InsideRegion, Runs_give_the_per_pixel_definition_on_adversarial_masks) {
  std::mt19937 rng(11);
  // Random masks at densities around the percolation thresholds (many regions, diagonal links,
  // holes reaching the border), at widths that are and are not multiples of 8.
  for (const auto& [W, H] : {std::pair{37, 23}, std::pair{64, 48}, std::pair{640, 480}, std::pair{1, 9}, std::pair{9, 1}})
    for (const double density : {0.05, 0.3, 0.45, 0.6, 0.75, 0.95}) {
      Image<std::uint8_t> mask(W, H, 0);
      std::bernoulli_distribution set(density);
      for (auto& p : mask.pixels()) p = set(rng) ? 1 : 0;
      expect_same_region(mask, std::to_string(W) + "x" + std::to_string(H) + " density " + std::to_string(density));
    }
  // Empty, full, one pixel, two equal regions (the first in raster order wins), a ring whose hole
  // is filled, a ring cut open to the border (not filled), regions joined only at a corner.
  Image<std::uint8_t> m(20, 12, 0);
  expect_same_region(m, "empty");
  m.reset(20, 12, 1);
  expect_same_region(m, "full");
  m.reset(20, 12, 0);
  m(19, 11) = 1;
  expect_same_region(m, "one pixel");
  m.reset(20, 12, 0);
  for (int y = 2; y < 5; ++y)
    for (int x = 12; x < 15; ++x) m(x, y) = 1;
  for (int y = 6; y < 9; ++y)
    for (int x = 1; x < 4; ++x) m(x, y) = 1;
  expect_same_region(m, "tie");
  m.reset(20, 12, 0);
  for (int y = 1; y < 11; ++y)
    for (int x = 1; x < 19; ++x) m(x, y) = (y == 1 || y == 10 || x == 1 || x == 18) ? 1 : 0;
  m(8, 5) = 1;  // an island in the hole
  expect_same_region(m, "ring");
  for (int x = 0; x < 2; ++x) m(x, 5) = 0;  // opens the hole to the left border
  m(0, 5) = 0;
  expect_same_region(m, "open ring");
  m.reset(20, 12, 0);
  for (int k = 0; k < 12; ++k) m(k, k) = 1;  // a diagonal: one 8-connected region
  m(5, 0) = 1;
  expect_same_region(m, "diagonal");
}

TEST(InsideRegion, Container_inside_gives_the_per_pixel_plane_tests) {
  const SyntheticScene s = builtin_scene();
  Image<float> depth = render_depth(s);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> px(0, depth.width() - 1), py(0, depth.height() - 1);
  for (int k = 0; k < 4000; ++k) depth(px(rng), py(rng)) = 0.0f;  // holes
  for (int k = 0; k < 50; ++k) depth(px(rng), py(rng)) = std::numeric_limits<float>::quiet_NaN();
  for (int y = 100; y < 140; ++y)
    for (int x = 200; x < 260; ++x) depth(x, y) = 0.0f;  // a shadow
  // A floor at 350 mm, walls at x = -150 and x = +160 mm (facing inwards), a rim 30 mm up.
  Container c;
  c.found = c.floor_found = true;
  c.floor.normal = Eigen::Vector3d(0.01, -0.02, -1).normalized();
  c.floor.offset = 350.0;
  Plane left, right;
  left.normal = Eigen::Vector3d(1, 0, 0);
  left.offset = 150.0;
  right.normal = Eigen::Vector3d(-1, 0, 0.05).normalized();
  right.offset = 160.0;
  c.walls = {left, right};
  c.rim_height_mm = 30.0;
  const ContainerConfig config;
  // The definition: per pixel, measured, below the rim and in front of every wall.
  auto linear = [&](const Plane& p) {
    const CameraIntrinsics& k = s.camera;
    return std::array<float, 4>{static_cast<float>(p.normal.x() / k.fx), static_cast<float>(p.normal.y() / k.fy),
                                static_cast<float>(p.normal.z() - p.normal.x() * k.cx / k.fx - p.normal.y() * k.cy / k.fy),
                                static_cast<float>(p.offset)};
  };
  const auto floor = linear(c.floor);
  const float margin = static_cast<float>(config.margin_mm), top = static_cast<float>(c.rim_height_mm) - margin;
  Image<std::uint8_t> mask(depth.width(), depth.height(), 0);
  int kept = 0;
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width(); ++x) {
      const float z = depth(x, y);
      if (!(std::isfinite(z) && z > 0.0f)) continue;
      bool in = z * (floor[0] * x + floor[1] * y + floor[2]) + floor[3] < top;
      for (const Plane& w : c.walls) {
        const auto l = linear(w);
        in = in && z * (l[0] * x + l[1] * y + l[2]) + l[3] >= margin;
      }
      mask(x, y) = in;
      kept += in;
    }
  ASSERT_GT(kept, 1000);
  ASSERT_LT(kept, depth.width() * depth.height() * 0.9);  // the walls and the rim cut something
  const Image<std::uint8_t> expected = reference_region(mask);
  Image<std::uint8_t> got;
  ContainerScratch scratch;
  container_inside(depth, s.camera, c, config, got, scratch);
  ASSERT_EQ(got.size(), expected.size());
  EXPECT_TRUE(got.pixels() == expected.pixels());
  // Again with the same buffers (the steady state of a GraspPlanner).
  container_inside(depth, s.camera, c, config, got, scratch);
  EXPECT_TRUE(got.pixels() == expected.pixels());
}

}  // namespace
}  // namespace fge::pipeline
