#include "fge/pipeline/segmentation.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"

namespace fge::pipeline {
namespace {

struct RegionStats {
  int area = 0;
  double sum_h = 0, min_h = 1e300;
  double sum_x = 0, sum_y = 0;
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
};

}  // namespace

void validate(const SegmentationConfig& c) {
  if (!(c.edge_threshold_mm > 0) || !std::isfinite(c.edge_threshold_mm))
    throw Error("--tau", "edge threshold must be a positive number of mm");
  if (c.min_area_px < 1) throw Error("--min-area", "must be at least 1 pixel");
  if (c.max_candidates < 1) throw Error("--candidates", "K must be at least 1");
  if (!std::isfinite(c.min_height_mm)) throw Error("--min-height", "must be finite");
  if (!(c.plane_rms_tolerance_mm > 0)) throw Error("segmentation.plane_rms_tolerance_mm", "must be positive");
  if (!(c.surface_percentile >= 0 && c.surface_percentile < 100))
    throw Error("--surface-percentile", "must lie in [0, 100)");
}

double Candidate::height_at(double x, double y) const {
  const double dx = x - centroid.x(), dy = y - centroid.y();
  const auto& c = coefficients;
  return c[0] + c[1] * dx + c[2] * dy + c[3] * dx * dx + c[4] * dx * dy + c[5] * dy * dy;
}

nlohmann::json to_json(const SegmentationConfig& c) {
  return {{"edge_threshold_mm", c.edge_threshold_mm},
          {"min_area_px", c.min_area_px},
          {"max_candidates", c.max_candidates},
          {"min_height_mm", c.min_height_mm},
          {"plane_rms_tolerance_mm", c.plane_rms_tolerance_mm},
          {"surface_percentile", c.surface_percentile},
          {"workspace", {c.workspace.x, c.workspace.y, c.workspace.width, c.workspace.height}},
          {"workspace_mask", c.workspace_mask_path}};
}

void from_json(const nlohmann::json& j, SegmentationConfig& c, const std::string& source) {
  try {
    c.edge_threshold_mm = j.value("edge_threshold_mm", c.edge_threshold_mm);
    c.min_area_px = j.value("min_area_px", c.min_area_px);
    c.max_candidates = j.value("max_candidates", c.max_candidates);
    c.min_height_mm = j.value("min_height_mm", c.min_height_mm);
    c.plane_rms_tolerance_mm = j.value("plane_rms_tolerance_mm", c.plane_rms_tolerance_mm);
    c.surface_percentile = j.value("surface_percentile", c.surface_percentile);
    if (j.contains("workspace")) {
      const auto& w = j.at("workspace");
      if (!w.is_array() || w.size() != 4) throw Error(source, "segmentation.workspace must be [x, y, w, h]");
      c.workspace = {w[0].get<int>(), w[1].get<int>(), w[2].get<int>(), w[3].get<int>()};
    }
    c.workspace_mask_path = j.value("workspace_mask", c.workspace_mask_path);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source, std::string("segmentation section: ") + e.what());
  }
}

