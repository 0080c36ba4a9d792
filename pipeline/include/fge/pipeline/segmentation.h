#pragma once
// Object candidates (paper section IV, ALGORITHM.md section 6): edges where the height jumps by
// more than tau between 4-neighbours (and at invalid pixels), connected regions of non-edge
// pixels inside the workspace, small regions dropped, a plane (or, when it fits badly, a quadric)
// fitted by least squares, sorted by mean height, the K highest kept.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/core/image.h"
#include "fge/pipeline/height_map.h"
#include "fge/pipeline/noise.h"

namespace fge::pipeline {

struct SegmentationConfig {
  // tau: a height step larger than this between neighbours is an edge. auto (the default):
  // auto_edge_threshold_mm of the frame's noise at the working distance (noise.h), 2 mm on a
  // noise-free frame -- which separates parts stacked 3 mm or more apart and keeps slopes up to
  // about 75 degrees whole at a 0.55 mm pitch.
  AutoMm edge_threshold_mm;
  int min_area_px = 60;
  int max_candidates = 9;  // K
  // Pixels lower than this above the reference plane are the floor: they belong to no region.
  // (Dropping whole regions whose mean height is this low, as before, dropped every thin part
  // joined to the floor through an end whose step is below tau: a strip leaning on another.)
  double min_height_mm = 1.5;
  // A plane whose RMS residual exceeds this is replaced by a quadric fit. auto (the default):
  // auto_plane_rms_tolerance_mm of the noise at the working distance, 0.5 mm without noise.
  AutoMm plane_rms_tolerance_mm;
  // The surface height h of a candidate: its minimum height (the paper, 0) or this low percentile
  // of its heights (fge::quantile, core/stats.h: linear interpolation between order statistics).
  double surface_percentile = 0.0;
  // Workspace: candidates only come from here. A mask wins over a rectangle; with neither,
  // workspace_auto (the default; JSON "workspace": "auto") lets the pipeline find the container
  // (workspace.h) and falls back to the whole image when there is none; false ("full") = the
  // whole image. segment() itself never searches: the pipeline passes the found region as a mask.
  Rect workspace{};
  bool workspace_auto = true;
  std::string workspace_mask_path;  // PNG, non-zero = inside (loaded by the pipeline)
};

nlohmann::json to_json(const SegmentationConfig& c);
void from_json(const nlohmann::json& j, SegmentationConfig& c, const std::string& source);
// Throws fge::Error naming the flag of the first nonsense value.
void validate(const SegmentationConfig& c);

enum class SurfaceFit { plane, quadric };

struct Candidate {
  int id = 0;         // rank by mean height, 0 = highest
  int label = 0;      // value in Segmentation::labels
  int area_px = 0;
  Rect bounds;        // tight bounding rectangle of the region
  Eigen::Vector2d centroid{0, 0};  // pixel coordinates
  double mean_height_mm = 0;
  double surface_height_mm = 0;    // h (paper eq. 8-9)
  // The highest a pixel of this candidate's surface reaches: its segment's highest height plus tau
  // (a neighbour higher by more would have been an edge). Above it lies something else.
  double top_height_mm = 0;
  SurfaceFit fit = SurfaceFit::plane;
  // Height model: plane  h = c0 + c1 x + c2 y; quadric adds c3 x^2 + c4 x y + c5 y^2
  // (x, y relative to the centroid).
  Eigen::Matrix<double, 6, 1> coefficients = Eigen::Matrix<double, 6, 1>::Zero();
  double plane_rms_mm = 0;
  double fit_rms_mm = 0;
  double tilt_deg = 0;  // of the fitted plane against the image plane (pixels taken as `pitch` mm)
  // The frame's noise at the candidate's depth (reference depth - mean height), 0 without a
  // noise estimate: what a flat face's plane RMS is expected to be.
  double noise_sigma_mm = 0;

  double height_at(double x, double y) const;
};

struct Segmentation {
  Image<std::int32_t> labels;  // 0 = edge / invalid / outside workspace, else region label
  Image<std::uint8_t> workspace;  // 1 = inside
  std::vector<Candidate> candidates;  // the K highest, highest first
  int region_count = 0;
  // The values used (the configuration's, or derived from the noise when auto).
  double edge_threshold_mm = 0;
  double plane_rms_tolerance_mm = 0;
  double noise_sigma_mm = 0;  // the noise they were derived from (at the working distance)
  // The workspace's size and bounding box (empty when it has no pixel).
  int workspace_pixels = 0;
  Rect workspace_bounds{};
};

// `workspace_mask` may be empty (then config.workspace, or the whole image). `pitch_mm` only
// scales the reported tilt. `noise` (may be null or invalid: then a noise-free frame is assumed)
// resolves the auto tolerances, at `working_depth_mm`, and gives each candidate its noise.
Segmentation segment(const HeightMap& map, const SegmentationConfig& config,
                     const Image<std::uint8_t>& workspace_mask, double pitch_mm,
                     const NoiseEstimate* noise = nullptr, double working_depth_mm = 0);

// Scratch buffers of segment(), kept between frames so that a steady state allocates nothing.
struct SegmentationScratch {
  struct Run {
    int y, x0, x1;  // columns [x0, x1]
    int parent;
  };
  std::vector<Run> runs;
  std::vector<int> row_start, run_label, root_label, order;
  std::vector<std::uint8_t> down_prev, down, right, inner;
  std::vector<float> heights;
  struct Region {
    int area = 0;
    double sum_h = 0, min_h = 1e300, max_h = -1e300;
    double sum_x = 0, sum_y = 0;
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  };
  std::vector<Region> regions;
};

// The same segmentation as segment(map, config, workspace_mask, pitch_mm), written into `out`,
// whose buffers (and `scratch`) are reused when the size is unchanged.
void segment(const HeightMap& map, const SegmentationConfig& config, const Image<std::uint8_t>& workspace_mask,
             double pitch_mm, Segmentation& out, SegmentationScratch& scratch, const NoiseEstimate* noise = nullptr,
             double working_depth_mm = 0);

}  // namespace fge::pipeline
