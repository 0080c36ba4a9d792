#pragma once
// The whole method on one depth map: height map -> segmentation -> K candidates -> per
// candidate thresholds -> counts (a kernel by name) -> graspability -> ranked grasps -> poses.

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"
#include "fge/pipeline/depth_io.h"
#include "fge/pipeline/graspability.h"
#include "fge/pipeline/gripper.h"
#include "fge/pipeline/height_map.h"
#include "fge/pipeline/noise.h"
#include "fge/pipeline/pose.h"
#include "fge/pipeline/segmentation.h"
#include "fge/pipeline/specks.h"
#include "fge/pipeline/workspace.h"

namespace fge::pipeline {

struct PipelineConfig {
  DepthInputConfig depth;
  HeightMapConfig height_map;
  NoiseConfig noise;
  ContainerConfig container;  // the auto workspace (segmentation.workspace_auto)
  SegmentationConfig segmentation;
  GraspabilityConfig graspability;
  // Nominal working distance for the pixel pitch (pitch = z / f_x); 0 = the median valid depth.
  double working_distance_mm = 0.0;
};

nlohmann::json to_json(const PipelineConfig& c);
// Overrides the fields present in `j` ({"depth": {...}, "height_map": {...}, ...}).
void from_json(const nlohmann::json& j, PipelineConfig& c, const std::string& source);
// Reads a configuration file (JSON) over the defaults; throws fge::Error naming the file.
PipelineConfig load_pipeline_config(const std::string& path);
// Checks every stage's values before any work is done; throws fge::Error naming the flag.
void validate(const PipelineConfig& c);

struct Grasp {
  int rank = 0;
  double score = 0.0;
  int x = 0, y = 0;
  int orientation = 0;
  double theta = 0.0;
  int candidate = 0;
  double depth_mm = 0.0;        // Z_s (grasp_depth)
  std::string depth_source;     // "surface height", "contact region" or "surface fit" (grasp_depth)
  double depth_below_surface_mm = 0.0;  // d_eff of eq. 2
  GraspPose pose;
};

struct StageTimes {
  double height_map_ms = 0, noise_ms = 0, container_ms = 0, gripper_ms = 0, segmentation_ms = 0, graspability_ms = 0, total_ms = 0;
};

struct PipelineResult {
  HeightMap height_map;
  NoiseEstimate noise;  // the frame's own noise (auto tolerances derive from it)
  SpeckFilter specks;   // the junk specks removed before the height map (specks.h)
  Container container;  // the auto workspace's search (found = false when it did not run)
  // Where candidates came from: "mask", "rectangle", "full", "container" (found), or
  // "full (no container: ...)" when the auto search found none.
  std::string workspace_source;
  // Conditions a user should know about (e.g. a frame that is mostly without measurement).
  std::vector<std::string> warnings;
  double pitch_mm = 0.0;
  double gaussian_sigma_px = 0.0;          // the Gaussian's sigma resolved for this pitch and gripper
  GripperModel gripper;
  Segmentation segmentation;
  std::vector<CandidateGrasp> candidates;  // one per candidate, in candidate order
  std::vector<Grasp> grasps;               // ranked, best first
  StageTimes times;
};

// Runs everything once (a fresh GraspPlanner). `workspace_mask` may be empty. Throws fge::Error
// for bad input.
PipelineResult run_pipeline(const Image<float>& depth_mm, const CameraIntrinsics& camera,
                            const GripperDescription& gripper, const PipelineConfig& config,
                            const HandEyeCalibration& calibration = {},
                            const Image<std::uint8_t>& workspace_mask = {});

// The pipeline for many frames of one gripper and configuration: the gripper model, the prepared
// kernels and every buffer (height map, labels, thresholded windows, smoothing) are kept between
// frames, so a steady state of same-sized frames at the same pitch allocates (almost) nothing.
// Results are exactly those of run_pipeline on the same frame, whatever frames came before.
// The gripper model and kernels are rebuilt when the pitch changes (e.g. the median depth of a
// frame, when working_distance_mm is 0) or the frame size changes. Not thread-safe: one planner
// per thread (config.graspability.threads still parallelises candidates inside a frame).
class GraspPlanner {
 public:
  // Throws fge::Error for a bad configuration (as validate()).
  GraspPlanner(const GripperDescription& gripper, const PipelineConfig& config,
               const HandEyeCalibration& calibration = {});
  ~GraspPlanner();
  GraspPlanner(const GraspPlanner&) = delete;
  GraspPlanner& operator=(const GraspPlanner&) = delete;

