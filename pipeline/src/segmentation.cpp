#include "fge/pipeline/segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <numeric>
#include <span>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/stats.h"
#include "runs.h"

namespace fge::pipeline {
using RegionStats = SegmentationScratch::Region;
using Run = SegmentationScratch::Run;

void validate(const SegmentationConfig& c) {
  if (c.edge_threshold_mm && (!(*c.edge_threshold_mm > 0) || !std::isfinite(*c.edge_threshold_mm)))
    throw Error("--tau", "edge threshold must be a positive number of mm (or auto)");
  if (c.min_area_px < 1) throw Error("--min-area", "must be at least 1 pixel");
  if (c.max_candidates < 1) throw Error("--candidates", "K must be at least 1");
  if (!std::isfinite(c.min_height_mm)) throw Error("--min-height", "must be finite");
  if (c.plane_rms_tolerance_mm && !(*c.plane_rms_tolerance_mm > 0))
    throw Error("segmentation.plane_rms_tolerance_mm", "must be positive (or auto)");
  if (!(c.surface_percentile >= 0 && c.surface_percentile < 100))
    throw Error("--surface-percentile", "must lie in [0, 100)");
}

double Candidate::height_at(double x, double y) const {
  const double dx = x - centroid.x(), dy = y - centroid.y();
  const auto& c = coefficients;
  return c[0] + c[1] * dx + c[2] * dy + c[3] * dx * dx + c[4] * dx * dy + c[5] * dy * dy;
}

nlohmann::json to_json(const SegmentationConfig& c) {
  return {{"edge_threshold_mm", auto_to_json(c.edge_threshold_mm)},
          {"min_area_px", c.min_area_px},
          {"max_candidates", c.max_candidates},
          {"min_height_mm", c.min_height_mm},
          {"plane_rms_tolerance_mm", auto_to_json(c.plane_rms_tolerance_mm)},
          {"surface_percentile", c.surface_percentile},
          {"workspace", !c.workspace.empty() ? nlohmann::json{c.workspace.x, c.workspace.y, c.workspace.width,
                                                               c.workspace.height}
                                              : nlohmann::json(c.workspace_auto ? "auto" : "full")},
          {"workspace_mask", c.workspace_mask_path}};
}

void from_json(const nlohmann::json& j, SegmentationConfig& c, const std::string& source) {
  json::ObjectReader r(j, source, "segmentation");
  read_auto(r, "edge_threshold_mm", c.edge_threshold_mm);
  read_auto(r, "plane_rms_tolerance_mm", c.plane_rms_tolerance_mm);
  r.read("min_area_px", c.min_area_px)
      .read("max_candidates", c.max_candidates)
      .read("min_height_mm", c.min_height_mm)
      .read("surface_percentile", c.surface_percentile)
      .read("workspace_mask", c.workspace_mask_path);
  if (const json::Json* w = r.find("workspace")) {
    const std::string path = r.path("workspace");
    if (w->is_string() && (*w == "auto" || *w == "full")) {
      c.workspace = {};
      c.workspace_auto = *w == "auto";
    } else {
      if (!w->is_array() || w->size() != 4)
        throw Error(json::describe(source, path), "must be \"auto\", \"full\" or [x, y, w, h]");
      c.workspace = {json::to_int((*w)[0], source, path + "[0]"), json::to_int((*w)[1], source, path + "[1]"),
                     json::to_int((*w)[2], source, path + "[2]"), json::to_int((*w)[3], source, path + "[3]")};
    }
  }
  r.finish();
}

Segmentation segment(const HeightMap& map, const SegmentationConfig& config,
                     const Image<std::uint8_t>& workspace_mask, double pitch_mm, const NoiseEstimate* noise,
                     double working_depth_mm) {
  Segmentation seg;
  SegmentationScratch scratch;
  segment(map, config, workspace_mask, pitch_mm, seg, scratch, noise, working_depth_mm);
  return seg;
}

namespace {

// Stage 1: where candidates may come from -- a mask, else a rectangle, else everything.
void resolve_workspace(const SegmentationConfig& config, const Image<std::uint8_t>& workspace_mask, int W, int H,
                       Image<std::uint8_t>& workspace) {
  if (!workspace_mask.empty()) {
    if (workspace_mask.width() != W || workspace_mask.height() != H)
      throw Error("--workspace-mask", "mask is " + std::to_string(workspace_mask.width()) + "x" +
                                          std::to_string(workspace_mask.height()) + " but the depth is " +
                                          std::to_string(W) + "x" + std::to_string(H));
    workspace = workspace_mask;
  } else if (!config.workspace.empty()) {
    const Rect r = intersect(config.workspace, {0, 0, W, H});
    if (r.empty() || !(r == config.workspace))
      throw Error("--workspace", "rectangle " + std::to_string(config.workspace.x) + "," +
                                     std::to_string(config.workspace.y) + "," + std::to_string(config.workspace.width) +
                                     "," + std::to_string(config.workspace.height) + " is empty or leaves the " +
                                     std::to_string(W) + "x" + std::to_string(H) + " image");
    workspace.reset(W, H, 0);
    for (int y = r.y; y < r.bottom(); ++y)
      for (int x = r.x; x < r.right(); ++x) workspace(x, y) = 1;
  } else {
    workspace.reset(W, H, 1);
  }
}

// Stage 2: runs of inner pixels, row by row. A pixel is an edge when it is invalid or a 4-neighbour
// is invalid or differs by more than tau; it is inner when it is valid, in the workspace, not in
// the floor band (lower than floor_band_mm) and all its in-image links are smooth. "Smooth" links between neighbours are computed once per row pair,
// branch-free over whole rows (each term is 0/1, so & is a logical and).
void find_inner_runs(const HeightMap& map, const Image<std::uint8_t>& workspace, float tau, float floor_band_mm,
                     SegmentationScratch& scratch) {
  const int W = map.height.width(), H = map.height.height();
  auto& down_prev = scratch.down_prev;
  auto& down = scratch.down;
  auto& right = scratch.right;
  auto& inner = scratch.inner;
  down_prev.assign(W, 1);
  down.resize(W);
  right.resize(W);
  inner.resize(W);
  std::vector<Run>& runs = scratch.runs;
  runs.clear();
  std::vector<int>& row_start = scratch.row_start;
  row_start.assign(H + 1, 0);
  for (int y = 0; y < H; ++y) {
    const float* h = map.height.row(y);
    const std::uint8_t* v = map.valid.row(y);
    const std::uint8_t* ws = workspace.row(y);
    std::uint8_t* rt = right.data();
    for (int x = 0; x + 1 < W; ++x) rt[x] = (v[x] != 0) & (v[x + 1] != 0) & (std::fabs(h[x] - h[x + 1]) <= tau ? 1 : 0);
    rt[W - 1] = 1;
    std::uint8_t* dn = down.data();
    if (y + 1 < H) {
      const float* h1 = map.height.row(y + 1);
      const std::uint8_t* v1 = map.valid.row(y + 1);
      for (int x = 0; x < W; ++x) dn[x] = (v[x] != 0) & (v1[x] != 0) & (std::fabs(h[x] - h1[x]) <= tau ? 1 : 0);
    } else {
      std::fill(dn, dn + W, 1);
    }
    const std::uint8_t* dp = down_prev.data();
    std::uint8_t* in = inner.data();
    in[0] = (v[0] != 0) & (ws[0] ? 1 : 0) & (h[0] >= floor_band_mm ? 1 : 0) & rt[0] & dn[0] & dp[0];
    for (int x = 1; x < W; ++x)
      in[x] = (v[x] != 0) & (ws[x] ? 1 : 0) & (h[x] >= floor_band_mm ? 1 : 0) & rt[x] & rt[x - 1] & dn[x] & dp[x];
    row_start[y] = static_cast<int>(runs.size());
    run_regions::append_row(in, W, y, runs);
    std::swap(down_prev, down);
  }
  row_start[H] = static_cast<int>(runs.size());
}

// Stage 3: connected regions (4-connectivity) by union-find over runs; a region's label follows the
// raster order of its first pixel, as a scan-order flood fill would give. Writes the labels and
// each region's statistics (scratch.regions[label]); returns the number of regions.
int label_regions(const HeightMap& map, SegmentationScratch& scratch, Image<std::int32_t>& labels) {
  const int W = map.height.width(), H = map.height.height();
  std::vector<Run>& runs = scratch.runs;
  run_regions::join_rows(runs, scratch.row_start, H, /*eight=*/false);
  labels.reset(W, H, 0);
  std::vector<int>& run_label = scratch.run_label;
  run_label.resize(runs.size());
  std::vector<int>& root_label = scratch.root_label;
  root_label.assign(runs.size(), 0);
  std::vector<RegionStats>& stats = scratch.regions;
  stats.assign(1, RegionStats{});
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const int root = run_regions::find(runs, static_cast<int>(r));
    if (!root_label[root]) {
      root_label[root] = static_cast<int>(stats.size());
      stats.emplace_back();
    }
    const int label = run_label[r] = root_label[root];
    const Run& run = runs[r];
    RegionStats& st = stats[label];
    std::int32_t* lab = labels.row(run.y);
    const float* h = map.height.row(run.y);
    for (int x = run.x0; x <= run.x1; ++x) {
      lab[x] = label;
      st.sum_h += h[x];
      st.min_h = std::min(st.min_h, static_cast<double>(h[x]));
      st.max_h = std::max(st.max_h, static_cast<double>(h[x]));
    }
    const int len = run.x1 - run.x0 + 1;
    st.area += len;
    st.sum_x += 0.5 * len * (run.x0 + run.x1);
    st.sum_y += static_cast<double>(len) * run.y;
    st.x0 = std::min(st.x0, run.x0);
    st.x1 = std::max(st.x1, run.x1);
    st.y0 = std::min(st.y0, run.y);
    st.y1 = std::max(st.y1, run.y);
  }
  return static_cast<int>(stats.size()) - 1;
}

// Stage 4: regions large enough (every pixel is above the floor band already), highest mean first
// (ties: lower label), the K highest kept, into scratch.order.
void rank_regions(const SegmentationConfig& config, SegmentationScratch& scratch) {
  const std::vector<RegionStats>& stats = scratch.regions;
  std::vector<int>& order = scratch.order;
  order.clear();
  for (int l = 1; l < static_cast<int>(stats.size()); ++l)
    if (stats[l].area >= config.min_area_px) order.push_back(l);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return stats[a].sum_h / stats[a].area > stats[b].sum_h / stats[b].area;
  });
  if (order.size() > static_cast<std::size_t>(config.max_candidates)) order.resize(config.max_candidates);
}

