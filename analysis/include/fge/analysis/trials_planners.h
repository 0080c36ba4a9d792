#pragma once
// Planners a bin-clearing trial can run, behind one interface: each sees only what a robot's
// sensor gives (one depth frame, the intrinsics, the bin's workspace mask) and returns its best
// grasp in the pipeline's form (pixel, theta, Z_s, d_eff), which the judge turns into a pose.
//
//   fge      the paper's method (pipeline::GraspPlanner), best-ranked grasp
//   random   baseline: a uniformly random pixel of a uniformly random candidate segment, at a
//            uniformly random orientation over the gripper's symmetry period
//   highest  baseline: the highest point of the candidate segments, closing along the minor axis
//            of the segment it lies on (vacuum: the pad on that point)
//   command  any other planner, run as a process per frame (--planner-cmd 'CMD {depth} {camera} {out}'),
//            which writes {out}/grasps.json in fge's own schema (the file `fge grasp` writes)
//
// The baselines use the pipeline's own front end (height map, segmentation, the K candidates)
// and its depth rule (pipeline::grasp_depth with the grasp pixel as the contact region:
// fingertips at h - d_eff, a pad on the face; d_eff = pipeline::depth_below_surface), so only
// where and how they grasp differs from fge.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"
#include "fge/pipeline/gripper.h"
#include "fge/pipeline/pipeline.h"

namespace fge::analysis {

// One frame as the planner sees it.
struct PlannerInput {
  const Image<float>* depth_mm = nullptr;          // z along the optical axis, 0 = invalid
  CameraIntrinsics camera;
  const Image<std::uint8_t>* workspace = nullptr;  // 1 = inside the bin (candidates only there); may be empty
  std::uint64_t key = 0;                           // randomness of this attempt (the random baseline)
  std::string label;                               // names the frame in errors, e.g. "nut/two_finger episode 2 attempt 5"
};

struct PlannerOutput {
  std::optional<pipeline::Grasp> grasp;  // the grasp to execute; nullopt = no grasp on this frame
  std::string note;                      // why there is none (empty when there is one)
  int candidates = 0;                    // candidate segments the planner saw (0 when unknown)
};

class TrialPlanner {
 public:
  virtual ~TrialPlanner() = default;
  // Throws fge::Error for bad input or a planner that fails (an external command's exit status,
  // a malformed grasps file). Not thread-safe: one planner per thread.
  virtual PlannerOutput plan(const PlannerInput& input) = 0;
};

struct PlannerSpec {
  std::string name = "fge";  // fge | random | highest | command
  // name == "command": a shell command with {depth} (16-bit PNG, BOP depth_scale of the camera),
  // {camera} (BOP camera.json) and {out} (a directory the command writes grasps.json into);
  // each placeholder is replaced by a single-quoted path.
  std::string command{};
  std::string work_dir{};      // where the command's frames and outputs live (one subfolder per worker)

  // Throws fge::Error naming --planner / --planner-cmd for an unknown name or a command without
  // its placeholders.
  void validate() const;
};

// The planner names, in the order --help lists them.
const std::vector<std::string>& planner_names();

// `worker` picks the command planner's subfolder of work_dir, so planners of parallel workers
// never share files.
std::unique_ptr<TrialPlanner> make_planner(const PlannerSpec& spec, const pipeline::GripperDescription& gripper,
                                           const pipeline::PipelineConfig& config, int worker = 0);

// --- fge's own grasps.json schema, as `fge grasp` writes it and external planners may -------------

struct GraspsFile {
  std::optional<CameraIntrinsics> camera;  // "camera" (the intrinsics the grasps were planned with)
  std::string input_depth;                 // "input.depth" (the depth file the grasps were planned on)
  std::vector<pipeline::Grasp> grasps;     // in file order (best first)
};

// Reads a grasps.json. Required per grasp: "pixel" [x, y], "theta_rad", "depth_mm",
// "depth_below_surface_mm"; the other fields `fge grasp` writes are optional and checked for
// type. Unknown keys are errors naming the file and key (json::ObjectReader). Throws fge::Error
// naming `path` for a missing or malformed file.
GraspsFile read_grasps_file(const std::string& path);
GraspsFile grasps_file_from_json(const nlohmann::json& j, const std::string& source);

// Checks that `file` was planned on this frame: its camera (when given) equals `camera`, its
// input depth (when given) ends with `expected_depth_suffix` (e.g. "000003/depth/000000.png";
// empty = not checked), and every grasp's pixel lies inside the image. Throws fge::Error naming
// `source`: "grasps file for the wrong frame: ...".
void check_grasps_frame(const GraspsFile& file, const CameraIntrinsics& camera, const std::string& expected_depth_suffix,
                        const std::string& source);

// --- the baselines' geometry, exposed for tests ----------------------------------------------------

// Orientation (radians, ALGORITHM.md section 8: counter-clockwise as displayed, from +x towards
// -y) of the minor axis of a segment's pixels (second moments about their centroid), in [0, pi).
double minor_axis_theta(const Image<std::int32_t>& labels, int label, Rect bounds);

}  // namespace fge::analysis
