#pragma once
// The frame's own depth noise (issue 11): how far a measured surface scatters about a plane, as a
// function of depth, and the step its values are quantised to. Measured on small square patches
// sampled on a grid: a least-squares plane per patch (in pixel coordinates, z = a + b dx + c dy),
// its residual variance RSS / (n - 3) an unbiased estimate of sigma^2 on a flat patch. Patches
// on edges or curved surfaces only ever raise it, so each depth bin takes the median over its
// patches, corrected by the median of the chi-square distribution (Wilson-Hilferty), which stays
// consistent while fewer than half the patches are contaminated.
//
// The patches (point, normal, residual) are the front end's shared view of the frame's surfaces:
// the container finder (container.h) fits its planes to the same patches.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"
#include "fge/core/json.h"

namespace fge::pipeline {

struct NoiseConfig {
  int patch_px = 4;    // side of a patch (pixels); every pixel of a patch must be measured
  int stride_px = 8;   // a patch every stride pixels along x and y
  // Patches seen more obliquely than this (angle between the line of sight and the fitted normal)
  // do not measure the noise: a triangulating sensor's error grows with incidence, and the noise
  // reported is that of surfaces facing the sensor. They still serve the container finder.
  double max_incidence_deg = 45.0;
  int min_patches = 40;        // fewer usable patches: no estimate (the caller falls back)
  int patches_per_bin = 300;   // depth bins of about this many patches each (at most max_bins)
  int max_bins = 8;
};

nlohmann::json to_json(const NoiseConfig& c);
void from_json(const nlohmann::json& j, NoiseConfig& c, const std::string& source);
// Throws fge::Error naming the key of the first nonsense value.
void validate(const NoiseConfig& c);

// One fully measured patch: a small planar piece of the seen surface.
struct SurfacePatch {
  float x = 0, y = 0;          // centre, pixel coordinates
  float depth_mm = 0;          // fitted depth at the centre
  float sigma_mm = 0;          // sqrt(RSS / (n - 3)) of the patch's plane fit
  float cos_incidence = 0;     // cosine of the angle between the line of sight and the normal
  Eigen::Vector3f point{0, 0, 0};   // camera frame, mm
  Eigen::Vector3f normal{0, 0, 0};  // unit, camera frame, facing the camera
};

struct NoiseBin {
  double depth_mm = 0;  // median depth of the bin's patches
  double sigma_mm = 0;  // noise estimate there
  int patches = 0;
};

struct NoiseEstimate {
  bool valid = false;          // false: too few usable patches (message says why)
  std::string message;
  std::vector<NoiseBin> bins;  // increasing depth
  // The smallest step between distinct depth values (16-bit PNG: its scale; 8-bit: the working
  // range / 254), when nearly all neighbour differences are whole multiples of it; 0 = none found
  // (float input, or values that are not on a grid).
  double quantisation_step_mm = 0;
  int patches_sampled = 0;     // fully measured patches
  int patches_used = 0;        // of those, facing the sensor (the noise estimate's)

  // Noise at `depth_mm`: linear between bin depths, the end bins' values beyond them; never below
  // the quantisation's own scatter (step / sqrt(12)). 0 when !valid.
  double sigma_at(double depth_mm) const;
};

nlohmann::json to_json(const NoiseEstimate& e);

// Buffers kept between frames (GraspPlanner), so a steady state allocates nothing. After
// estimate_noise, `patches` holds every fully measured patch of the frame (any incidence), in
// raster order of the grid: the container finder's input.
struct NoiseScratch {
  std::vector<SurfacePatch> patches;
  std::vector<float> variances, differences;
  std::vector<int> order;
};

// Estimates the noise from the patches of `depth_mm` (0 / non-finite = no measurement) and the
// quantisation step from its values. Throws fge::Error for a nonsense configuration only.
NoiseEstimate estimate_noise(const Image<float>& depth_mm, const CameraIntrinsics& camera, const NoiseConfig& config);
void estimate_noise(const Image<float>& depth_mm, const CameraIntrinsics& camera, const NoiseConfig& config,
                    NoiseEstimate& estimate, NoiseScratch& scratch);

// ---- Noise-aware defaults ------------------------------------------------------------------
// A front-end tolerance is either fixed by the user or `auto` (std::nullopt): derived from the
// frame's noise sigma (at the working distance, or at a candidate's depth) and quantisation step.
// The rules, each reducing to the old fixed default on a noise-free frame:
//  - tau (edge threshold) = max(2 mm, 2 sqrt(2) sigma, 3 step): a jump between two neighbours
//    that noise alone (their difference scatters by sqrt(2) sigma) makes in ~5 % of the pairs.
//    Those scattered edge pixels leave a face one connected region (it would take ~40 % of its
//    pixels to cut it apart), while every mm added to tau merges parts stacked that much closer:
//    measured on generated piles (README "Segmentation quality"), 2 sigmas keep purity >= 0.93 and
//    the best recall from 0.5x to 4x the sensor's noise, where 5 sigmas fell to 0.7 purity and 0.3
//    recall at 4x. Never below the 2 mm that keeps slopes up to ~75 degrees whole at a 0.55 mm pitch.
//  - plane RMS tolerance (plane -> quadric) = hypot(0.5 mm, 2 sigma): a flat face's plane RMS is
//    sigma; 0.5 mm of genuine curvature on top of twice that switches to a quadric.
//  - vacuum flatness limit = hypot(0.5 mm, 2 sigma(candidate depth)): the same allowance for a pad.
using AutoMm = std::optional<double>;
double auto_edge_threshold_mm(double sigma_mm, double step_mm);
double auto_plane_rms_tolerance_mm(double sigma_mm);
double auto_vacuum_flatness_mm(double sigma_mm);

// Reads `key` as "auto" (-> std::nullopt) or a finite number; anything else is an fge::Error
// naming the key. Absent keeps `out`.
void read_auto(json::ObjectReader& r, std::string_view key, AutoMm& out);
// "auto" or the number.
nlohmann::json auto_to_json(const AutoMm& v);
// Parses a command-line value: "auto" or a number; throws fge::Error naming `flag`.
AutoMm parse_auto(const std::string& text, const std::string& flag);

// The median of a chi-square variable with `dof` degrees of freedom, by Wilson and Hilferty's
// cube-root approximation (relative error below 0.3 % for dof >= 5).
double chi_square_median(int dof);

}  // namespace fge::pipeline