Segmentation segment(const HeightMap& map, const SegmentationConfig& config,
                     const Image<std::uint8_t>& workspace_mask, double pitch_mm) {
  validate(config);
  const int W = map.height.width(), H = map.height.height();
  Segmentation seg;
  // Workspace: a mask, else a rectangle, else everything.
  if (!workspace_mask.empty()) {
    if (workspace_mask.width() != W || workspace_mask.height() != H)
      throw Error("--workspace-mask", "mask is " + std::to_string(workspace_mask.width()) + "x" +
                                          std::to_string(workspace_mask.height()) + " but the depth is " +
                                          std::to_string(W) + "x" + std::to_string(H));
    seg.workspace = workspace_mask;
  } else if (!config.workspace.empty()) {
    const Rect r = intersect(config.workspace, {0, 0, W, H});
    if (r.empty() || !(r == config.workspace))
      throw Error("--workspace", "rectangle " + std::to_string(config.workspace.x) + "," +
                                     std::to_string(config.workspace.y) + "," + std::to_string(config.workspace.width) +
                                     "," + std::to_string(config.workspace.height) + " is empty or leaves the " +
                                     std::to_string(W) + "x" + std::to_string(H) + " image");
    seg.workspace.reset(W, H, 0);
    for (int y = r.y; y < r.bottom(); ++y)
      for (int x = r.x; x < r.right(); ++x) seg.workspace(x, y) = 1;
  } else {
    seg.workspace.reset(W, H, 1);
  }

  // Edge pixels: invalid, or a 4-neighbour that is invalid or differs by more than tau.
  const float tau = static_cast<float>(config.edge_threshold_mm);
  Image<std::uint8_t> inner(W, H, 0);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      if (!map.valid(x, y) || !seg.workspace(x, y)) continue;
      const float h = map.height(x, y);
      bool edge = false;
      const int nx[4] = {x - 1, x + 1, x, x};
      const int ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4 && !edge; ++k) {
        if (nx[k] < 0 || ny[k] < 0 || nx[k] >= W || ny[k] >= H) continue;
        if (!map.valid(nx[k], ny[k]) || std::fabs(map.height(nx[k], ny[k]) - h) > tau) edge = true;
      }
      inner(x, y) = edge ? 0 : 1;
    }
  }

  // Connected regions (4-connectivity) by a scan-order flood fill: labels follow raster order,
  // so they are deterministic.
  seg.labels.reset(W, H, 0);
  std::vector<RegionStats> stats(1);
  std::vector<int> stack;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      if (!inner(x, y) || seg.labels(x, y)) continue;
      const int label = static_cast<int>(stats.size());
      RegionStats s;
      stack.assign(1, y * W + x);
      seg.labels(x, y) = label;
      while (!stack.empty()) {
        const int p = stack.back();
        stack.pop_back();
        const int px = p % W, py = p / W;
        const double h = map.height(px, py);
        ++s.area;
        s.sum_h += h;
        s.min_h = std::min(s.min_h, h);
        s.sum_x += px;
        s.sum_y += py;
        s.x0 = std::min(s.x0, px);
        s.y0 = std::min(s.y0, py);
        s.x1 = std::max(s.x1, px);
        s.y1 = std::max(s.y1, py);
        const int nx[4] = {px - 1, px + 1, px, px};
        const int ny[4] = {py, py, py - 1, py + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= W || ny[k] >= H) continue;
          if (!inner(nx[k], ny[k]) || seg.labels(nx[k], ny[k])) continue;
          seg.labels(nx[k], ny[k]) = label;
          stack.push_back(ny[k] * W + nx[k]);
        }
      }
      stats.push_back(s);
    }
  }
  seg.region_count = static_cast<int>(stats.size()) - 1;

  // Keep regions large enough and above the floor, highest mean first (ties: lower label).
  std::vector<int> order;
  for (int l = 1; l < static_cast<int>(stats.size()); ++l)
    if (stats[l].area >= config.min_area_px && stats[l].sum_h / stats[l].area >= config.min_height_mm)
      order.push_back(l);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return stats[a].sum_h / stats[a].area > stats[b].sum_h / stats[b].area;
  });
  if (order.size() > static_cast<std::size_t>(config.max_candidates)) order.resize(config.max_candidates);

  for (int label : order) {
    const RegionStats& s = stats[label];
    Candidate c;
    c.id = static_cast<int>(seg.candidates.size());
    c.label = label;
    c.area_px = s.area;
    c.bounds = {s.x0, s.y0, s.x1 - s.x0 + 1, s.y1 - s.y0 + 1};
    c.centroid = {s.sum_x / s.area, s.sum_y / s.area};
    c.mean_height_mm = s.sum_h / s.area;
    // Least squares in centred coordinates; normal equations are well conditioned there.
    Eigen::Matrix3d A3 = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b3 = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, 6, 6> A6 = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b6 = Eigen::Matrix<double, 6, 1>::Zero();
    std::vector<float> heights;
    heights.reserve(s.area);
    for (int y = s.y0; y <= s.y1; ++y) {
      for (int x = s.x0; x <= s.x1; ++x) {
        if (seg.labels(x, y) != label) continue;
        const double dx = x - c.centroid.x(), dy = y - c.centroid.y(), h = map.height(x, y);
        Eigen::Matrix<double, 6, 1> phi;
        phi << 1, dx, dy, dx * dx, dx * dy, dy * dy;
        A6 += phi * phi.transpose();
        b6 += phi * h;
        heights.push_back(static_cast<float>(h));
      }
    }
    A3 = A6.topLeftCorner<3, 3>();
    b3 = b6.head<3>();
    const Eigen::Vector3d plane = A3.ldlt().solve(b3);
    double ss_plane = 0, ss_quadric = 0;
    Eigen::Matrix<double, 6, 1> quadric = Eigen::Matrix<double, 6, 1>::Zero();
    const bool quadric_ok = s.area >= 12;
    if (quadric_ok) quadric = A6.ldlt().solve(b6);
    for (int y = s.y0; y <= s.y1; ++y) {
      for (int x = s.x0; x <= s.x1; ++x) {
        if (seg.labels(x, y) != label) continue;
        const double dx = x - c.centroid.x(), dy = y - c.centroid.y(), h = map.height(x, y);
        const double rp = h - (plane[0] + plane[1] * dx + plane[2] * dy);
        ss_plane += rp * rp;
        if (quadric_ok) {
          const double rq = h - (quadric[0] + quadric[1] * dx + quadric[2] * dy + quadric[3] * dx * dx +
                                 quadric[4] * dx * dy + quadric[5] * dy * dy);
          ss_quadric += rq * rq;
        }
      }
    }
    c.plane_rms_mm = std::sqrt(ss_plane / s.area);
    c.coefficients.head<3>() = plane;
    c.fit = SurfaceFit::plane;
    c.fit_rms_mm = c.plane_rms_mm;
    if (quadric_ok && c.plane_rms_mm > config.plane_rms_tolerance_mm && quadric.allFinite()) {
      c.fit = SurfaceFit::quadric;
      c.coefficients = quadric;
      c.fit_rms_mm = std::sqrt(ss_quadric / s.area);
    }
    // Slope in mm of height per mm across the image plane.
    const double gx = plane[1] / pitch_mm, gy = plane[2] / pitch_mm;
    c.tilt_deg = std::atan(std::sqrt(gx * gx + gy * gy)) * 180.0 / M_PI;
    if (config.surface_percentile > 0) {
      const std::size_t k = static_cast<std::size_t>(config.surface_percentile / 100.0 * (heights.size() - 1));
      std::nth_element(heights.begin(), heights.begin() + k, heights.end());
      c.surface_height_mm = heights[k];
    } else {
      c.surface_height_mm = s.min_h;
    }
    seg.candidates.push_back(c);
  }
  return seg;
}

}  // namespace fge::pipeline
