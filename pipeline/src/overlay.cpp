#include "fge/pipeline/overlay.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "fge/core/error.h"
#include "fge/core/png.h"

namespace fge::pipeline {
namespace {

std::vector<cv::Point> to_points(const std::vector<Eigen::Vector2d>& polygon, int x, int y, int shift) {
  std::vector<cv::Point> pts;
  const double scale = 1 << shift;
  for (const auto& p : polygon)
    pts.emplace_back(static_cast<int>(std::lround((x + p.x()) * scale)), static_cast<int>(std::lround((y + p.y()) * scale)));
  return pts;
}

}  // namespace

void write_overlay(const PipelineResult& r, const std::string& path) {
  const HeightMap& map = r.height_map;
  const int W = map.height.width(), H = map.height.height();
  float lo = 1e30f, hi = -1e30f;
  for (int k = 0; k < W * H; ++k) {
    if (!map.valid.pixels()[k]) continue;
    lo = std::min(lo, map.height.pixels()[k]);
    hi = std::max(hi, map.height.pixels()[k]);
  }
  const float span = hi > lo ? hi - lo : 1.0f;
  cv::Mat image(H, W, CV_8UC3);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      if (!map.valid(x, y)) {
        image.at<cv::Vec3b>(y, x) = {40, 0, 50};  // no measurement: dark purple
        continue;
      }
      const auto g = static_cast<std::uint8_t>(40 + 215 * (map.height(x, y) - lo) / span);
      image.at<cv::Vec3b>(y, x) = {g, g, g};
    }
  }
  // Graspable poses (f > 0 for some orientation), sky blue.
  const cv::Vec3b sky(235, 206, 135);
  for (const CandidateGrasp& c : r.candidates) {
    if (c.graspable.empty()) continue;
    for (int y = 0; y < c.roi.height; ++y)
      for (int x = 0; x < c.roi.width; ++x) {
        if (!c.graspable(x, y)) continue;
        cv::Vec3b& p = image.at<cv::Vec3b>(c.roi.y + y, c.roi.x + x);
        for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>((p[k] + sky[k]) / 2);
      }
  }
  // The container's inside, when the auto workspace found one: magenta outline.
  if (r.container.found && !r.segmentation.workspace.empty()) {
    cv::Mat inside(H, W, CV_8UC1, const_cast<std::uint8_t*>(r.segmentation.workspace.data()));
    cv::Mat copy = inside.clone();
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(copy, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(image, contours, -1, cv::Scalar(255, 0, 255), 2);
  }
  // Candidate outlines, thin yellow, so a reader sees what the segmentation found.
  for (const Candidate& c : r.segmentation.candidates) {
    cv::Mat region(H, W, CV_8UC1, cv::Scalar(0));
    for (int y = c.bounds.y; y < c.bounds.bottom(); ++y)
      for (int x = c.bounds.x; x < c.bounds.right(); ++x)
        if (r.segmentation.labels(x, y) == c.label) region.at<std::uint8_t>(y, x) = 255;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(region, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(image, contours, -1, cv::Scalar(0, 200, 255), 1);
  }
  constexpr int shift = 4;
  for (auto it = r.grasps.rbegin(); it != r.grasps.rend(); ++it) {
    const Grasp& g = *it;
    if (g.rank == 1) {
      const GripperOutline outline = gripper_outline(r.gripper, g.theta);
      for (const auto& poly : outline.collision) {
        const auto pts = to_points(poly, g.x, g.y, shift);
        cv::polylines(image, pts, true, cv::Scalar(255, 60, 0), 2, cv::LINE_AA, shift);
      }
      for (const auto& poly : outline.contact) {
        const auto pts = to_points(poly, g.x, g.y, shift);
        cv::polylines(image, pts, true, cv::Scalar(0, 220, 0), 1, cv::LINE_AA, shift);
      }
      cv::circle(image, {g.x, g.y}, 6, cv::Scalar(255, 0, 0), 2, cv::LINE_AA);
    } else {
      cv::circle(image, {g.x, g.y}, 3, cv::Scalar(0, 140, 255), -1, cv::LINE_AA);
      cv::putText(image, std::to_string(g.rank), {g.x + 4, g.y - 4}, cv::FONT_HERSHEY_PLAIN, 0.9,
                  cv::Scalar(0, 140, 255), 1, cv::LINE_AA);
    }
  }
  png::write(path, png::view_of(image));
}

}  // namespace fge::pipeline