// Stage 5: one candidate from its region: a least-squares plane (a quadric when the plane's RMS
// residual exceeds the tolerance), the plane's tilt, and the surface height h (eq. 8-9).
Candidate describe_candidate(const HeightMap& map, const SegmentationConfig& config, double plane_rms_tolerance_mm,
                             double pitch_mm, int label, SegmentationScratch& scratch) {
  const RegionStats& s = scratch.regions[label];
  Candidate c;
  c.label = label;
  c.area_px = s.area;
  c.bounds = {s.x0, s.y0, s.x1 - s.x0 + 1, s.y1 - s.y0 + 1};
  c.centroid = {s.sum_x / s.area, s.sum_y / s.area};
  c.mean_height_mm = s.sum_h / s.area;
  // Least squares in centred coordinates (well conditioned there), from moments gathered in
  // one pass: A = sum phi phi^T, b = sum phi h, and sum h^2 for the residuals.
  Eigen::Matrix<double, 6, 6> A6 = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b6 = Eigen::Matrix<double, 6, 1>::Zero();
  double sum_h2 = 0;
  std::vector<float>& heights = scratch.heights;
  heights.clear();
  const std::vector<Run>& runs = scratch.runs;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    if (scratch.run_label[r] != label) continue;
    const Run& run = runs[r];
    const float* h = map.height.row(run.y);
    const double dy = run.y - c.centroid.y();
    for (int x = run.x0; x <= run.x1; ++x) {
      const double dx = x - c.centroid.x(), hv = h[x];
      Eigen::Matrix<double, 6, 1> phi;
      phi << 1, dx, dy, dx * dx, dx * dy, dy * dy;
      A6.selfadjointView<Eigen::Lower>().rankUpdate(phi);
      b6 += phi * hv;
      sum_h2 += hv * hv;
      if (config.surface_percentile > 0) heights.push_back(h[x]);
    }
  }
  A6 = A6.selfadjointView<Eigen::Lower>();
  const Eigen::Matrix3d A3 = A6.topLeftCorner<3, 3>();
  const Eigen::Vector3d b3 = b6.head<3>();
  const Eigen::Vector3d plane = A3.ldlt().solve(b3);
  // Residual sum of squares of a least-squares fit: sum h^2 - c^T b.
  const double ss_plane = std::max(0.0, sum_h2 - plane.dot(b3));
  c.plane_rms_mm = std::sqrt(ss_plane / s.area);
  c.coefficients.head<3>() = plane;
  c.fit = SurfaceFit::plane;
  c.fit_rms_mm = c.plane_rms_mm;
  if (s.area >= 12 && c.plane_rms_mm > plane_rms_tolerance_mm) {
    const Eigen::Matrix<double, 6, 1> quadric = A6.ldlt().solve(b6);
    if (quadric.allFinite()) {
      c.fit = SurfaceFit::quadric;
      c.coefficients = quadric;
      c.fit_rms_mm = std::sqrt(std::max(0.0, sum_h2 - quadric.dot(b6)) / s.area);
    }
  }
  // Slope in mm of height per mm across the image plane.
  const double gx = plane[1] / pitch_mm, gy = plane[2] / pitch_mm;
  c.tilt_deg = std::atan(std::sqrt(gx * gx + gy * gy)) * 180.0 / std::numbers::pi;
  if (config.surface_percentile > 0) {
    c.surface_height_mm = quantile_in_place(std::span<float>(heights), config.surface_percentile / 100.0);
  } else {
    c.surface_height_mm = s.min_h;
  }
  return c;
}

}  // namespace

