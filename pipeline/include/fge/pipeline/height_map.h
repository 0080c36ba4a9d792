#pragma once
// The height map W(x, y) = z_ref - z (ALGORITHM.md section 1): larger = higher = closer to the
// sensor, in mm, with an explicit valid mask (invalid pixels are never silently 0 height).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"

namespace fge::pipeline {

struct HeightMapConfig {
  // The reference plane's depth (bin floor or far end of the working range), mm; 0 = estimate it
  // as this percentile of the valid depth (fge::quantile, core/stats.h: linear interpolation).
  double reference_depth_mm = 0.0;
  double reference_percentile = 99.0;
  // The percentile of a noisy floor lies a couple of sigma beyond its mean; the estimate is then
  // refined to the median of the valid depths within this band short of it (0 = no refinement).
  double reference_band_mm = 4.0;
  // Optional: a depth frame of the empty bin from the same camera (0 = no measurement). Where it
  // has a measurement the height is measured from it, W = z_background - z, so a tilted camera or
  // a sloped bin floor still gives heights above the floor; elsewhere the reference plane serves.
  std::shared_ptr<const Image<float>> background;
  std::string background_path;  // recorded in outputs; the image itself is loaded by the caller
};

nlohmann::json to_json(const HeightMapConfig& c);
void from_json(const nlohmann::json& j, HeightMapConfig& c, const std::string& source);

// How height and depth relate at pixel (x, y): height = z (a x + b y + c) + d. From the reference
// depth: a = b = 0, c = -1, d = z_ref; from a fitted floor plane n . P + d = 0: a = n_x / f_x,
// b = n_y / f_y, c = n_z - n_x c_x / f_x - n_y c_y / f_y (the plane's signed distance of z r).
struct HeightModel {
  double a = 0, b = 0, c = -1, d = 0;
  double depth_at(double x, double y, double height) const { return (height - d) / (a * x + b * y + c); }
};

struct HeightMap {
  Image<float> height;          // mm above the reference plane; meaningless where !valid
  Image<std::uint8_t> valid;    // 1 = measured
  double reference_depth_mm = 0.0;
  HeightModel model;            // how heights were measured (background heights: the reference plane's)
  std::string reference = "depth";  // "depth" (reference_depth_mm), "background", "floor plane"
  double median_depth_mm = 0.0;  // fge::median of the valid depths: the default working distance for the pitch
  int valid_count = 0;
};

// Throws fge::Error when no pixel is valid or the configuration is nonsense.
HeightMap make_height_map(const Image<float>& depth_mm, const HeightMapConfig& config);

// Scratch buffers of make_height_map, kept between frames so that a steady state allocates nothing.
struct HeightMapScratch {
  std::vector<std::uint32_t> histogram, band_histogram;
};

// The same map as make_height_map(depth_mm, config), written into `map`, whose buffers (and
// `scratch`) are reused when the size is unchanged.
void make_height_map(const Image<float>& depth_mm, const HeightMapConfig& config, HeightMap& map,
                     HeightMapScratch& scratch);

// Re-measures every measured pixel's height as its distance above the plane n . P + d = 0 (camera
// frame, mm; n unit and facing the camera), e.g. the container's fitted floor (workspace.h).
void heights_from_plane(const Image<float>& depth_mm, const CameraIntrinsics& camera, const Eigen::Vector3d& normal,
                        double offset, HeightMap& map);

// The median valid depth (the default nominal working distance for the pixel pitch).
double median_valid_depth(const Image<float>& depth_mm);

}  // namespace fge::pipeline