  // Runs everything on one frame (as run_pipeline). The result lives in the planner and is
  // overwritten by the next call. Throws fge::Error for bad input (the result is then unspecified).
  const PipelineResult& plan(const Image<float>& depth_mm, const CameraIntrinsics& camera,
                             const Image<std::uint8_t>& workspace_mask = {});
  // The result of the last plan().
  const PipelineResult& result() const;
  // Moves the last result out (the next plan() allocates its buffers afresh).
  PipelineResult release();

  const PipelineConfig& config() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Z_s of eq. 15, the depth the pose starts from; the pose puts the fingertips (or the pad) d_eff
// deeper along the optical axis. ALGORITHM.md says "depth at the peak" and "d below the surface".
// - A gripper whose collision counts are taken (counts_collision: two- and three-finger): the
//   depth of the candidate's surface height h (eq. 8) at (x, y), from the height map's reference
//   (source "surface height"), so the fingertips end at height h - d_eff: the level down to which
//   the collision counts (W_c = W >= h - d_eff, eq. 9) cleared the finger footprints, and no lower.
//   The peak pixel itself is the centre of the gap, which looks through a nut's hole or past a thin
//   part at the floor (d_eff below it is in the floor); the median of the contact region's pixels
//   (the rule before) lies above h wherever the part slopes or stands above its lowest point, which
//   left the fingertips over a 1 mm strip or wire leaning through the gap ("closed on nothing").
// - A pad (no collision counts, d = 0): the face under it, the median measured depth of the pixels
//   of `contact` (a contact mask H_t^i, anchored at its centre pixel) placed at (x, y) that are
//   contact pixels of the candidate's threshold (W_t = 1, eq. 8: measured and at least h) and no
//   higher than the candidate's top (Candidate::top_height_mm): what stands higher -- another
//   object, or a real sensor's junk specks of near-range pixels, hundreds of mm "up" -- is not the
//   face (on the ARC frame such specks took Z_s to 318.7 mm where the candidate lay at 608 mm)
//   (source "contact region"). When no pixel qualifies (a 1 x 1 mask on a pixel below h), the
//   candidate's fitted surface at (x, y) (source "surface fit").
struct GraspDepth {
  double depth_mm = 0.0;
  std::string source;  // "surface height", "contact region" or "surface fit"
};
GraspDepth grasp_depth(const Image<float>& depth_mm, const HeightMap& map, const Candidate& candidate,
                       const GripperModel& gripper, const kernels::Mask& contact, int x, int y);

// Ranks candidate peaks into grasps with poses (best score first; ties: lower candidate id).
std::vector<Grasp> rank_grasps(const std::vector<CandidateGrasp>& candidates, const Segmentation& segmentation,
                               const Image<float>& depth_mm, const HeightMap& map, const GripperModel& gripper,
                               const CameraIntrinsics& camera, const HandEyeCalibration& calibration);

nlohmann::json grasps_to_json(const std::vector<Grasp>& grasps);
// One entry per candidate: its segment (area, bounds, centroid, heights, fit, noise and the vacuum
// flatness limit that applied to it under `config`) and how it scored.
nlohmann::json candidates_to_json(const PipelineResult& result, const PipelineConfig& config);
// grasps.json as `fge grasp` writes it, less the keys that describe the invocation (fge_version,
// command, input), which the caller adds: camera, gripper, pitch_mm, gaussian_sigma_px, orientations, config,
// calibration, reference_depth_mm, valid_pixels, regions, workspace, warnings, workspace_pixels,
// workspace_bounds, container, height_reference, noise, specks, front_end, candidates, grasps. The command line
// and the Python module both write it through here, so their documents cannot drift apart.
nlohmann::json result_to_json(const PipelineResult& result, const CameraIntrinsics& camera,
                              const GripperDescription& gripper, const PipelineConfig& config,
                              const HandEyeCalibration& calibration);

// Loads a workspace mask PNG (non-zero = inside); throws fge::Error naming the file.
Image<std::uint8_t> load_workspace_mask(const std::string& path);

}  // namespace fge::pipeline