void segment(const HeightMap& map, const SegmentationConfig& config, const Image<std::uint8_t>& workspace_mask,
             double pitch_mm, Segmentation& seg, SegmentationScratch& scratch, const NoiseEstimate* noise,
             double working_depth_mm) {
  validate(config);
  const int W = map.height.width(), H = map.height.height();
  seg.candidates.clear();
  // Stage 0: the tolerances, fixed or derived from the noise.
  const bool have_noise = noise && noise->valid;
  seg.noise_sigma_mm = have_noise ? noise->sigma_at(working_depth_mm) : 0.0;
  const double step = have_noise ? noise->quantisation_step_mm : 0.0;
  seg.edge_threshold_mm = config.edge_threshold_mm.value_or(auto_edge_threshold_mm(seg.noise_sigma_mm, step));
  seg.plane_rms_tolerance_mm = config.plane_rms_tolerance_mm.value_or(auto_plane_rms_tolerance_mm(seg.noise_sigma_mm));
  resolve_workspace(config, workspace_mask, W, H, seg.workspace);
  {
    int x0 = W, y0 = H, x1 = -1, y1 = -1, pixels = 0;
    for (int y = 0; y < H; ++y) {
      const std::uint8_t* w = seg.workspace.row(y);
      for (int x = 0; x < W; ++x)
        if (w[x]) {
          ++pixels;
          x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    }
    seg.workspace_pixels = pixels;
    seg.workspace_bounds = pixels ? Rect{x0, y0, x1 - x0 + 1, y1 - y0 + 1} : Rect{};
  }
  find_inner_runs(map, seg.workspace, static_cast<float>(seg.edge_threshold_mm), static_cast<float>(config.min_height_mm),
                  scratch);
  seg.region_count = label_regions(map, scratch, seg.labels);
  rank_regions(config, scratch);
  for (int label : scratch.order) {
    seg.candidates.push_back(describe_candidate(map, config, seg.plane_rms_tolerance_mm, pitch_mm, label, scratch));
    Candidate& c = seg.candidates.back();
    c.id = static_cast<int>(seg.candidates.size()) - 1;
    c.top_height_mm = scratch.regions[label].max_h + seg.edge_threshold_mm;
    if (have_noise)
      c.noise_sigma_mm = noise->sigma_at(map.model.depth_at(c.centroid.x(), c.centroid.y(), c.mean_height_mm));
  }
}

}  // namespace fge::pipeline
